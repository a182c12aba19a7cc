"""
Every node's parameters, one table per node, and the one helper that declares them.

A table is a tuple of :class:`Param` rows (name, type, default, range, unit,
description, read_only). The rows are plain data, importable without rclpy: the
README's parameter tables are made from them (``python -m
tetrabot_ros.ros.parameters --markdown NODE``) and a test checks that they agree.
:func:`declare_parameters` turns rows into ParameterDescriptors (a
floating_point_range or integer_range, read_only, the description with its unit),
as stereo_image_proc and teleop_twist_joy declare theirs, declares them and returns
the values. The model parameters' meanings are ``ModelParams``' field metadata
(:func:`model_parameters`).

rcl merges layered params files per node key, and when a later file (or ``-p``)
gives a parameter a value of another type it keeps both and rclpy takes the first
of bool, integer, double, string: ``limb_length: "abc"`` after config/tetrabot.yaml
leaves 0.24 in place without a word. So every value given for a declared parameter,
in any layer (``LAYERS``, read from the command line by ``run_node``), must have its
declared type; a wrong type or a value out of range raises :class:`ConfigError`
naming the params file (or ``-p`` argument) it came from.
"""

import argparse
import dataclasses
import sys

from ..hardware.mock import MockBackend
from ..model.joystick import VOLTAGE_MARGIN_V
from ..model.params import (load_params, ModelParams, ParamError, parameter_sources, rcl_scalar,
                            ros_type)
from ..model.topology import ROLES

#: ROS parameter types a row may have (rcl_interfaces ParameterType names, lower case).
TYPES = ('bool', 'integer', 'double', 'string', 'bool_array', 'integer_array',
         'double_array', 'string_array')

#: The parameter layers (--params-file, -p) of the node run_node is running.
LAYERS = []


class ConfigError(ValueError):
    """A parameter or file that the node cannot start with; the message says what to fix."""


@dataclasses.dataclass(frozen=True)
class Param:
    """
    One parameter of a node: the row of its table.

    ``kind`` is the ROS type (one of TYPES); ``limits`` is (low, high) or (low, high,
    step) for integer and double parameters;
    an end may name a model parameter (``'rho_max'``). A ``default`` of None declares
    the parameter unset. Read-only unless ``read_only`` is False.
    """

    name: str
    kind: str
    default: object
    limits: tuple = None
    unit: str = ''
    description: str = ''
    read_only: bool = True

    def __post_init__(self):
        """Refuse a row whose default, type and range do not agree."""
        if self.kind not in TYPES:
            raise ValueError(f'{self.name}: type must be one of {", ".join(TYPES)}')
        if self.default is not None and ros_type(self.default) != self.kind and not (
                self.default == [] and self.kind.endswith('_array')):
            raise ValueError(f'{self.name}: default {self.default!r} is not a {self.kind}')
        if '|' in self.description:
            raise ValueError(f'{self.name}: the description must not contain | (README tables)')
        if self.limits is not None and (self.kind not in ('integer', 'double') or
                                        len(self.limits) not in (2, 3)):
            raise ValueError(f'{self.name}: only integer and double parameters have a range '
                             '(low, high[, step])')

    def bounds(self, model=None):
        """Return (low, high, step) typed as the parameter, model names resolved, or None."""
        if self.limits is None:
            return None
        kind = int if self.kind == 'integer' else float
        low, high, step = (*self.limits, 0)[:3]
        ends = [kind(getattr(model, v) if isinstance(v, str) else v) for v in (low, high)]
        return (*ends, kind(step) or (1 if kind is int else 0.0))

    def text(self):
        """Return the description with the unit, for the ParameterDescriptor."""
        text = self.description.replace('`', '')
        return f'{text} [{self.unit}]' if self.unit else text


# --- the tables ----------------------------------------------------------------------
def _option_rows(prefix, options):
    """Return the rows of hardware options (``hardware.Option``) under ``prefix.`` ('': none)."""
    return tuple(Param(f'{prefix}.{key}' if prefix else key, ros_type(opt.default), opt.default,
                       None, opt.unit, opt.description) for key, opt in options.items())


#: Every node's executor row (tetrabot_ros.ros.session.executor_for spins the node on it).
EXECUTOR = Param('executor', 'string', 'events', None, '',
                 'rclpy executor: `events` (EventsExecutor: less CPU and latency, README '
                 '"Latency and jitter") or `single` (SingleThreadedExecutor)')

PRESSURE_DRIVER = (
    Param('backend', 'string', 'mock', None, '',
          'regulator backend: mock, nidaqmx, can or sim (the twin node)'),
    EXECUTOR,
    Param('command_depth', 'integer', 10, (1, 10000), 'messages',
          '`pressure/command` queue depth (reliable): at least the command rate times the '
          'longest stall to ride out (10: 0.1 s at 100 Hz)'),
    Param('channels_file', 'string', '', None, '',
          "channel map and scaling YAML; '' is the built-in ITV3050 map, the same as "
          'config/channels.yaml'),
    Param('rate_hz', 'double', 50.0, (1.0, 1000.0), 'Hz', 're-write rate of the last setpoints'),
    Param('min_pressure_bar', 'double', 0.0, (0.0, 9.0), 'bar',
          'lowest pressure a command may ask for; a command outside [min, max] is refused '
          'whole'),
    Param('max_pressure_bar', 'double', 3.0, (0.0, 9.0), 'bar',
          'highest pressure a command may ask for'),
    Param('slew_rate_bar_per_s', 'double', 10.0, (0.001, 1e6), 'bar/s',
          'largest setpoint change per channel'),
    Param('command_timeout', 'double', 0.5, (0.001, 3600.0), 's',
          'no accepted command for this long: ramp to the safe pressure, ERROR (on '
          'use_sim_time: simulated seconds)'),
    Param('clock_timeout', 'double', 1.0, (0.01, 3600.0), 's',
          'on use_sim_time: /clock still for this long (wall time) puts the command timeout '
          'and slew on the wall clock until it moves again (the last command expires)'),
    Param('safe_pressure_bar', 'double', 0.5, (0.0, 9.0), 'bar',
          "safe pressure: the paper's pre-pressure; 0.0 vents"),
    Param('max_write_errors', 'integer', 5, (1, 1000), '',
          'failed writes in a row that count as a lost backend (exit 1)'),
    Param('diagnostics_rate_hz', 'double', 1.0, (0.01, 100.0), 'Hz',
          '`/diagnostics` publication rate'),
    Param('tracking_tolerance_bar', 'double', 0.3, (0.0, 9.0), 'bar',
          'a channel measured further than this from its setpoint ...'),
    Param('tracking_timeout', 'double', 1.0, (0.0, 3600.0), 's',
          '... for longer than this is reported stuck (ERROR)'),
)


def backend_parameters(backend):
    """Return the rows of regulator backend ``backend``'s options (``backend.option``)."""
    from ..hardware import backend_class

    return _option_rows(backend, backend_class(backend).options)


DAQ_JOYSTICK = (
    Param('source', 'string', 'mock', None, '', 'sample source: nidaqmx or mock'),
    Param('rate_hz', 'double', 50.0, (0.1, 1000.0), 'Hz', 'publication rate'),
    Param('frame_id', 'string', 'joystick', None, '', 'header frame_id of the Joy messages'),
    Param('margin_v', 'double', VOLTAGE_MARGIN_V, (0.0, 10.0), 'V',
          'how far beyond `centre_v` +- `span_v` a trimpot may read; a sample farther out or '
          'NaN is refused'),
    Param('diagnostics_rate_hz', 'double', 1.0, (0.01, 100.0), 'Hz',
          '`/diagnostics` publication rate'),
    Param('start_after_subscribers', 'integer', 0, (0, 100), '',
          'publish nothing until `joy` has this many subscribers, then start the clock of '
          'the source (a mock session plays from its first row for everyone listening); '
          '0: at once'),
    Param('start_align_s', 'double', 0.0, (0.0, 3600.0), 's',
          "then start the source's clock at the next multiple of this of the node's clock: "
          'a session starts at the same phase of a gait of this period in every run '
          '(`tetrabot demo` sets the gait period); 0: at once'),
    EXECUTOR,
) + tuple(row for axis in ('x', 'y') for row in (
    Param(f'{axis}.centre_v', 'double', 3.0, (-10.0, 10.0), 'V',
          f'{axis} trimpot voltage at the centre'),
    Param(f'{axis}.span_v', 'double', 2.0, (0.001, 20.0), 'V',
          f'{axis}: volts from the centre to full deflection'),
    Param(f'{axis}.invert', 'bool', False, None, '', f'negate the {axis} axis')))


def source_parameters(source):
    """Return the rows of joystick sample source ``source``'s options (``source.option``)."""
    from ..hardware.joystick import SOURCES

    return _option_rows(source, SOURCES[source].options)


STEREO_CAMERA = (
    Param('device', 'string', '0', None, '',
          'OpenCV camera: index (0) or path (/dev/video2); a regular file is read like a '
          'camera, paced at `fps`'),
    Param('video_file', 'string', '', None, '', 'side-by-side video file to replay instead'),
    Param('input_topic', 'string', '', None, '',
          'side-by-side sensor_msgs/Image topic to split instead'),
    Param('width', 'integer', 640, (2, 8192), 'px',
          'side-by-side frame width asked of the camera'),
    Param('height', 'integer', 240, (1, 8192), 'px', 'frame height asked of the camera'),
    Param('fps', 'double', 60.0, (0.1, 1000.0), 'Hz',
          'frame rate asked of the camera; replay rate of files'),
    Param('fourcc', 'string', 'MJPG', None, '',
          "pixel format asked of the camera (MJPG: 60 fps over USB 2; '': the driver's "
          'default)'),
    Param('left_half', 'string', 'first', None, '',
          'half of the frame that is the left eye: first or second'),
    Param('left_calibration', 'string', '', None, '',
          'left camera calibration file (path, file:// or package:// URL); '
          'config/stereo.yaml: the nominal stereo_left.yaml'),
    Param('right_calibration', 'string', '', None, '',
          'right camera calibration file (path, file:// or package:// URL)'),
    Param('left_frame_id', 'string', 'stereo_left_optical_frame', None, '',
          'frame_id of the left images'),
    Param('right_frame_id', 'string', 'stereo_right_optical_frame', None, '',
          'frame_id of the right images'),
    Param('encoding', 'string', 'bgr8', None, '',
          'published encoding of camera and file frames: bgr8 or mono8'),
    Param('loop', 'bool', True, None, '', 'replay `video_file` again from the start at its end'),
    Param('reopen_period', 'double', 1.0, (0.01, 60.0), 's',
          'time between attempts to reopen a lost camera'),
    EXECUTOR,
)

#: stereo_depth's obstacle-range parameters and the RangeParams field each sets.
RANGE_FIELDS = {'range_roi_width': 'roi_width', 'range_roi_height': 'roi_height',
                'range_percentile': 'percentile', 'range_max': 'max_range',
                'range_min_valid': 'min_valid'}


def stereo_depth_parameters():
    """Return stereo_depth's rows: stereo_image_proc's matcher, obstacle range, camera."""
    from ..vision.depth import MatcherParams, RangeParams, RANGES

    matcher, ranges = MatcherParams(), RangeParams()
    typed = {int: 'integer', float: 'double'}
    rows = [Param(name, typed[type(low)], getattr(matcher, name), (low, high, step), '',
                  description, read_only=False)
            for name, (low, high, step, description) in RANGES.items()]
    rows.append(Param('full_dp', 'bool', matcher.full_dp, None, '',
                      'Run the full variant of the algorithm (Semi-Global Block Matching only)',
                      read_only=False))
    described = {
        'range_roi_width': ((0.01, 1.0), '', 'width of the central range region, fraction '
                                             'of the image'),
        'range_roi_height': ((0.01, 1.0), '', 'height of the central range region, fraction '
                                              'of the image'),
        'range_percentile': ((0.0, 100.0), '%', "percentile of the region's depths reported "
                                                'as the obstacle range'),
        'range_max': ((0.01, 1000.0), 'm', 'farthest obstacle range reported; farther is '
                                           '+inf'),
        'range_min_valid': ((0.001, 1.0), '', 'fraction of the region that must have depth '
                                              'for a range'),
    }
    rows += [Param(name, 'double', getattr(ranges, RANGE_FIELDS[name]), bounds, unit, text,
                   read_only=False) for name, (bounds, unit, text) in described.items()]
    rows += [
        Param('camera', 'string', 'stereo', None, '',
              'image-topic prefix of the input camera (CAMERA/left/image_raw, ...)',
              read_only=False),
        Param('follow_orientation', 'bool', False, None, '',
              "choose the camera from the gait generator's orientation", read_only=False),
        Param('follow_role', 'string', 'front', None, '',
              f'role ({", ".join(ROLES)}) whose limb camera to follow', read_only=False),
        Param('camera_limbs', 'string_array', None, None, '',
              'image-topic prefix of the camera on each limb 1..4 (unset: none)',
              read_only=False),
        Param('queue_size', 'integer', 5, (1, 100), '',
              'incomplete stamp sets kept while pairing left and right'),
        EXECUTOR,
    ]
    return tuple(rows)


ROBOT_MARKERS = (
    Param('frame_id', 'string', 'base_link', None, '',
          'frame of the markers: the robot frame {O_R} (x forward, y left, z along limb 1)'),
    Param('points', 'integer', 20, (2, 1000), '', 'points per centre line'),
    Param('limb_width', 'double', 0.04, (0.001, 1.0), 'm', "line width (the limbs' diameter)"),
    Param('odom_topic', 'string', '', None, '',
          "nav_msgs/Odometry of the robot's pose (`twin/odom` on the twin): markers then in its "
          "frame (`odom`) at that pose; '' keeps them in `frame_id`"),
    EXECUTOR,
)

_BUTTON = 'button index, -1 for none'
JOYSTICK_MAPPER = (
    Param('axis_sigma_x', 'integer', 0, (0, 63), '', 'Joy axis for sigma_x (turn)',
          read_only=False),
    Param('axis_sigma_y', 'integer', 1, (0, 63), '', 'Joy axis for sigma_y (forward/backward)',
          read_only=False),
    Param('sign_sigma_x', 'double', -1.0, (-1.0, 1.0, 2.0), '',
          'sign of the x axis: Joy gives +1 for left, sigma_x is negative to the left',
          read_only=False),
    Param('sign_sigma_y', 'double', 1.0, (-1.0, 1.0, 2.0), '',
          'sign of the y axis (+1: stick up is forward)', read_only=False),
    Param('require_enable_button', 'bool', True, None, '',
          'move only while `enable_button` is held (deadman, as teleop_twist_joy)',
          read_only=False),
    Param('enable_button', 'integer', 0, (-1, 63), '',
          f'enable (deadman) {_BUTTON}; teleop.yaml: 4 (LB)', read_only=False),
    Param('estop_button', 'integer', -1, (-1, 63), '',
          f'e-stop {_BUTTON}: stop commands flagged estop, latched until the button is up and '
          'the stick centred; no deadman needed; teleop.yaml: 5 (RB)', read_only=False),
    Param('remap_next_button', 'integer', -1, (-1, 63), '',
          f'"remap: next orientation" {_BUTTON}; teleop.yaml: 7 (start)', read_only=False),
    Param('self_correct_button', 'integer', -1, (-1, 63), '',
          f'self-orientation correction {_BUTTON}; teleop.yaml: 6 (back)', read_only=False),
    Param('top_limb_buttons', 'integer_array', [-1, -1, -1, -1], None, '',
          '"remap: this limb is on top" (sets the generator\'s top_limb): one button per limb '
          '1..4, -1 for none; teleop.yaml: A, B, X, Y', read_only=False),
    Param('joy_timeout', 'double', 0.5, (0.01, 60.0), 's',
          'no valid Joy for this long: one stop command', read_only=False),
    Param('generator_node', 'string', 'gait_generator', None, '',
          'name of the gait generator node whose top_limb the limb buttons set'),
    EXECUTOR,
)

GAIT_GENERATOR = (
    Param('rate_hz', 'double', 100.0, (1.0, 1000.0), 'Hz',
          "gait timer rate on the node's clock (use_sim_time works)"),
    Param('command_timeout', 'double', 0.5, (0.01, 60.0), 's',
          'a command older than this brings the gait smoothly to stop', read_only=False),
    Param('top_limb', 'integer', 1, (1, 4), '',
          'physical limb (1..4) on top, playing the body role; setting it alone keeps '
          'front_limb unless that is the new top limb, then the default heading is taken',
          read_only=False),
    Param('front_limb', 'integer', 2, (1, 4), '',
          'physical limb (1..4) in front (the heading); must differ from top_limb',
          read_only=False),
    Param('auto_orientation', 'bool', False, None, '',
          'choose top_limb from the IMU (the limb axis nearest up)', read_only=False),
    Param('imu_hysteresis', 'double', 0.3, (0.0, 1.3), '',
          'another limb axis must be nearer up by this much (cosine) to become top ...',
          read_only=False),
    Param('imu_hold', 'double', 0.5, (0.0, 10.0), 's',
          '... and stay so for this long before the remap', read_only=False),
    Param('imu_filter_time', 'double', 0.2, (0.0, 10.0), 's',
          'low-pass time constant of the IMU acceleration', read_only=False),
    Param('imu_timeout', 'double', 0.5, (0.01, 60.0), 's',
          'older IMU samples are ignored (self-correction then runs on time)', read_only=False),
    Param('self_correct_rho', 'double', 0.08, (0.0, 'rho_max'), 'm',
          'gait radius of the self-correction turn', read_only=False),
    Param('self_correct_duration', 'double', 3.0, (0.0, 120.0), 's',
          'self-correction turn time without a fresh IMU', read_only=False),
    Param('self_correct_timeout', 'double', 15.0, (0.0, 600.0), 's',
          'with an IMU, self-correction gives up after this long', read_only=False),
    Param('self_correct_tolerance', 'double', 0.35, (0.01, 1.5), 'rad',
          'upright when the body limb is within this angle of up (also the end of a '
          'tumble)', read_only=False),
    Param('self_correct_direction', 'string', 'right', None, '',
          'turn (left or right) of a self-correction without IMU', read_only=False),
    Param('self_correct_method', 'string', 'tumble', None, '',
          'tumble: onto self_correct_top_limb, over one edge (without a fresh IMU: the '
          "timed turn); turn: the paper's turn in place until the body limb is up",
          read_only=False),
    Param('self_correct_top_limb', 'integer', 1, (1, 4), '',
          'the limb a tumbling self-correction brings up', read_only=False),
    Param('self_correct_attempts', 'integer', 3, (1, 10), '',
          'tumbles a self-correction tries before it gives up', read_only=False),
    Param('tumble_timeout', 'double', 10.0, (0.5, 120.0), 's',
          'a tumble whose old top limb has not come down by then ends (failed)',
          read_only=False),
    Param('cmd_vel_stamped', 'bool', True, None, '',
          "cmd_vel is geometry_msgs/TwistStamped (true: Jazzy's default, Nav2) or Twist"),
    Param('cmd_vel_max_linear', 'double', 0.05, (1e-4, 10.0), 'm/s',
          'cmd_vel linear.x that maps to full forward deflection', read_only=False),
    Param('cmd_vel_max_angular', 'double', 0.5, (1e-4, 100.0), 'rad/s',
          'cmd_vel angular.z that maps to full turn deflection (+ = left)', read_only=False),
    EXECUTOR,
)

OPERATOR_CONSOLE = (
    Param('host', 'string', '127.0.0.1', None, '',
          'address to serve on; anything but loopback needs a token'),
    Param('port', 'integer', 8080, (0, 65535), '', 'TCP port (0: any free port)'),
    Param('token', 'string', '', None, '',
          'access token every request must carry (?token=); required off loopback'),
    Param('jpeg_quality', 'integer', 80, (1, 100), '', 'JPEG quality of the image streams',
          read_only=False),
    Param('max_fps', 'double', 30.0, (0.1, 120.0), 'Hz',
          'most frames per second sent of each image stream', read_only=False),
    Param('camera_topic', 'string', 'stereo/left/image_raw', None, '',
          'camera image shown (bgr8, rgb8 or mono8)'),
    Param('depth_topic', 'string', 'stereo/depth/preview', None, '',
          'depth preview shown (mono8)'),
    Param('input_rate', 'double', 60.0, (1.0, 1000.0), 'Hz',
          'most messages per second a page may send (bursts of 30)'),
    Param('mapper_node', 'string', 'joystick_mapper', None, '',
          'joystick mapper whose axis and enable-button indices the Joy follows'),
    Param('generator_node', 'string', 'gait_generator', None, '',
          'gait generator whose top_limb the limb buttons set'),
    Param('driver_node', 'string', 'pressure_driver', None, '',
          'pressure driver whose ~/estop and ~/reset the buttons call'),
    EXECUTOR,
)

TWIN = (
    Param('socket', 'string', '', None, '',
          "socket the sim backend talks to: '' is tetrabot-twin-N on ROS_DOMAIN_ID N (abstract); "
          "a name starting with / is a path; the driver's `sim.socket` must match"),
    Param('scene_file', 'string', '', None, '',
          "scene YAML (boxes at poses, README \"Digital twin\"); '' is the flat floor"),
    Param('real_time_factor', 'double', 1.0, (0.01, 100.0), '',
          'simulated seconds per wall second asked for (below it when the machine cannot '
          'keep up); a graph on wall time (use_sim_time false) with pressure_driver needs '
          "1.0, on the twin's /clock any factor works"),
    Param('publish_rate_hz', 'double', 50.0, (1.0, 500.0), 'Hz',
          '`imu` and `twin/odom` rate in simulated time (`/clock`: every 10 ms step)'),
    Param('friction', 'double', 1.0, (0.0, 10.0), '',
          "sliding friction of robot and floor (the tips' friction tape); a scene's "
          '`friction` overrides it'),
    Param('regulator_tau_s', 'double', MockBackend.options['tau_s'].default, (0.001, 10.0), 's',
          "the simulated regulators' time constant (`tetrabot commission` measures the rig's "
          'and writes it to regulators.yaml)'),
    Param('regulator_dead_time_s', 'double', MockBackend.options['dead_time_s'].default,
          (0.0, 1.0), 's',
          "the simulated regulators' dead time"),
    Param('fault', 'string', '', None, '',
          'inject a channel fault (docs/commissioning.md): swapped_outputs, swapped_monitors, '
          'swapped_tubes, dead, stuck, slow, leak, noisy, monitor_gain (empty: none)'),
    *_option_rows('', {k: MockBackend.options[k] for k in (
        'fault_channel', 'fault_other_channel', 'fault_size')}),
    Param('floor_tilt_deg', 'double', 0.0, (0.0, 30.0), 'deg',
          "the floor's slope (gravity tilted; the robustness study draws 0-3)"),
    Param('floor_tilt_direction_deg', 'double', 0.0, (-180.0, 180.0), 'deg',
          "the downhill azimuth, from the world's +X (the robot's start heading) toward +Y"),
    Param('odom_frame', 'string', 'odom', None, '', '`twin/odom` frame: the start pose'),
    Param('base_frame', 'string', 'base_link', None, '',
          'child frame of `twin/odom` and frame of `imu`: the hub, robot frame {O_R}'),
    Param('camera_fps', 'double', 30.0, (0.0, 240.0), 'Hz',
          "stereo frames per simulated second, published as stereo_camera's "
          '(`stereo/left/image_raw`, `stereo/right/image_raw`, their `camera_info`), '
          'rendered only while an image topic has a subscriber; 0: off'),
    Param('camera_min_fps', 'double', 5.0, (0.1, 240.0), 'Hz',
          'while the twin steps below 0.9 x real_time_factor with the camera on, the camera '
          'rate is halved (each 3 s of wall time, logged once per change) down to this'),
    *(row for row in STEREO_CAMERA if row.name in ('left_frame_id', 'right_frame_id')),
    Param('video_file', 'string', '', None, '',
          "MP4 the twin renders from a camera following the hub (640x480); '' is none; "
          'closed at shutdown'),
    Param('video_fps', 'double', 30.0, (1.0, 60.0), 'Hz',
          '`video_file` frames per simulated second (each costs a render in the step thread)'),
    EXECUTOR,
)


def model_parameters(defaults=None):
    """Return the model parameters' rows: meanings from ModelParams, defaults from the file."""
    defaults = load_params() if defaults is None else defaults
    return tuple(Param(f.name, ros_type(getattr(defaults, f.name)), getattr(defaults, f.name),
                       f.metadata.get('limits'), f.metadata['unit'], f.metadata['description'])
                 for f in dataclasses.fields(ModelParams))


#: Nodes that declare the model parameters (read-only) besides their own.
MODEL_NODES = ('joystick_mapper', 'gait_generator', 'robot_markers', 'operator_console',
               'twin')


def table(node):
    """
    Return every row node ``node`` (or ``'model'``) may declare, as the README lists them.

    The pressure driver's and daq_joystick's include every backend's or source's options;
    a node declares those of the one it runs.
    """
    from ..hardware import BACKENDS
    from ..hardware.joystick import SOURCES

    tables = {
        'model': model_parameters,
        'pressure_driver': lambda: PRESSURE_DRIVER + tuple(
            row for name in BACKENDS for row in backend_parameters(name)),
        'daq_joystick': lambda: DAQ_JOYSTICK + tuple(
            row for name in SOURCES for row in source_parameters(name)),
        'stereo_camera': lambda: STEREO_CAMERA,
        'stereo_depth': stereo_depth_parameters,
        'robot_markers': lambda: ROBOT_MARKERS,
        'joystick_mapper': lambda: JOYSTICK_MAPPER,
        'gait_generator': lambda: GAIT_GENERATOR,
        'operator_console': lambda: OPERATOR_CONSOLE,
        'twin': lambda: TWIN,
    }
    if node not in tables:
        raise KeyError(f'no parameter table {node!r}; choose one of {", ".join(tables)}')
    return tables[node]()


#: Every table, by node name.
NODES = ('model', 'pressure_driver', 'daq_joystick', 'stereo_camera', 'stereo_depth',
         'robot_markers', 'joystick_mapper', 'gait_generator', 'operator_console', 'twin')


# --- the README's tables ---------------------------------------------------------------
HEADER = ('parameter', 'type', 'default', 'range', 'unit', 'read-only', 'meaning')


def _python_name(ros_name):
    """Return the Python spelling of a ROS type name: 'double' -> 'float', ..."""
    names = {'bool': 'bool', 'integer': 'int', 'double': 'float', 'string': 'str',
             'byte': 'bytes'}
    if ros_name is None:
        return 'a list of mixed types'
    kind, _, array = ros_name.partition('_')
    return f'list of {names[kind]}' if array else names[kind]


def _value_text(value):
    """Return a parameter value as the README writes it (YAML spelling)."""
    if value is None:
        return '(unset)'
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, str) and (value == '' or rcl_scalar(value) != value):
        return repr(value)
    if isinstance(value, list):
        return '[' + ', '.join(_value_text(v) for v in value) + ']'
    return str(value)


def row_cells(row):
    """Return the README cells of one row, in HEADER order."""
    span = ''
    if row.limits is not None:
        low, high, *step = row.limits
        span = f'{low} .. {high}' + (f', step {step[0]}' if step and step[0] not in (0, 1)
                                     else '')
    return (f'`{row.name}`', _python_name(row.kind), _value_text(row.default), span, row.unit,
            'yes' if row.read_only else '', row.description)


def markdown(node):
    """Return the README's markdown table of ``node``'s parameters."""
    rows = [HEADER, ('---',) * len(HEADER)] + [row_cells(r) for r in table(node)]
    if node in MODEL_NODES:
        rows.append(('model parameters', 'float', 'config/tetrabot.yaml', '', '', 'yes',
                     'the model table (section "Parameters")'))
    return '\n'.join('|' + '|'.join(f' {c} ' if c else ' ' for c in cells) + '|'
                     for cells in rows)


# --- declaration -------------------------------------------------------------------------
def _wrong_type(node, name, expected):
    """Return why a value given for ``name`` is not of type ``expected``, or None."""
    for value, source in parameter_sources(LAYERS, node.get_fully_qualified_name(), name):
        if ros_type(value) != expected:
            return (f'parameter {name} must be of type {_python_name(expected)}; {source} '
                    f'sets it to {value!r} ({_python_name(ros_type(value))})')
    return None


def _shadowed_p(node, name):
    """
    Return why a ``-p`` value for ``name`` does not take effect, or None.

    rclpy applies the node keys in the order they first appear, so a ``-p`` (key
    ``/**``) after a file whose ``/**`` came first loses to that file's
    ``/**/node`` section: ``-p backend:=nidaqmx`` would silently run on the mock.
    """
    sources = parameter_sources(LAYERS, node.get_fully_qualified_name(), name)
    given = [(v, s) for v, s in sources if s.startswith('-p ')]
    if not given or sources[-1][1].startswith('-p ') or sources[-1][0] == given[-1][0]:
        return None
    return (f'{given[-1][1]} does not take effect: {sources[-1][1]} sets {name} to '
            f'{sources[-1][0]!r} under a node key, which rclpy applies over -p; give the '
            f'value in a params file after {sources[-1][1]}, under the same node key')


def check_overrides(node, names=None):
    """
    Raise ConfigError if a value given for a parameter has a type other than declared.

    Also if a ``-p`` value is shadowed by a node section of a params file. ``names``:
    the parameters to check (default: every declared one). The message names the
    parameter, the params file (or ``-p`` argument) and what to do.
    """
    from rcl_interfaces.msg import ParameterType
    from rclpy.parameter import Parameter

    for name in node.list_parameters([], 0).names if names is None else names:
        shadowed = _shadowed_p(node, name)
        if shadowed:
            raise ConfigError(shadowed)
        desc = node.describe_parameter(name)
        if desc.dynamic_typing or desc.type == ParameterType.PARAMETER_NOT_SET:
            continue
        message = _wrong_type(node, name, Parameter.Type(desc.type).name.lower())
        if message:
            raise ConfigError(message)


def descriptor(row, model=None):
    """Return the ParameterDescriptor of a row: description with unit, range, read_only."""
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

    d = ParameterDescriptor(description=row.text(), read_only=row.read_only)
    bounds = row.bounds(model)
    if bounds and row.kind == 'integer':
        d.integer_range = [IntegerRange(from_value=bounds[0], to_value=bounds[1],
                                        step=bounds[2])]
    elif bounds:
        d.floating_point_range = [FloatingPointRange(from_value=bounds[0], to_value=bounds[1],
                                                     step=bounds[2])]
    return d


def declare_parameters(node, rows, model=None):
    """
    Declare ``rows`` on ``node`` and return {name: value}.

    ``model`` (ModelParams) resolves range ends that name a model parameter. A value
    of the wrong type or out of range (from a params file or ``-p``) raises
    ConfigError, naming the file it came from.
    """
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
    from rclpy.parameter import Parameter

    values = {}
    for row in rows:
        default = Parameter.Type[row.kind.upper()] if row.default is None else row.default
        try:
            values[row.name] = node.declare_parameter(row.name, default,
                                                      descriptor(row, model)).value
            check_overrides(node, [row.name])
        except InvalidParameterTypeException:
            raise ConfigError(_wrong_type(node, row.name, row.kind) or
                              f'parameter {row.name} must be of type '
                              f'{_python_name(row.kind)} (e.g. {row.default!r})') from None
        except InvalidParameterValueException:
            low, high, step = row.bounds(model)
            steps = f' in steps of {step}' if step not in (0, 1) else ''
            raise ConfigError(f'parameter {row.name} must lie in [{low}, {high}]{steps}'
                              ) from None
    return values


def declare_model_parameters(node):
    """Declare the model parameters (read-only, defaults from load_params); return ModelParams."""
    try:
        rows = model_parameters()
        return ModelParams(**declare_parameters(node, rows))
    except ParamError as err:
        raise ConfigError(str(err)) from err


def main(argv=None):
    """Print a node's parameter table as the README has it."""
    parser = argparse.ArgumentParser(
        prog='python -m tetrabot_ros.ros.parameters', description=main.__doc__)
    parser.add_argument('--markdown', metavar='NODE', choices=NODES, required=True,
                        help='node whose table to print: ' + ', '.join(NODES))
    args = parser.parse_args(argv)
    print(markdown(args.markdown))
    return 0


if __name__ == '__main__':
    sys.exit(main())
