"""
The teleop graph table (tetrabot_ros.tools.graph) and launch/teleop.launch.py built on it.

The static checks read the launch file's argument table without importing ``launch``
(not installed from PyPI); where launch_ros is importable the description is built.
"""

import ast
import importlib.metadata
import importlib.util
from pathlib import Path

import pytest
from tetrabot_ros.tools import graph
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


def test_launch_description_builds():
    pytest.importorskip('launch_ros')
    from launch.actions import DeclareLaunchArgument, GroupAction, OpaqueFunction
    from launch_ros.actions import Node

    spec = importlib.util.spec_from_file_location('teleop_launch', LAUNCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    description = module.generate_launch_description()
    declared = {e.name for e in description.entities if isinstance(e, DeclareLaunchArgument)}
    assert declared == {name for name, _, _ in module.ARGUMENTS}
    group = [e for e in description.entities if isinstance(e, GroupAction)][0]
    subs = group.get_sub_entities()
    assert any(isinstance(e, Node) for e in subs)              # joy_node
    assert any(isinstance(e, OpaqueFunction) for e in subs)    # the graph's nodes
