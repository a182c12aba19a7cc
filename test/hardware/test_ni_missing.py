"""
Without the nidaqmx package the NI features stop at start with the line that installs it.

The nodes run as real processes with ``nidaqmx`` hidden (``sys.modules['nidaqmx'] =
None`` from a sitecustomize on PYTHONPATH), as on a lab PC whose rosdep install
skipped the -pip keys; everything that does not need the cards keeps working. The
install line fits the interpreter: pip where pip may install, rosdep on an externally
managed Python (PEP 668, Ubuntu 24.04's), shown on this machine's /usr/bin/python3.
"""

import os
from pathlib import Path
import subprocess
import sys

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def no_nidaqmx_env(ros_env, tmp_path):
    """Return the test's ROS environment, with ``import nidaqmx`` failing in every process."""
    hide = tmp_path / 'hide_nidaqmx'
    hide.mkdir()
    (hide / 'sitecustomize.py').write_text("import sys\nsys.modules['nidaqmx'] = None\n")
    path = os.pathsep.join(p for p in (str(hide), ros_env.get('PYTHONPATH')) if p)
    return dict(ros_env, PYTHONPATH=path)


def _assert_fatal_with_install_line(proc):
    assert proc.wait(timeout=20) == 2, proc.output()
    fatal = [line for line in proc.output().splitlines() if '[FATAL]' in line]
    assert len(fatal) == 1, proc.output()
    assert 'the nidaqmx Python package is not installed' in fatal[0]
    # The executables run in a virtualenv here: the pip of their own interpreter.
    assert '-m pip install "tetrabot_ros[daq]"' in fatal[0], fatal[0]


@pytest.mark.ros   # node processes that stop at start-up: quick
@pytest.mark.parametrize('name, param', [('pressure_driver', 'backend:=nidaqmx'),
                                         ('daq_joystick', 'source:=nidaqmx')])
def test_ni_without_nidaqmx_stops_at_start_with_the_install_line(start_node, no_nidaqmx_env,
                                                                 name, param):
    _assert_fatal_with_install_line(start_node(name, '-p', param, env=no_nidaqmx_env))


@pytest.mark.ros
def test_the_rest_works_without_nidaqmx(start_node, ros_node, no_nidaqmx_env):
    from sensor_msgs.msg import Joy

    proc = start_node('daq_joystick', '-p', 'mock.pattern:=forward', env=no_nidaqmx_env)
    got = []
    ros_node.create_subscription(Joy, 'joy', got.append, 10)
    assert ros_node.spin_until(lambda: got, timeout=20), proc.output()
    assert list(got[-1].axes) == [0.0, 1.0]


def _install_line(python):
    code = ('import sys; sys.path.insert(0, sys.argv[1]); '
            'from tetrabot_ros.install_hint import install_line; '
            'print(install_line("daq", "python3-nidaqmx-pip"))')
    proc = subprocess.run([python, '-c', code, str(ROOT)], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.strip()


def test_an_externally_managed_python_is_told_the_rosdep_line():
    python = '/usr/bin/python3'
    marker = subprocess.run(
        [python, '-c', 'import os, sysconfig; print(os.path.isfile(os.path.join('
         'sysconfig.get_path("stdlib"), "EXTERNALLY-MANAGED")))'],
        capture_output=True, text=True, timeout=60) if os.access(python, os.X_OK) else None
    if marker is None or marker.stdout.strip() != 'True':
        pytest.skip(f'{python} is not an externally managed Python (PEP 668) here')
    line = _install_line(python)
    assert 'PIP_BREAK_SYSTEM_PACKAGES=1 rosdep install --from-paths src --ignore-src' in line
    assert 'pip install' not in line, line
    # The key it names is the package's own, in package.xml.
    assert 'python3-nidaqmx-pip' in yaml.safe_load((ROOT / 'rosdep' / 'tetrabot_ros.yaml')
                                                   .read_text())
    assert '<exec_depend>python3-nidaqmx-pip</exec_depend>' in (ROOT / 'package.xml').read_text()


def test_a_virtualenv_is_told_its_own_pip():
    if sys.prefix == sys.base_prefix:
        pytest.skip('the tests do not run in a virtualenv here')
    assert _install_line(sys.executable) == \
        f'`{sys.executable} -m pip install "tetrabot_ros[daq]"`'
