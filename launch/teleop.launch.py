"""
Teleop graph: joystick, joystick_mapper, gait_generator, pressure driver, markers, depth.

ros2 launch tetrabot_ros teleop.launch.py [namespace:=robot1] [use_sim_time:=auto]
    [joy:=true] [daq_joystick:=false] [driver:=true] [backend:=mock] [markers:=true]
    [depth:=false] [console:=false] [twin:=false] [teleop_config:=teleop.yaml]
    [mock.fault:=link_lost mock.fault_after:=N]
    [can.interface:=virtual can.channel:=NAME can.simulate_board:=true]

The nodes and their parameter files come from tetrabot_ros.tools.graph, the same table
``tetrabot demo`` uses: every node loads config/tetrabot.yaml (the model) and then
its own file; with daq_joystick:=true the mapper also loads config/daq_console.yaml.
use_sim_time:=auto (the default) is true where the twin runs (backend:=sim or twin:=true):
every node, joy_node too, then follows the twin's /clock.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, GroupAction, OpaqueFunction
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node, PushRosNamespace
from tetrabot_ros.tools import graph
import yaml

PACKAGE = 'tetrabot_ros'

#: (name, default, description) of the launch arguments.
ARGUMENTS = (
    ('namespace', '', 'namespace of the whole graph, e.g. robot1'),
    ('use_sim_time', 'auto', 'every node follows /clock: true, false or auto (true where the '
                             'twin runs)'),
    ('joy', 'true', "start the joy package's joy_node (a USB gamepad)"),
    ('joy_device', '0', 'joy_node device_id'),
    ('daq_joystick', 'false', "start daq_joystick (the console's trimpot joystick)"),
    ('driver', 'true', 'start pressure_driver'),
    ('backend', 'mock', 'pressure_driver backend: mock, nidaqmx, can or sim (+ the twin)'),
    ('markers', 'true', 'start robot_markers (RViz: config/tetrabot.rviz)'),
    ('depth', 'false', 'start stereo_camera and stereo_depth (with the twin: stereo_depth on '
                       "the twin's camera, no stereo_camera)"),
    ('console', 'false', 'start operator_console, the browser console (README)'),
    ('twin', 'false', 'start the twin node, the MuJoCo robot (backend:=sim starts it)'),
    ('teleop_config', 'teleop.yaml',
     'params file of joystick_mapper and gait_generator (a name in config/ or a path)'),
    ('commissioned', '', "regulators.yaml of tetrabot commission: the rig's measured channel "
                         'scaling and regulator lag for pressure_driver, gait_generator and the '
                         'twin (empty: none)'),
    # pressure_driver backend options; empty: config/driver.yaml's value.
    ('mock.fault', '', 'fault injection: write_error, stuck or link_lost'),
    ('mock.fault_after', '', 'good writes before the fault'),
    ('can.interface', '', 'python-can interface, e.g. virtual'),
    ('can.channel', '', 'python-can channel, e.g. can0'),
    ('can.simulate_board', '', 'true: a simulated regulator board in the driver (virtual bus)'),
)

#: The launch arguments passed to pressure_driver as parameters of the same name.
DRIVER_OPTIONS = ('mock.fault', 'mock.fault_after', 'can.interface', 'can.channel',
                  'can.simulate_board')


def _is_true(context, name):
    return LaunchConfiguration(name).perform(context).lower() in ('true', '1', 'yes')


def _tetrabot_nodes(context, sim_time):
    """Return the Node actions of the graph's enabled nodes; ``sim_time``: on /clock."""
    config_dir = os.path.join(get_package_share_directory(PACKAGE), 'config')
    switches = {name: _is_true(context, name) for name in graph.SWITCHES}
    nodes = []
    for executable in graph.enabled(switches, LaunchConfiguration('backend').perform(context)):
        params = graph.params_files(
            executable, config_dir, LaunchConfiguration('teleop_config').perform(context),
            daq_joystick=switches['daq_joystick'],
            commissioned=LaunchConfiguration('commissioned').perform(context))
        if executable == 'pressure_driver':
            given = {name: LaunchConfiguration(name).perform(context)
                     for name in ('backend',) + DRIVER_OPTIONS}
            # Typed as `-p name:=value` types them (YAML): true, 300, virtual.
            params.append({name: yaml.safe_load(value) for name, value in given.items()
                           if value != ''})
        backend = LaunchConfiguration('backend').perform(context)
        if graph.overrides(executable, switches, backend):
            params.append(graph.overrides(executable, switches, backend))
        # the twin is the clock itself; a params file, as -p would not outrank the files
        params.append({'use_sim_time': sim_time and executable != graph.CLOCK_SOURCE})
        extra = ({'respawn': True, 'respawn_delay': graph.RESPAWN[executable]}
                 if executable in graph.RESPAWN else {})
        nodes.append(Node(package=PACKAGE, executable=executable, name=executable,
                          parameters=params, output='screen', emulate_tty=True, **extra))
    return nodes


def _graph(context):
    """Return use_sim_time (auto: where the twin runs), joy_node and the graph's nodes."""
    switches = {name: _is_true(context, name) for name in graph.SWITCHES}
    sim_time = graph.sim_time(switches, LaunchConfiguration('backend').perform(context),
                              LaunchConfiguration('use_sim_time').perform(context))
    joy = Node(package='joy', executable='joy_node', name='joy_node',
               parameters=[{'device_id': LaunchConfiguration('joy_device'),
                            # repeat a held stick: joystick_mapper stops after joy_timeout
                            'autorepeat_rate': 20.0, 'use_sim_time': sim_time}],
               condition=IfCondition(LaunchConfiguration('joy')), output='screen')
    return [joy] + _tetrabot_nodes(context, sim_time)


def generate_launch_description():
    """Return the launch arguments and the graph, grouped in one namespace."""
    arguments = [DeclareLaunchArgument(name, default_value=default, description=text)
                 for name, default, text in ARGUMENTS]
    group = GroupAction([
        PushRosNamespace(LaunchConfiguration('namespace')),
        OpaqueFunction(function=_graph),
    ])
    return LaunchDescription(arguments + [group])
