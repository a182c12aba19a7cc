"""
Every node executable refuses bad parameters and params files with one [FATAL] line.

Each node is started as a user starts it (its console script, its real params files
from ``tetrabot_ros.tools.graph``), then given one bad layer: a string for a float
parameter in a later params file, a params file that does not exist, a file that
is not YAML, or one without ``ros__parameters``. It must exit with status 2 and say
what is wrong in one line, without a traceback.
"""

from conftest import CONFIG
import pytest
from tetrabot_ros.model.params import (node_key_matches, ParamError, parameter_source,
                                       params_file_sections, rcl_scalar, ros_arg_layers)
from tetrabot_ros.tools import graph

#: Every node executable and a float parameter it declares from its params files.
NODES = {
    'pressure_driver': 'max_pressure_bar',
    'daq_joystick': 'rate_hz',
    'stereo_camera': 'fps',
    'stereo_depth': 'uniqueness_ratio',
    'joystick_mapper': 'limb_length',
    'gait_generator': 'limb_length',
    'robot_markers': 'limb_length',
    'operator_console': 'max_fps',
    'twin': 'real_time_factor',
}
DEADLINE_S = 30.0   # generous: start-up is about a second


def test_every_node_executable_is_covered():
    assert set(NODES) == {exe for exe, _, _ in graph.NODES}


def real_params(executable):
    """Return the --params-file arguments the launch file gives ``executable``."""
    args = []
    for path in graph.params_files(executable, CONFIG):
        args += ['--params-file', str(path)]
    return args


def assert_fatal(proc, *needles):
    """Assert the process exits with status 2 and one [FATAL] line with ``needles``."""
    try:
        status = proc.wait(timeout=DEADLINE_S)
    except Exception:  # still running: the bad layer was ignored
        pytest.fail(f'{proc.argv[0]} did not stop:\n{proc.output()}')
    out = proc.output()
    fatal = [line for line in out.splitlines() if '[FATAL]' in line]
    assert status == 2, out
    assert len(fatal) == 1, out
    assert 'Traceback' not in out, out
    for needle in needles:
        assert needle in fatal[0], out


@pytest.mark.ros   # a node process that stops at start-up: quick
@pytest.mark.parametrize('executable', sorted(NODES))
@pytest.mark.parametrize('key', ['/**', '/**/{node}'])
def test_a_string_for_a_float_in_a_later_file_stops_the_node(start_node, tmp_path, executable,
                                                             key):
    name = NODES[executable]
    bad = tmp_path / 'bad.yaml'
    bad.write_text(f'{key.format(node=executable)}:\n  ros__parameters:\n    {name}: "abc"\n')
    proc = start_node(executable, *real_params(executable), '--params-file', str(bad))
    assert_fatal(proc, f'parameter {name} must be of type float; {bad} sets it to', "'abc'")


@pytest.mark.ros   # a node process that stops at start-up: quick
@pytest.mark.parametrize('executable', sorted(NODES))
def test_a_missing_params_file_stops_the_node(start_node, tmp_path, executable):
    missing = tmp_path / 'no_such.yaml'
    proc = start_node(executable, *real_params(executable), '--params-file', str(missing))
    assert_fatal(proc, str(missing), 'No such file')


@pytest.mark.ros   # a node process that stops at start-up: quick
@pytest.mark.parametrize('executable', sorted(NODES))
def test_a_malformed_params_file_stops_the_node(start_node, tmp_path, executable):
    broken = tmp_path / 'broken.yaml'
    broken.write_text('/**:\n  ros__parameters:\n    limb_length: [0.24\n')
    proc = start_node(executable, '--params-file', str(broken))
    assert_fatal(proc, str(broken), 'invalid YAML')


@pytest.mark.ros   # a node process that stops at start-up: quick
@pytest.mark.parametrize('content, message', [
    ('', 'the file is empty'),
    ('- 1\n- 2\n', 'expected a mapping'),
    (None, 'no ros__parameters'),   # config/channels.yaml: a YAML file, not a params file
    ('/**:\n  ros__parameters: 3\n', 'must be a mapping'),
])
def test_a_file_that_is_not_a_params_file_stops_the_node(start_node, tmp_path, content,
                                                         message):
    path = CONFIG / 'channels.yaml'
    if content is not None:
        path = tmp_path / 'not_params.yaml'
        path.write_text(content)
    proc = start_node('gait_generator', '--params-file', str(path))
    assert_fatal(proc, str(path), message)


@pytest.mark.ros   # a node process that stops at start-up: quick
def test_a_directory_or_an_rcl_error_is_one_line(start_node, tmp_path):
    assert_fatal(start_node('robot_markers', '--params-file', str(tmp_path)), str(tmp_path),
                 'Is a directory')
    mixed = tmp_path / 'mixed.yaml'   # valid YAML that rcl refuses: reported as rcl says
    mixed.write_text('/**:\n  ros__parameters:\n    limb_length: [1, "a"]\n')
    assert_fatal(start_node('robot_markers', '--params-file', str(mixed)), str(mixed),
                 'Sequence should be of same type')


@pytest.mark.ros   # a node process that stops at start-up: quick
def test_a_wrong_command_line_value_names_the_argument(start_node):
    proc = start_node('robot_markers', '--params-file', str(CONFIG / 'tetrabot.yaml'),
                      '-p', 'limb_length:=abc')
    assert_fatal(proc, 'limb_length must be of type float; -p limb_length:=abc sets it')


@pytest.mark.ros   # a node process that stops at start-up: quick
def test_a_command_line_value_a_node_section_shadows_stops_the_node(start_node):
    """``-p backend:=...`` after tetrabot.yaml + driver.yaml would run on the mock."""
    proc = start_node('pressure_driver', '--params-file', str(CONFIG / 'tetrabot.yaml'),
                      '--params-file', str(CONFIG / 'driver.yaml'), '-p', 'backend:=nidaqmx')
    assert_fatal(proc, '-p backend:=nidaqmx does not take effect', 'driver.yaml', "'mock'")


@pytest.mark.ros   # a node process and one service call: quick
def test_good_layers_still_start(start_node, tmp_path, ros_node):
    from rcl_interfaces.srv import GetParameters

    later = tmp_path / 'later.yaml'   # rcl's typing: 1e-1 is a double although YAML 1.1
    later.write_text('/**:\n  ros__parameters:\n    limb_length: 3e-1\n')  # reads a string
    proc = start_node('robot_markers', '--params-file', str(CONFIG / 'tetrabot.yaml'),
                      '--params-file', str(later), '-p', 'points:=0x10')
    client = ros_node.create_client(GetParameters, '/robot_markers/get_parameters')
    assert ros_node.spin_until(lambda: client.service_is_ready() or proc.proc.poll() is not None,
                               DEADLINE_S), proc.output()
    future = client.call_async(GetParameters.Request(names=['limb_length', 'points']))
    assert ros_node.spin_until(future.done, DEADLINE_S), proc.output()
    values = future.result().values
    assert (values[0].double_value, values[1].integer_value) == (0.3, 16)


# --- the pure part: typing, node keys, layers ------------------------------------------
@pytest.mark.parametrize('text, value', [
    ('1', 1), ('0x10', 16), ('010', 8), ('08', 8.0), ('1e3', 1000.0), ('.5', 0.5),
    ('-.inf', float('-inf')), ('yes', True), ('Off', False), ('y', True), ('abc', 'abc'),
    ('null', 'null'), ('1e999', '1e999'), ('1_000', '1_000'),
])
def test_scalars_are_typed_as_rcl_types_them(text, value):
    got = rcl_scalar(text)
    assert got == value and type(got) is type(value)


@pytest.mark.parametrize('key, fqn, matches', [
    ('/**', '/gait_generator', True),
    ('/**', '/robot1/gait_generator', True),
    ('/**/gait_generator', '/robot1/gait_generator', True),
    ('/**/gait_generator', '/gait_generator', True),
    ('gait_generator', '/gait_generator', True),
    ('gait_generator', '/robot1/gait_generator', False),
    ('/*/gait_generator', '/robot1/gait_generator', True),
    ('/*/gait_generator', '/a/b/gait_generator', False),
    ('/**/joystick_mapper', '/gait_generator', False),
])
def test_node_keys_match_as_rclpy_matches_them(key, fqn, matches):
    assert node_key_matches(key, fqn) is matches


def test_layers_name_the_file_that_set_a_parameter(tmp_path):
    nested = tmp_path / 'nested.yaml'
    nested.write_text('/robot1:\n  gait_generator:\n    ros__parameters:\n'
                      '      limb_length: 0.3\n      mock: {tau_s: 0.2}\n')
    argv = ['gait_generator', '--ros-args', '-r', '__ns:=/robot1',
            '--params-file', str(CONFIG / 'tetrabot.yaml'), '--params-file', str(nested),
            '-p', 'tick:=0.02', '--', '--params-file', 'not/a/ros/arg.yaml']
    layers = ros_arg_layers(argv)
    assert [source for source, _ in layers] == [str(CONFIG / 'tetrabot.yaml'), str(nested),
                                                '-p tick:=0.02']
    fqn = '/robot1/gait_generator'
    assert parameter_source(layers, fqn, 'limb_length') == (0.3, str(nested))
    assert parameter_source(layers, fqn, 'mock.tau_s') == (0.2, str(nested))
    assert parameter_source(layers, fqn, 'tick') == (0.02, '-p tick:=0.02')
    assert parameter_source(layers, '/gait_generator', 'limb_length') == (
        0.24, str(CONFIG / 'tetrabot.yaml'))
    assert parameter_source(layers, fqn, 'rate_hz') is None
    assert params_file_sections(nested)[0][0] == '/robot1/gait_generator'


def test_rclpy_merges_node_keys_in_order_of_first_appearance(tmp_path):
    # A node key seen first in an earlier file is applied before '/**' of a later file,
    # so the later '/**' value wins, as rclpy's override dictionary does.
    later = tmp_path / 'later.yaml'
    later.write_text('/**:\n  ros__parameters:\n    max_pressure_bar: 2.0\n')
    layers = ros_arg_layers(['x', '--ros-args', '--params-file', str(CONFIG / 'driver.yaml'),
                             '--params-file', str(later)])
    assert parameter_source(layers, '/pressure_driver', 'max_pressure_bar') == (2.0, str(later))


def test_unreadable_files_raise_one_line(tmp_path):
    broken = tmp_path / 'broken.yaml'
    broken.write_text('a: [\n')
    for path, message in ((tmp_path / 'missing.yaml', 'No such file'),
                          (broken, 'invalid YAML at line 2')):
        with pytest.raises(ParamError, match=message) as err:
            ros_arg_layers(['x', '--ros-args', '--params-file', str(path)])
        assert '\n' not in str(err.value)
