"""
The ``tetrabot`` subcommands follow one convention and answer ``--help`` without ROS.

The convention (tetrabot_ros/tools/cli.py): one module per subcommand in
tools/commands/, its docstring's first line the help, ``add_arguments`` and ``run``.
"""

import importlib
import subprocess
import sys

import pytest
from tetrabot_ros.tools import cli


@pytest.mark.parametrize('name', cli.SUBCOMMANDS)
def test_every_subcommand_module_follows_the_convention(name):
    module = importlib.import_module(f'tetrabot_ros.tools.commands.{name}')
    first = module.__doc__.strip().splitlines()[0]
    assert first.startswith(f'``tetrabot {name}``: '), first
    assert callable(module.add_arguments) and callable(module.run)
    parser = cli.build_parser()
    args = parser.parse_args([name] + (['x'] if name == 'replay' else [])
                             + (['x', '-o', 'y'] if name == 'offline' else [])
                             + (['--images', 'x'] if name == 'calibrate' else []))
    assert args.func is module.run
    summary, _ = cli.describe(module)
    # argparse wraps to the terminal's width, at spaces and after hyphens
    assert ''.join(summary.split()) in ''.join(parser.format_help().split())


def test_every_help_answers_without_rclpy_numpy_or_opencv():
    code = ('import sys\n'
            "for m in ('rclpy', 'numpy', 'cv2', 'mcap'):\n"
            '    sys.modules[m] = None\n'
            'from tetrabot_ros.tools.cli import main, SUBCOMMANDS\n'
            'for name in ("",) + SUBCOMMANDS:\n'
            '    try:\n'
            '        main([name, "--help"] if name else ["--help"])\n'
            '    except SystemExit as done:\n'
            '        assert done.code == 0, (name, done.code)\n'
            'print("all answered")\n')
    res = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=60)
    assert res.returncode == 0 and 'all answered' in res.stdout, res.stderr[-2000:]
