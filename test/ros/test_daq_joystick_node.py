"""daq_joystick as a real process: Joy messages from a mock sample file."""

import math
from pathlib import Path
import time

import pytest

rclpy = pytest.importorskip('rclpy')
from sensor_msgs.msg import Joy  # noqa: E402
pytestmark = pytest.mark.ros   # node processes over DDS; all but start-up errors slow

CONFIG = Path(__file__).resolve().parents[2] / 'config'


@pytest.mark.slow
def test_joy_from_a_sample_file(start_node, ros_node, tmp_path):
    path = tmp_path / 'joy.csv'
    path.write_text('t,vx,vy,switch\n0.0,4.0,2.0,1\n60.0,4.0,2.0,1\n')
    proc = start_node('daq_joystick', '-p', 'source:=mock', '-p', f'mock.file:={path}',
                      '-p', 'x.invert:=true', '-p', 'y.span_v:=1.0', '-p', 'rate_hz:=20.0')
    got = []
    ros_node.create_subscription(Joy, 'joy', got.append, 10)
    assert ros_node.spin_until(lambda: len(got) >= 3, timeout=20), proc.output()
    msg = got[-1]
    assert list(msg.axes) == [-0.5, -1.0] and list(msg.buttons) == [1]
    assert msg.header.frame_id == 'joystick'


@pytest.mark.slow
def test_a_session_waits_for_its_subscribers_and_plays_from_its_first_row(
        start_node, ros_node, tmp_path):
    """The demo's session lost its first seconds while a new participant was discovered."""
    path = tmp_path / 'joy.csv'
    path.write_text('t,vx,vy,switch\n0.0,3.0,3.0,0\n1.0,4.0,3.0,0\n60.0,4.0,3.0,0\n')
    proc = start_node('daq_joystick', '-p', 'source:=mock', '-p', f'mock.file:={path}',
                      '-p', 'start_after_subscribers:=2', '-p', 'rate_hz:=20.0')
    first, second = [], []
    ros_node.create_subscription(Joy, 'joy', first.append, 10)
    assert ros_node.spin_until(lambda: 'on joy' in proc.output(), timeout=20), proc.output()
    # one subscriber of two: past the session's first row's end, nothing has come
    assert not ros_node.spin_until(lambda: first, timeout=2.0), proc.output()
    ros_node.create_subscription(Joy, 'joy', second.append, 10)
    assert ros_node.spin_until(lambda: len(second) >= 3, timeout=20), proc.output()
    assert list(first[0].axes) == [0.0, 0.0]        # the first row: the session's start
    assert ros_node.spin_until(lambda: list(second[-1].axes) == [0.5, 0.0], timeout=20)


@pytest.mark.slow
def test_pattern_source(start_node, ros_node):
    proc = start_node('daq_joystick', '--params-file', str(CONFIG / 'daq_joystick.yaml'),
                      '-p', 'mock.pattern:=forward')
    got = []
    ros_node.create_subscription(Joy, 'joy', got.append, 10)
    assert ros_node.spin_until(lambda: got, timeout=20), proc.output()
    assert list(got[-1].axes) == [0.0, 1.0] and list(got[-1].buttons) == [0]


def test_missing_ni_driver_is_fatal_with_a_reason(start_node):
    nidaqmx = pytest.importorskip('nidaqmx')
    try:
        nidaqmx.system.System.local().driver_version
    except nidaqmx.errors.DaqNotFoundError:
        pass
    else:  # pragma: no cover - a machine with NI-DAQmx
        pytest.skip('NI-DAQmx is installed here')
    proc = start_node('daq_joystick', '-p', 'source:=nidaqmx')
    assert proc.wait(timeout=20) == 2
    assert 'NI-DAQmx driver not found' in proc.output()


BROKEN_WIRE = """t,vx,vy,switch
0.0,3.0,5.0,0
3.0,nan,1.0,0
6.0,3.0,3.0,0
9.0,3.0,3.0,0
"""


def trimpot_status(arrays, axis):
    """Return the statuses of ``axis``'s trimpot in the received DiagnosticArrays."""
    return [s for a in arrays for s in a.status if s.name == f'daq_joystick: {axis} trimpot']


@pytest.mark.slow
def test_a_nan_voltage_is_refused_warned_and_reported(start_node, ros_node, tmp_path):
    """A broken x wire (NaN volts): no Joy for it, throttled warning, /diagnostics ERROR."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    path = tmp_path / 'broken.csv'
    path.write_text(BROKEN_WIRE)                 # forward, broken x wire, centred; looped
    start = time.monotonic()
    proc = start_node('daq_joystick', '-p', f'mock.file:={path}', '-p', 'rate_hz:=20.0',
                      '-p', 'diagnostics_rate_hz:=5.0')
    joys, diags = [], []
    ros_node.create_subscription(Joy, 'joy', joys.append, 100)
    ros_node.create_subscription(DiagnosticArray, '/diagnostics', diags.append, QoSProfile(
        depth=100, reliability=ReliabilityPolicy.RELIABLE))

    def x_level(level, since=0):
        return any(s.level == level for s in trimpot_status(diags[since:], 'x'))

    assert ros_node.spin_until(lambda: x_level(DiagnosticStatus.ERROR), 30), proc.output()
    error = next(s for s in trimpot_status(diags, 'x') if s.level == DiagnosticStatus.ERROR)
    values = {kv.key: kv.value for kv in error.values}
    assert values['volts'] == 'nan' and 'outside 0.75..5.25 V' in error.message, error
    mark_joy, mark_diag = len(joys), len(diags)
    assert ros_node.spin_until(lambda: x_level(DiagnosticStatus.OK, mark_diag) and any(
        list(m.axes) == [0.0, 0.0] for m in joys[mark_joy:]), 30), proc.output()
    assert ros_node.spin_until(lambda: any(list(m.axes) == [0.0, 1.0] for m in joys), 30)
    # the broken-wire rows (x NaN, y 1 V) never reach joy, not even as a clamped deflection
    assert all(math.isfinite(a) for m in joys for a in m.axes)
    assert not any(m.axes[1] == -1.0 for m in joys), [list(m.axes) for m in joys]
    assert all(s.level == DiagnosticStatus.OK for s in trimpot_status(diags, 'y')
               if s.message != 'no sample yet')
    elapsed = time.monotonic() - start
    warnings = proc.output().count('refused joystick sample')
    assert 1 <= warnings <= elapsed + 1, proc.output()    # at most one a second (60 samples)
    assert 'x trimpot nan V is outside' in proc.output()


@pytest.mark.slow
def test_a_broken_wire_stops_the_robot_through_the_mappers_joy_timeout(
        start_node, ros_node, tmp_path):
    """With the stick forward, x goes NaN for good: the mapper commands stop once."""
    from sensor_msgs.msg import JointState
    from tetrabot_ros.interfaces import MODES
    from tetrabot_ros.model.gait import Mode
    path = tmp_path / 'broken.csv'
    path.write_text('t,vx,vy,switch\n0.0,3.0,5.0,0\n5.0,nan,5.0,0\n600.0,nan,5.0,0\n')
    mapper = start_node('joystick_mapper', *(a for f in ('tetrabot.yaml', 'teleop.yaml',
                                                         'daq_console.yaml')
                                             for a in ('--params-file', str(CONFIG / f))))
    commands = []
    ros_node.create_subscription(JointState, 'gait/command', lambda m: commands.append(
        MODES[int(dict(zip(m.name, m.position))['mode'])]), 100)
    assert ros_node.spin_until(lambda: ros_node.count_publishers('gait/command'), 20)
    joystick = start_node('daq_joystick', '-p', f'mock.file:={path}', '-p', 'rate_hz:=20.0')
    assert ros_node.spin_until(lambda: Mode.FORWARD in commands, 20), \
        mapper.output() + joystick.output()
    assert ros_node.spin_until(lambda: commands[-1] is Mode.STOP, 20), commands
    mark = len(commands)
    ros_node.spin_until(lambda: False, 1.0)
    assert commands[mark:] == []                 # one stop, then silence
    assert set(commands) == {Mode.FORWARD, Mode.STOP}
    assert 'no Joy for 0.5 s' in mapper.output()
