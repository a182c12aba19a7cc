"""
Which camera to look through after a topple: the gait generator's orientation to a camera.

The gait generator publishes the active orientation (latched, ``orientation``,
std_msgs/String) as JSON (``tetrabot_ros.interfaces.orientation_json``), e.g.
``{"index": 0, "top_limb": 1, "front_limb": 2, "limb_of_role": [1, 2, 3, 4]}``,
where ``limb_of_role`` lists the physical limb (1..4) playing each role of ``ROLES``.
"""

from ..interfaces import parse_orientation


def limb_for_role(orientation_json, role='front'):
    """Return the physical limb (1..4) that plays ``role`` in the published orientation."""
    return parse_orientation(orientation_json).limb_for_role(role)


def check_camera_limbs(camera_limbs):
    """Return ``camera_limbs`` as a tuple after checking it holds 0 or 4 topic prefixes."""
    camera_limbs = tuple(camera_limbs)
    if len(camera_limbs) not in (0, 4) or not all(isinstance(c, str) and c.strip()
                                                  for c in camera_limbs):
        raise ValueError('camera_limbs must list one image-topic prefix per limb 1..4 '
                         f'(or be empty), got {list(camera_limbs)}')
    return camera_limbs


def camera_for_orientation(orientation_json, camera_limbs, role='front'):
    """Return the image-topic prefix of the camera on the limb that now plays ``role``."""
    camera_limbs = check_camera_limbs(camera_limbs)
    if not camera_limbs:
        raise ValueError('camera_limbs is empty: no camera per limb to choose from')
    return camera_limbs[limb_for_role(orientation_json, role) - 1]
