"""
Flake8 as ament_flake8 runs it in ROS 2 packages: ament's configuration and plugins.

The same check as the ``test_flake8.py`` that ``ros2 pkg create --build-type
ament_python`` writes, over the package's Python: line length 99, google import
order, single quotes, docstrings (flake8-docstrings), builtins and comprehensions.
"""

import configparser
import importlib.metadata
from pathlib import Path

import ament_flake8.main
from ament_flake8.main import main_with_errors
import pytest

ROOT = Path(__file__).resolve().parents[1]
LINTED = ('tetrabot_ros', 'test', 'benchmarks', 'launch', 'setup.py')
# What ament_flake8's package.xml depends on in ROS 2 Jazzy; its PyPI wheel does not,
# and flake8 skips the checks of a plugin that is not installed without a word.
AMENT_FLAKE8_PLUGINS = ('flake8-builtins', 'flake8-comprehensions', 'flake8-docstrings',
                        'flake8-import-order', 'flake8-quotes')


def _normalized(name):
    return name.lower().replace('_', '-')


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8_has_the_plugins_ament_uses():
    loaded = {_normalized(ep.dist.metadata['Name'])
              for ep in importlib.metadata.entry_points(group='flake8.extension')}
    missing = [name for name in AMENT_FLAKE8_PLUGINS if name not in loaded]
    assert not missing, f'flake8 plugins not installed (they are in .[test]): {missing}'


def _ament_config_run_serially(tmp_path):
    """
    Write ament's flake8 configuration with ``jobs = 1``; return its path.

    flake8 otherwise forks a process pool from the test process, which has threads
    once rclpy or numpy is imported (conftest imports rclpy under ./run test).
    """
    ament_ini = Path(ament_flake8.main.__file__).parent / 'configuration' / 'ament_flake8.ini'
    config = configparser.ConfigParser()
    assert config.read(ament_ini), f'no {ament_ini}'
    config['flake8']['jobs'] = '1'
    path = tmp_path / 'ament_flake8.ini'
    with open(path, 'w') as f:
        config.write(f)
    return path


@pytest.mark.flake8
@pytest.mark.linter
@pytest.mark.slow   # the whole tree
def test_flake8(monkeypatch, capsys, tmp_path):
    config = _ament_config_run_serially(tmp_path)
    monkeypatch.chdir(ROOT)  # ament_flake8 skips dot and underscore folders of the cwd
    rc, errors = main_with_errors(
        argv=['--config', str(config), *(p for p in LINTED if (ROOT / p).exists())])
    out = capsys.readouterr().out
    checked = {(ROOT / line[2:]).resolve()
               for line in out.split('Checked files:')[-1].splitlines()
               if line.startswith('* ')}
    cli = ROOT / 'tetrabot_ros' / 'tools' / 'cli.py'
    for expected in (ROOT / 'setup.py', cli, Path(__file__)):
        assert expected in checked, f'flake8 did not check {expected}'
    if rc != 0:
        pytest.fail(f'Found {len(errors)} code style errors / warnings:\n' + '\n'.join(errors),
                    pytrace=False)
