"""The ``tetrabot gait`` preview, run as a user runs it."""

import subprocess

from conftest import executable
import numpy as np
from tetrabot_ros.model.gait import Gait, GaitCommand, Mode
from tetrabot_ros.model.params import load_params


def run(*args):
    return subprocess.run([executable('tetrabot'), *args], capture_output=True, text=True,
                          timeout=120)


def test_gait_table_matches_the_model(tmp_path):
    out = tmp_path / 'gait.png'
    res = run('gait', '--mode', 'forward', '--rho', '0.10', '--plot', str(out), '--every', '1')
    assert res.returncode == 0, res.stderr
    rows = [line.split() for line in res.stdout.splitlines() if not line.startswith(('#', 't'))]
    table = np.array(rows, dtype=float)
    assert table.shape == (101, 13)
    params = load_params()
    gait = Gait(params)
    expected = [gait.evaluate(GaitCommand(Mode.FORWARD, 0.1, 0.1), t).pressures
                for t in table[:, 0]]
    assert np.allclose(table[:, 1:], expected, atol=0.006)        # printed to 2 decimals
    assert out.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and out.stat().st_size > 20000


def test_orientation_and_turning_options():
    res = run('gait', '--mode', 'turn_left', '--rho', '0.05', '--top-limb', '3')
    assert res.returncode == 0, res.stderr
    assert 'top limb 3' in res.stdout
    table = np.array([line.split() for line in res.stdout.splitlines()
                      if not line.startswith(('#', 't'))], dtype=float)
    # physical limb 3 is on top: its muscles stay at the pre-pressure
    assert np.allclose(table[:, 7:10], 0.5)
    assert not np.allclose(table[:, 1:4], 0.5)


def test_bad_arguments_are_refused():
    res = run('gait', '--rho', '0.5')
    assert res.returncode == 1 and 'outside' in res.stderr
    res = run('gait', '--mode', 'sideways')
    assert res.returncode == 2
    assert run('--help').returncode == 0
