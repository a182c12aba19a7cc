"""
Every node spins on the executor its ``executor`` parameter names; the gait timer's deadlines.

``events`` (the default) is rclpy's EventsExecutor, ``single`` SingleThreadedExecutor;
another value stops the node at start-up with one [FATAL] line that says what to give.
"""

from conftest import CONFIG
import numpy as np
import pytest
from tetrabot_ros.tools import graph

CONTROL_PATH = ('joystick_mapper', 'gait_generator')
DEADLINE_S = 30.0   # generous: start-up is about a second


def params_args(executable):
    """Return the --params-file arguments the launch file gives ``executable``."""
    args = []
    for path in graph.params_files(executable, CONFIG):
        args += ['--params-file', str(path)]
    return args


def node_class(executable):
    """Return the node class of ``executable``."""
    if executable == 'gait_generator':
        from tetrabot_ros.ros.gait_generator import GaitGeneratorNode
        return GaitGeneratorNode
    from tetrabot_ros.ros.joystick_mapper import JoystickMapperNode
    return JoystickMapperNode


@pytest.mark.ros
@pytest.mark.parametrize('executable', CONTROL_PATH)
@pytest.mark.parametrize('given, expected', [((), 'EventsExecutor'),
                                             (('-p', 'executor:=events'), 'EventsExecutor'),
                                             (('-p', 'executor:=single'),
                                              'SingleThreadedExecutor')])
def test_the_executor_parameter_chooses_the_executor(ros_env, executable, given, expected):
    from tetrabot_ros.ros.session import initialised, spinning

    argv = [executable, '--ros-args', *params_args(executable), *given]
    with initialised(argv):
        with spinning(node_class(executable)) as (node, executor):
            assert type(executor).__name__ == expected
            assert node.get_parameter('executor').value == (given[1].split('=')[1]
                                                            if given else 'events')


@pytest.mark.ros
@pytest.mark.parametrize('executable', [name for name, _, _ in graph.NODES])
def test_an_unknown_executor_stops_the_node_with_a_reason(start_node, tmp_path, executable):
    """Every node reads the one ``executor`` parameter and spins on what it names."""
    free_port = ('-p', 'port:=0') if executable == 'operator_console' else ()
    # a params file under the node key: config/driver.yaml sets the driver's there
    threaded = tmp_path / 'threaded.yaml'
    threaded.write_text(f'/**/{executable}:\n  ros__parameters:\n    executor: threaded\n')
    proc = start_node(executable, *params_args(executable), '--params-file', str(threaded),
                      *free_port)
    try:
        status = proc.wait(timeout=DEADLINE_S)
    except Exception:  # still running: the value was ignored
        pytest.fail(f'{executable} did not stop:\n{proc.output()}')
    out = proc.output()
    fatal = [line for line in out.splitlines() if '[FATAL]' in line]
    assert status == 2, out
    assert len(fatal) == 1 and 'Traceback' not in out, out
    assert "executor must be events or single, not 'threaded'" in fatal[0], out


@pytest.mark.ros   # rclpy messages and serialization
def test_a_refilled_message_is_the_message_built_fresh():
    """The tick's serialized messages are the bytes of ones built anew, stamps and all."""
    import numpy as np
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import JointState
    from tetrabot_ros.interfaces import STATE_NAMES
    from tetrabot_ros.ros.messages import Preallocated, pressure_buffer, pressure_msg

    rng = np.random.default_rng(14)
    pressure = pressure_buffer()
    state = Preallocated(JointState(name=list(STATE_NAMES)), 'position', len(STATE_NAMES))
    assert state.fill(np.zeros(len(STATE_NAMES))) == serialize_message(state.msg) == \
        serialize_message(JointState(name=list(STATE_NAMES),
                                     position=[0.0] * len(STATE_NAMES)))
    view = pressure.values
    for k in range(5):
        values = rng.uniform(-1e6, 1e6, 12)
        values[3] = np.nan   # NaN travels as before, for the driver to refuse
        assert pressure.fill(values) == serialize_message(pressure_msg(values))
        positions = rng.uniform(-10, 10, len(STATE_NAMES)).tolist()
        sec, nanosec = 1_700_000_000 + k, 999_999_999 - k
        state.set_stamp(sec, nanosec)
        fresh = JointState(name=list(STATE_NAMES), position=positions)
        fresh.header.stamp.sec, fresh.header.stamp.nanosec = sec, nanosec
        assert state.fill(positions) == serialize_message(fresh)
        back = deserialize_message(state.fill(positions), JointState)
        assert list(back.position) == positions and back.header.stamp == fresh.header.stamp
    assert pressure.values is view   # rewritten in place, not replaced
    with pytest.raises(ValueError):
        pressure.fill(np.zeros(11))       # a wrong count is an error, not a short message


PERIOD_NS = 10_000_000   # config/teleop.yaml: rate_hz 100
STALL_S = 0.06           # a stall of six periods (the process stopped)


def grid_residuals(stamps_ns, reference):
    """Return each stamp's offset [ns] from the nearest point of the grid through ``reference``."""
    offsets = (np.asarray(stamps_ns) - reference + PERIOD_NS // 2) % PERIOD_NS
    return offsets - PERIOD_NS // 2


@pytest.mark.ros
@pytest.mark.slow   # a 4 s run of a node per executor
@pytest.mark.parametrize('kind', ('events', 'single'))
def test_the_gait_timer_keeps_absolute_deadlines_and_skips_after_a_stall(
        start_node, ros_node, kind):
    """
    Tick k comes at t0 + k period (+ its lateness): no drift, and no catch-up after a stall.

    rcl's timer (both executors call rcl_timer_call) advances its deadline by whole
    periods and, when late by more than one, skips to the next one ahead of now. A
    timer that scheduled each tick from the last call would drift by the callback's
    latency every tick; one that caught up would fire the missed ticks back to back.
    The node steps on the timer alone here (no command: no step-now restart).
    """
    import os
    import signal

    from sensor_msgs.msg import JointState

    ns = f'/timer{os.getpid()}_{kind}'
    node = start_node('gait_generator', '-r', f'__ns:={ns}', *params_args('gait_generator'),
                      '-p', f'executor:={kind}')
    stamps = []   # limb_states header stamps: the node's clock at each timer callback [ns]
    ros_node.create_subscription(
        JointState, f'{ns}/limb_states',
        lambda m: stamps.append(m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec),
        1000)
    assert ros_node.spin_until(lambda: len(stamps) >= 50, DEADLINE_S), node.output()
    start = len(stamps)
    assert ros_node.spin_until(lambda: len(stamps) - start >= 300, DEADLINE_S), node.output()
    steady = np.array(stamps[start:start + 300])
    # the grid's phase: the median offset of the first 50 ticks from the first one's grid
    reference = steady[0] + int(np.median(grid_residuals(steady[:50], steady[0])))
    residual = grid_residuals(steady, reference)
    # absolute deadlines: the ticks stay on the grid over the 3 s. A timer that drifted
    # even 35 us a tick would have slid a whole period by now and spread the offsets
    # evenly over +-5 ms.
    assert np.mean(np.abs(residual) < 2_000_000) > 0.75, np.percentile(residual, [5, 50, 95])
    assert abs(np.median(residual[-100:]) - np.median(residual[:100])) < 500_000

    before = len(stamps)
    node.signal(signal.SIGSTOP)
    try:
        ros_node.spin_until(lambda: False, timeout=STALL_S)   # the stall itself
    finally:
        node.signal(signal.SIGCONT)
    assert ros_node.spin_until(lambda: len(stamps) - before >= 100, DEADLINE_S), node.output()
    after = np.array(stamps[before - 1:])
    intervals = np.diff(after)
    assert intervals.max() >= 0.8 * STALL_S * 1e9, 'the stall did not show'
    # no burst: two intervals in a row under 2 ms would take a tick late by more than
    # a period, which the deadline skips instead of calling again
    short = intervals < 2_000_000
    assert not (short[1:] & short[:-1]).any(), intervals[:20]
    # and the ticks after the stall are on the same grid as before it
    assert abs(np.median(grid_residuals(after[-50:], reference))) < 1_000_000
