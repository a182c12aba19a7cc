"""``tetrabot twin``: the numbers as JSON, a top view, and clear errors for bad input."""

import json

import pytest

from tetrabot_ros.tools.cli import main

pytest.importorskip('mujoco')


def test_twin_prints_the_motion_as_json(capsys, tmp_path):
    png = tmp_path / 'path.png'
    assert main(['twin', '--mode', 'turn_left', '--rho', '0.08', '--seconds', '3', '--json',
                 '--path', str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {'dx_m', 'dy_m', 'yaw_rad', 'speed_m_s', 'upright', 'saturated_ticks',
            'rtf'} <= set(out)
    assert out['yaw_rad'] > 0.1 and out['saturated_ticks'] == 0   # the common-mode map
    assert png.stat().st_size > 1000


def test_a_bad_scene_or_rho_fails_with_a_message(capsys, tmp_path):
    scene = tmp_path / 'scene.yaml'
    scene.write_text('boxes:\n  - size: [1, 1]\n    pos: [0, 0, 0]\n')
    assert main(['twin', '--scene', str(scene), '--seconds', '1']) == 1
    assert 'boxes[0].size must be a list of three numbers' in capsys.readouterr().err
    assert main(['twin', '--rho', '0.5', '--seconds', '1']) == 1
    assert 'outside [0, rho_max' in capsys.readouterr().err
