"""``tetrabot commission --backend sim --motion`` against the twin node: swapped tubes found."""

import json
import subprocess

from conftest import executable
import pytest

pytest.importorskip('rclpy')
pytest.importorskip('mujoco')
pytestmark = [pytest.mark.ros, pytest.mark.slow]   # the twin node as a process


def test_the_twin_nodes_swapped_tubes_are_found_over_the_sim_backend_and_its_imu(
        start_node, ros_env, tmp_path):
    twin = start_node('twin', '-p', 'fault:=swapped_tubes', '-p', 'fault_channel:=3',
                      '-p', 'fault_other_channel:=9', '-p', 'camera_fps:=0.0',
                      '-p', 'regulator_tau_s:=0.12')
    res = subprocess.run(
        [executable('tetrabot'), 'commission', '--backend', 'sim', '--motion', '--out',
         str(tmp_path), '--up-s', '0.8', '--down-s', '0.6', '-p', 'sim.connect_timeout_s:=60.0'],
        capture_output=True, text=True, env=ros_env, timeout=180)
    assert res.returncode == 1, res.stdout + res.stderr + twin.output()
    result = json.loads((tmp_path / 'commission.json').read_text())
    assert [(f['kind'], f['channels']) for f in result['findings']] == [
        ('swapped_tubes', [3, 9])], result['findings']
    tau = [c['tau_s'] for c in result['channels']]
    assert min(tau) > 0.11 and max(tau) < 0.13        # the twin's regulator_tau_s
