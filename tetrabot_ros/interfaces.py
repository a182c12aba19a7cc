"""
The graph's interfaces without rclpy: names, message layouts and the orientation JSON.

One definition of each, for the nodes (tetrabot_ros/ros/), the offline mode and the
bag tools: relative topic and service names (a namespace applies), the named values
of the JointState topics, the 12-channel pressure layout and the ``orientation``
topic's JSON text. Imports the model only.
"""

from dataclasses import dataclass
import json
from typing import Final

from .model.gait import Mode
from .model.kinematics import Orientation
from .model.topology import CHANNELS, LIMBS, MUSCLES, ROLES


class Topic:
    """Topic names (relative) of the teleop graph."""

    JOY: Final = 'joy'
    GAIT_COMMAND: Final = 'gait/command'
    CMD_VEL: Final = 'cmd_vel'
    IMU: Final = 'imu'
    ESTOP: Final = 'estop'
    PRESSURE_COMMAND: Final = 'pressure/command'
    PRESSURE_MEASURED: Final = 'pressure/measured'
    LIMB_STATES: Final = 'limb_states'
    GAIT_STATE: Final = 'gait/state'
    ORIENTATION: Final = 'orientation'


class Service:
    """Service names (relative) of the gait generator."""

    REMAP_NEXT: Final = 'remap_next'
    SELF_CORRECT: Final = 'self_correct'
    #: tumble so that the limb in this role comes up (core/tumble.py)
    TUMBLE: Final = {'front': 'tumble_front', 'left': 'tumble_left', 'right': 'tumble_right'}


#: Modes in the order their index travels on ``gait/command`` and ``gait/state``.
MODES: Final = tuple(Mode)

#: Named values of a ``gait/command`` message (sensor_msgs/JointState ``name``).
COMMAND_NAMES: Final = ('mode', 'rho_left', 'rho_right', 'sigma_x', 'sigma_y', 'estop')

#: Named values of ``gait/state`` (tetrabot_ros.core.generator.state_values).
STATE_NAMES: Final = ('mode', 'orientation', 'requested_orientation', 'remapping',
                      'self_correcting', 'estop') + tuple('rho_' + r for r in ROLES) + (
                      'saturated', 'limited', 'command_stamp')

#: Joint names of ``limb_states``: (theta, phi) of each limb 1..4 [rad].
LIMB_STATE_NAMES: Final = tuple(f'limb{k}_{q}' for k in (1, 2, 3, 4) for q in ('theta', 'phi'))

#: Layout of the 12 pressures (std_msgs/Float64MultiArray, ``data_offset`` 0), as
#: (label, size, stride): physical channel ``3 * (limb - 1) + (muscle - 1)``.
PRESSURE_LAYOUT: Final = (('limb', LIMBS, CHANNELS), ('muscle', MUSCLES, MUSCLES))


def stamp_seconds(sec: int, nanosec: int) -> float:
    """Return a header stamp (sec, nanosec) in seconds."""
    return sec + nanosec * 1e-9


def seconds_stamp(t: float) -> tuple[int, int]:
    """
    Return (sec, nanosec) of ``t`` seconds, to the nearest nanosecond, nanosec < 10^9.

    Rounded whole, so 2.9999999999999996 s (three seconds of 0.01 s steps) is (3, 0);
    rounding the fraction alone would give (2, 0), a stamp a second early.
    """
    sec, nanosec = divmod(int(round(t * 1e9)), 1_000_000_000)
    return sec, nanosec


# --- the orientation topic -----------------------------------------------------------
@dataclass(frozen=True)
class OrientationInfo:
    """
    The ``orientation`` topic's content: the active orientation of the gait generator.

    ``limb_of_role`` lists the physical limb (1..4) playing each role of ``ROLES``.
    """

    index: int
    top_limb: int
    front_limb: int
    limb_of_role: tuple[int, ...]

    def limb_for_role(self, role: str = 'front') -> int:
        """Return the physical limb (1..4) that plays ``role``."""
        if role not in ROLES:
            raise ValueError(f'role must be one of {", ".join(ROLES)}, got {role!r}')
        return self.limb_of_role[ROLES.index(role)]


def orientation_json(orientation: Orientation) -> str:
    """
    Return the ``orientation`` topic's JSON text (std_msgs/String) of an Orientation.

    E.g. ``{"index": 0, "top_limb": 1, "front_limb": 2, "limb_of_role": [1, 2, 3, 4]}``.
    """
    return json.dumps({'index': orientation.index, 'top_limb': orientation.top_limb,
                       'front_limb': orientation.front_limb,
                       'limb_of_role': list(orientation.limb_of_role)})


def parse_orientation(text: str) -> OrientationInfo:
    """Return the :class:`OrientationInfo` of an ``orientation`` text; ValueError says why not."""
    try:
        data = json.loads(text)
    except (TypeError, ValueError) as err:
        raise ValueError(f'orientation is not JSON: {err}') from None
    if not isinstance(data, dict):
        raise ValueError('orientation must be a JSON object')
    limbs = data.get('limb_of_role')
    if not isinstance(limbs, list) or sorted(limbs) != [1, 2, 3, 4] or \
            not all(type(k) is int for k in limbs):
        raise ValueError(f'orientation limb_of_role must list the limbs 1..4, one per role '
                         f'{ROLES}, got {limbs!r}')
    index = data.get('index')
    if type(index) is not int or index < 0:
        raise ValueError(f'orientation index must be an integer >= 0, got {index!r}')
    got = (data.get('top_limb'), data.get('front_limb'))
    if got != (limbs[0], limbs[1]):
        raise ValueError(f'orientation top_limb, front_limb {got} disagree with '
                         f'limb_of_role {limbs}')
    return OrientationInfo(index, limbs[0], limbs[1], tuple(limbs))
