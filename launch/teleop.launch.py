"""
Teleop graph: joystick, joystick_mapper, gait_generator, pressure driver and depth.

ros2 launch tetrabot_ros teleop.launch.py [namespace:=robot1] [use_sim_time:=false]
    [joy:=true] [daq_joystick:=false] [driver:=true] [backend:=mock] [depth:=false]
    [teleop_config:=/path/to/teleop.yaml]

Every tetrabot node loads config/tetrabot.yaml (the model parameters) and then its own
file: the teleop nodes ``teleop_config`` (default config/teleop.yaml), the driver
config/driver.yaml with ``backend``, the stereo nodes config/stereo.yaml.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, GroupAction
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node, PushRosNamespace, SetParameter
from launch_ros.substitutions import FindPackageShare

PACKAGE = 'tetrabot_ros'

#: (name, default, description) of the launch arguments; a default of None is the
#: installed config/teleop.yaml.
ARGUMENTS = (
    ('namespace', '', 'namespace of the whole graph, e.g. robot1'),
    ('use_sim_time', 'false', 'every node follows /clock'),
    ('joy', 'true', "start the joy package's joy_node (a USB gamepad)"),
    ('joy_device', '0', 'joy_node device_id'),
    ('daq_joystick', 'false', "start daq_joystick (the console's trimpot joystick)"),
    ('driver', 'true', 'start pressure_driver'),
    ('backend', 'mock', 'pressure_driver backend: mock, nidaqmx or can'),
    ('depth', 'false', 'start stereo_camera and stereo_depth'),
    ('teleop_config', None, 'params file of joystick_mapper and gait_generator'),
)

#: (executable, its params file after tetrabot.yaml, launch argument enabling it or None).
#: 'teleop_config' stands for the file that launch argument names.
TETRABOT_NODES = (
    ('daq_joystick', 'daq_joystick.yaml', 'daq_joystick'),
    ('joystick_mapper', 'teleop_config', None),
    ('gait_generator', 'teleop_config', None),
    ('pressure_driver', 'driver.yaml', 'driver'),
    ('stereo_camera', 'stereo.yaml', 'depth'),
    ('stereo_depth', 'stereo.yaml', 'depth'),
)


def _config(name):
    """Return the installed config/<name>."""
    return PathJoinSubstitution([FindPackageShare(PACKAGE), 'config', name])


def _tetrabot_node(executable, params_file, enabled_by):
    """Return the Node action of one of our executables."""
    own = (LaunchConfiguration(params_file) if params_file == 'teleop_config'
           else _config(params_file))
    params = [_config('tetrabot.yaml'), own]
    extra = {}
    if executable == 'pressure_driver':
        params.append({'backend': LaunchConfiguration('backend')})
        extra = {'respawn': True, 'respawn_delay': 2.0}   # it exits 1 on backend loss
    condition = IfCondition(LaunchConfiguration(enabled_by)) if enabled_by else None
    return Node(package=PACKAGE, executable=executable, name=executable, parameters=params,
                output='screen', emulate_tty=True, condition=condition, **extra)


def generate_launch_description():
    """Return the launch arguments and the graph, grouped in one namespace."""
    arguments = [DeclareLaunchArgument(
        name, default_value=_config('teleop.yaml') if default is None else default,
        description=text) for name, default, text in ARGUMENTS]
    joy = Node(package='joy', executable='joy_node', name='joy_node',
               parameters=[{'device_id': LaunchConfiguration('joy_device'),
                            # repeat a held stick: joystick_mapper stops after joy_timeout
                            'autorepeat_rate': 20.0}],
               condition=IfCondition(LaunchConfiguration('joy')), output='screen')
    group = GroupAction([
        PushRosNamespace(LaunchConfiguration('namespace')),
        SetParameter(name='use_sim_time', value=LaunchConfiguration('use_sim_time')),
        joy,
        *(_tetrabot_node(*spec) for spec in TETRABOT_NODES),
    ])
    return LaunchDescription(arguments + [group])
