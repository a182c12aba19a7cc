"""
Which camera to look through after a topple: the gait generator's orientation to a camera.

The gait generator publishes the active orientation (latched, ``orientation``,
std_msgs/String) as JSON, e.g.
``{"index": 0, "top_limb": 1, "front_limb": 2, "limb_of_role": [1, 2, 3, 4]}``,
where ``limb_of_role`` lists the physical limb (1..4) playing each role of ``ROLES``.
"""

import json

ROLES = ('body', 'front', 'left', 'right')


def limb_for_role(orientation_json, role='front'):
    """Return the physical limb (1..4) that plays ``role`` in the published orientation."""
    if role not in ROLES:
        raise ValueError(f'role must be one of {", ".join(ROLES)}, got {role!r}')
    try:
        orientation = json.loads(orientation_json)
    except (TypeError, ValueError) as err:
        raise ValueError(f'orientation is not JSON: {err}') from None
    if not isinstance(orientation, dict):
        raise ValueError('orientation must be a JSON object')
    limbs = orientation.get('limb_of_role')
    if limbs is None and f'{role}_limb' in orientation:
        limb = orientation[f'{role}_limb']
    elif isinstance(limbs, list) and len(limbs) == len(ROLES):
        limb = limbs[ROLES.index(role)]
    else:
        raise ValueError(f'orientation has no limb_of_role list of {len(ROLES)} limbs')
    if isinstance(limb, bool) or not isinstance(limb, int) or not 1 <= limb <= 4:
        raise ValueError(f'limb of role {role!r} must be 1..4, got {limb!r}')
    return limb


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
