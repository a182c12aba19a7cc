"""
The teleop graph table (tetrabot_ros.tools.graph) and launch/teleop.launch.py built on it.

The static checks read the launch file's argument table without importing ``launch``.
The others run ``ros2 launch`` for real on the colcon build (test/labpc.py): the
nodes as processes, checked with ``ros2 node list``, ``ros2 param`` and ``ros2 service``,
the rates from the publisher's own times (``ros2 topic hz`` printed alongside), stopped
with SIGINT, the driver respawned after a backend loss.
"""

import ast
import contextlib
import importlib.metadata
import importlib.util
import json
import os
from pathlib import Path
import signal
import statistics
import uuid

import labpc
import pytest
from tetrabot_ros.interfaces import stamp_seconds
from tetrabot_ros.tools import graph
from tetrabot_ros.tools.graph import processes
import yaml

ROOT = Path(__file__).resolve().parents[2]
LAUNCH = ROOT / 'launch' / 'teleop.launch.py'


def _arguments():
    """Return the launch file's ARGUMENTS table without importing launch."""
    for node in ast.parse(LAUNCH.read_text()).body:
        if isinstance(node, ast.Assign) and getattr(node.targets[0], 'id', '') == 'ARGUMENTS':
            return ast.literal_eval(node.value)
    raise AssertionError('launch file has no ARGUMENTS table')


def test_graph_names_real_executables_configs_and_launch_arguments():
    arguments = {name for name, _, _ in _arguments()}
    assert {'namespace', 'use_sim_time', 'backend', 'driver', 'depth', 'joy',
            'teleop_config'} <= arguments
    assert set(graph.SWITCHES) <= arguments
    scripts = {ep.name for ep in importlib.metadata.entry_points(group='console_scripts')
               if ep.value.startswith('tetrabot_ros.')}
    for executable, files, switch in graph.NODES:
        assert executable in scripts, f'{executable} is not a console script of ours'
        for path in graph.params_files(executable, ROOT / 'config', daq_joystick=True):
            assert Path(path).is_file(), path
        assert switch is None or switch in graph.SWITCHES
    assert set(graph.enabled()) == {'joystick_mapper', 'gait_generator', 'pressure_driver',
                                    'robot_markers'}
    assert 'stereo_depth' in graph.enabled({'depth': True})


def test_params_files_order_and_the_daq_console():
    files = graph.params_files('joystick_mapper', '/c', 'mine.yaml', daq_joystick=True)
    assert files == ['/c/tetrabot.yaml', '/c/mine.yaml', '/c/daq_console.yaml']
    assert graph.params_files('gait_generator', '/c', daq_joystick=True) == [
        '/c/tetrabot.yaml', '/c/teleop.yaml']
    assert graph.params_files('robot_markers', '/c') == ['/c/tetrabot.yaml']
    measured = '/lab/commission/regulators.yaml'
    for node in ('pressure_driver', 'gait_generator', 'twin'):
        assert graph.params_files(node, '/c', commissioned=measured)[-1] == measured
    assert measured not in graph.params_files('joystick_mapper', '/c', commissioned=measured)
    with pytest.raises(ValueError):
        graph.params_files('joy_node', '/c')


def test_teleop_config_has_a_section_per_teleop_node():
    data = yaml.safe_load((ROOT / 'config' / 'teleop.yaml').read_text())
    assert set(data) == {'/**/joystick_mapper', '/**/gait_generator'}
    assert all(set(section) == {'ros__parameters'} for section in data.values())
    console = yaml.safe_load((ROOT / 'config' / 'daq_console.yaml').read_text())
    assert set(console) == {'/**/joystick_mapper'}
    mapper = data['/**/joystick_mapper']['ros__parameters']
    assert set(console['/**/joystick_mapper']['ros__parameters']) <= set(mapper)


def test_launch_description_builds(tmp_path_factory, monkeypatch):
    labpc.ros2_path()
    env = labpc.lab_env(labpc.workspace(tmp_path_factory), os.environ)
    monkeypatch.setenv('AMENT_PREFIX_PATH', env['AMENT_PREFIX_PATH'])   # the share/ found
    from launch import LaunchContext
    from launch.actions import DeclareLaunchArgument, GroupAction, OpaqueFunction
    from launch_ros.actions import Node

    spec = importlib.util.spec_from_file_location('teleop_launch', LAUNCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    description = module.generate_launch_description()
    declared = {e.name for e in description.entities if isinstance(e, DeclareLaunchArgument)}
    assert declared == {name for name, _, _ in module.ARGUMENTS}
    group = [e for e in description.entities if isinstance(e, GroupAction)][0]
    graph_fn = [e for e in group.get_sub_entities() if isinstance(e, OpaqueFunction)]
    assert len(graph_fn) == 1                                 # the graph, chosen at launch
    context = LaunchContext()                                  # the arguments' defaults
    context.launch_configurations.update({name: default for name, default, _ in
                                          module.ARGUMENTS})
    entities = graph_fn[0].execute(context)
    names = [e.node_executable for e in entities if isinstance(e, Node)]
    assert names[0] == 'joy_node' and 'gait_generator' in names and 'twin' not in names


NAMESPACE = 'robot1'
#: The issue's launch cases: the console joystick, with and without depth, and CAN.
DAQ = ('joy:=false', 'daq_joystick:=true', f'namespace:={NAMESPACE}')
CASES = {
    'mock': (DAQ, {'daq_joystick': True}),
    'mock+depth': (DAQ + ('depth:=true',), {'daq_joystick': True, 'depth': True}),
    'can': (DAQ + ('backend:=can', 'can.interface:=virtual', 'can.simulate_board:=true'),
            {'daq_joystick': True}),
    'sim': (DAQ + ('backend:=sim',), {'daq_joystick': True, 'twin': True}),
}
RATE_HZ, RATE_TOLERANCE = 100.0, 0.10    # pressure/command: the gait's rate_hz +- 10 %
RATE_COUNT, RATE_TIMEOUT_S = 600, 30.0   # consecutive messages the rates are taken over
STOP_S = 5.0                             # Ctrl-C ends every process within this
SAFE_STATE_LINE = 'shutdown: wrote the safe state'


class Graph:
    """The launched graph of one case and the checks every case shares."""

    def __init__(self, children, env, tmp_path, arguments, switches, may_die=False):
        self.env = env
        self.tmp_path = tmp_path
        self.launch = labpc.Launch(children, env, tmp_path / 'launch.log', *arguments)
        self.expected = {f'/{NAMESPACE}/{exe}' for exe in graph.enabled(switches)}
        # A node that died at start-up (unless a fault is injected) ends the wait at once.
        died = (lambda: False) if may_die else (
            lambda: 'process has died' in self.launch.output())
        up = processes.wait_for(lambda: self.expected <= self.launch.nodes() or died(), 60)
        up = up and not died()
        assert up, f'nodes missing from ros2 node list:\n{self.launch.output()}'

    def rates(self, node):
        """
        Return the times of pressure/command and limb_states, and ``ros2 topic hz``'s rates.

        The times (labpc.publish_times) of RATE_COUNT consecutive messages to ``node``
        (reliable): the commands' DDS source timestamps and the limb states' header
        stamps (the step times), both the publisher's. ``ros2 topic hz`` (200-message
        rates, from its own receive times) runs meanwhile, as a user would run it.
        """
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray

        topic = f'/{NAMESPACE}/pressure/command'
        commands = labpc.publish_times(node, Float64MultiArray, topic)
        limbs = labpc.publish_times(node, JointState, f'/{NAMESPACE}/limb_states',
                                    lambda m: stamp_seconds(m.header.stamp.sec,
                                                            m.header.stamp.nanosec))
        enough = []

        def measure():
            enough.append(node.spin_until(
                lambda: min(len(commands), len(limbs)) >= RATE_COUNT, RATE_TIMEOUT_S))

        hz = labpc.topic_rate(self.env, topic, self.tmp_path / 'hz.log', during=measure)
        assert enough[0], (f'{len(commands)} pressure/command, {len(limbs)} limb_states '
                           f'in {RATE_TIMEOUT_S} s:\n{self.launch.output()}')
        return commands[:RATE_COUNT], limbs[:RATE_COUNT], hz

    def interrupt(self):
        """Ctrl-C: every process gone within STOP_S, the driver's safe state in the log."""
        elapsed = self.launch.interrupt(STOP_S)
        left = labpc.leftovers(self.env, daemon=False)
        assert not left and elapsed <= STOP_S, f'after {elapsed:.1f} s still running: {left}'
        assert self.launch.output().count(SAFE_STATE_LINE) >= 1, self.launch.output()


@pytest.fixture
def lab(tmp_path_factory, ros_env):
    """Yield (environment, Children) for one launch; ros2's daemon stopped, nothing left."""
    ws = labpc.workspace(tmp_path_factory)
    env = labpc.lab_env(ws, ros_env)
    try:
        with processes.Children(timeout=STOP_S) as children:
            yield env, children
    finally:
        labpc.stop_daemon(env)
        gone = processes.wait_for(lambda: not labpc.leftovers(env), 10)
        left = labpc.leftovers(env)
        for pid, _ in left:    # the next test may get this domain: leave it nothing running
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        assert gone, f'left running: {left}'


def _check_rate(topic, times):
    """Check the publisher's mean rate over ``times``; return it with its intervals."""
    rate = labpc.mean_rate(times)
    steps = [b - a for (_, a), (_, b) in zip(times, times[1:])]
    text = (f'{topic} {rate:.2f} Hz (intervals median {statistics.median(steps) * 1e3:.1f}'
            f', longest {max(steps) * 1e3:.1f} ms)')
    low, high = RATE_HZ * (1 - RATE_TOLERANCE), RATE_HZ * (1 + RATE_TOLERANCE)
    assert low <= rate <= high, f'published at {text}'
    return text


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize('case', sorted(CASES))
def test_launch_case_runs_every_node_at_100_hz_and_stops_on_ctrl_c(
        case, lab, tmp_path, ros_node):
    env, children = lab
    arguments, switches = CASES[case]
    if case == 'can':   # a virtual bus of this test's own
        arguments += (f'can.channel:=launch-{uuid.uuid4().hex[:8]}',)
    g = Graph(children, env, tmp_path, arguments, switches)
    if case in ('can', 'sim'):
        # the node is listed before its start-up line (the sim driver first waits for
        # the twin's answer): wait for the line
        assert processes.wait_for(lambda: f'backend {case}' in g.launch.output(), 30), \
            g.launch.output()
    commands, limbs, hz = g.rates(ros_node)
    print(f'{case}: ros2 topic hz {hz} Hz')
    if switches.get('twin'):
        # on the twin's /clock: 100 Hz of simulated time, the header stamps' time base;
        # the source timestamps are wall time, 100 Hz times however fast the twin steps
        assert limbs[-1][1] < 1e6, f'limb_states stamped {limbs[-1][1]} s: not the twin time'
        wall = labpc.mean_rate(commands)
        print(f'{case}: pressure/command {wall:.2f} Hz of wall time by source timestamps')
    else:
        print(f'{case}: {_check_rate("pressure/command", commands)} by source timestamps')
    print(f'{case}: {_check_rate("limb_states", limbs)} by header stamps')
    g.interrupt()


@pytest.mark.ros
@pytest.mark.slow
def test_param_set_shows_on_orientation_and_remap_next_succeeds(lab, tmp_path, ros_node):
    from rclpy import qos
    from std_msgs.msg import String

    env, children = lab
    g = Graph(children, env, tmp_path, CASES['mock'][0], CASES['mock'][1])
    seen = []
    latched = qos.QoSProfile(depth=1, reliability=qos.ReliabilityPolicy.RELIABLE,
                             durability=qos.DurabilityPolicy.TRANSIENT_LOCAL)
    ros_node.create_subscription(String, f'/{NAMESPACE}/orientation',
                                 lambda m: seen.append(json.loads(m.data)), latched)

    proc = labpc.ros2(env, 'param', 'set', f'/{NAMESPACE}/gait_generator', 'top_limb', '4')
    assert proc.returncode == 0 and 'successful' in proc.stdout, proc.stdout + proc.stderr
    assert ros_node.spin_until(lambda: seen and seen[-1]['top_limb'] == 4, 20), seen

    before = len(seen)
    proc = labpc.ros2(env, 'service', 'call', f'/{NAMESPACE}/remap_next',
                      'std_srvs/srv/Trigger')
    assert proc.returncode == 0 and 'success=True' in proc.stdout, proc.stdout + proc.stderr
    assert ros_node.spin_until(lambda: len(seen) > before, 20), seen
    g.interrupt()


@pytest.mark.ros
@pytest.mark.slow
def test_backend_loss_gets_the_driver_respawned_and_commands_flow_again(
        lab, tmp_path, ros_node):
    from rclpy import qos
    from std_msgs.msg import Float64MultiArray

    env, children = lab
    # 600 good writes (4 s at 100 Hz commands + 50 Hz re-writes), then LinkLost; every
    # respawned driver lives as long, so a loaded machine's slow start and discovery
    # still leave it seconds of publishing
    arguments = CASES['mock'][0] + ('mock.fault:=link_lost', 'mock.fault_after:=600')
    g = Graph(children, env, tmp_path, arguments, CASES['mock'][1], may_die=True)
    measured = []
    reliable = qos.QoSProfile(depth=10, reliability=qos.ReliabilityPolicy.RELIABLE)
    ros_node.create_subscription(Float64MultiArray, f'/{NAMESPACE}/pressure/measured',
                                 lambda m: measured.append(m), reliable)

    def respawned():
        ros_node.spin_until(lambda: False, 0.1)
        return len(g.launch.started().get('pressure_driver', ())) >= 2

    assert processes.wait_for(respawned, 30), g.launch.output()
    out = g.launch.output()
    assert 'backend lost' in out and 'safe state written' in out, out
    assert 'process has died' in out and 'exit code 1' in out, out
    count = len(measured)
    assert ros_node.spin_until(lambda: len(measured) >= count + 20, 30), \
        (f'{len(measured) - count} pressure/measured from the respawned driver(s) in 30 s '
         f'({count} before):\n{g.launch.output()}')
    g.interrupt()
