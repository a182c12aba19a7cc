"""
The control-path nodes spin on the executor their ``executor`` parameter names.

``events`` (the default) is rclpy's EventsExecutor, ``single`` SingleThreadedExecutor;
another value stops the node at start-up with one [FATAL] line that says what to give.
"""

from conftest import CONFIG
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
@pytest.mark.parametrize('executable', CONTROL_PATH)
def test_an_unknown_executor_stops_the_node_with_a_reason(start_node, executable):
    proc = start_node(executable, *params_args(executable), '-p', 'executor:=threaded')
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
    """The tick's preallocated messages serialise to the bytes of ones built anew."""
    import numpy as np
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from tetrabot_ros.interfaces import STATE_NAMES
    from tetrabot_ros.ros.messages import Preallocated, pressure_buffer, pressure_msg

    rng = np.random.default_rng(14)
    pressure = pressure_buffer()
    state = Preallocated(JointState(name=list(STATE_NAMES)), 'position', len(STATE_NAMES))
    storage = pressure.msg.data
    for _ in range(5):
        values = rng.uniform(-1e6, 1e6, 12)
        values[3] = np.nan   # NaN travels as before, for the driver to refuse
        assert serialize_message(pressure.fill(values)) == \
            serialize_message(pressure_msg(values))
        positions = rng.uniform(-10, 10, len(STATE_NAMES)).tolist()
        assert serialize_message(state.fill(positions)) == \
            serialize_message(JointState(name=list(STATE_NAMES), position=positions))
    assert pressure.msg.data is storage   # refilled in place, not replaced
    with pytest.raises(ValueError):
        pressure.fill(np.zeros(11))       # a wrong count is an error, not a short message
