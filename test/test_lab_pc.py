"""
The package on a lab PC: colcon build, ``ros2 pkg executables`` and ``ros2 run``.

Built with colcon into a temporary workspace (``labpc.workspace``) and used with the
ros2 CLI in the environment ``install/setup.sh`` gives (see test/labpc.py).
"""

import os

import labpc
import pytest

pytestmark = [pytest.mark.ros, pytest.mark.slow]


@pytest.fixture(scope='module')
def lab(tmp_path_factory):
    """Return (workspace, environment) without a domain: these commands start no node."""
    labpc.ros2_path()
    ws = labpc.workspace(tmp_path_factory)
    return ws, labpc.lab_env(ws, os.environ)


def _scripts(ws):
    return sorted(ep.name for ep in ws.installed_distribution().entry_points
                  if ep.group == 'console_scripts')


def test_ros2_pkg_executables_lists_every_console_script(lab):
    ws, env = lab
    proc = labpc.ros2(env, 'pkg', 'executables', labpc.PACKAGE)
    assert proc.returncode == 0, proc.stderr
    listed = sorted(line.split()[1] for line in proc.stdout.splitlines() if line.strip())
    assert 'tetrabot' in listed and 'pressure_driver' in listed
    assert listed == _scripts(ws), proc.stdout
    prefix = labpc.ros2(env, 'pkg', 'prefix', labpc.PACKAGE)
    assert prefix.stdout.strip() == str(ws.prefix), 'ros2 finds another install'


def test_every_executable_answers_ros2_run_help(lab, ros_env):
    ws, _ = lab
    env = labpc.lab_env(ws, ros_env)
    failures = []
    for name in _scripts(ws):
        proc = labpc.ros2(env, 'run', labpc.PACKAGE, name, '--help', timeout=60)
        if proc.returncode != 0 or 'usage' not in proc.stdout.lower():
            failures.append(f'ros2 run {labpc.PACKAGE} {name} --help: exit {proc.returncode}'
                            f'\n{proc.stdout}\n{proc.stderr}')
    assert not failures, '\n'.join(failures)
    assert not labpc.leftovers(env)
