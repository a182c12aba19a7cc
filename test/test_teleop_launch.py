"""
launch/teleop.launch.py: what it starts exists, and it builds where launch_ros is installed.

The static checks read the file's tables without importing ``launch`` (not installed
from PyPI); where launch_ros is importable the description is built and inspected.
"""

import ast
import importlib.metadata
import importlib.util
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
LAUNCH = ROOT / 'launch' / 'teleop.launch.py'


def _tables():
    """Return the module-level literal tables of the launch file by name."""
    tree = ast.parse(LAUNCH.read_text())
    out = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1:
            name = getattr(node.targets[0], 'id', None)
            if name in ('ARGUMENTS', 'TETRABOT_NODES'):
                out[name] = ast.literal_eval(node.value)
    return out


def test_launch_tables_name_real_executables_configs_and_arguments():
    tables = _tables()
    arguments = {name for name, _, _ in tables['ARGUMENTS']}
    assert {'namespace', 'use_sim_time', 'backend', 'driver', 'depth', 'joy'} <= arguments
    scripts = {ep.name for ep in importlib.metadata.entry_points(group='console_scripts')
               if ep.value.startswith('tetrabot_ros.')}
    for executable, params_file, enabled_by in tables['TETRABOT_NODES']:
        assert executable in scripts, f'{executable} is not a console script of ours'
        assert params_file in arguments or (ROOT / 'config' / params_file).is_file(), params_file
        assert enabled_by is None or enabled_by in arguments
    started = {e for e, _, _ in tables['TETRABOT_NODES']}
    assert {'joystick_mapper', 'gait_generator', 'pressure_driver', 'stereo_depth'} <= started


def test_teleop_config_has_a_section_per_teleop_node():
    data = yaml.safe_load((ROOT / 'config' / 'teleop.yaml').read_text())
    assert set(data) == {'/**/joystick_mapper', '/**/gait_generator'}
    assert all(set(section) == {'ros__parameters'} for section in data.values())


def test_launch_description_builds():
    pytest.importorskip('launch_ros')
    from launch.actions import DeclareLaunchArgument, GroupAction
    from launch_ros.actions import Node

    spec = importlib.util.spec_from_file_location('teleop_launch', LAUNCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    description = module.generate_launch_description()
    declared = {e.name for e in description.entities if isinstance(e, DeclareLaunchArgument)}
    assert declared == {name for name, _, _ in module.ARGUMENTS}
    group = [e for e in description.entities if isinstance(e, GroupAction)]
    nodes = [e for e in group[0].get_sub_entities() if isinstance(e, Node)]
    assert len(nodes) == len(module.TETRABOT_NODES) + 1        # and joy_node
