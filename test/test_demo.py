"""``tetrabot demo``, the README's main job, run as a user runs it."""

import subprocess

from conftest import executable
import pytest

pytest.importorskip('rclpy')


def test_demo_runs_the_whole_graph_and_reports(ros_env, tmp_path):
    out = tmp_path / 'demo'
    res = subprocess.run([executable('tetrabot'), 'demo', '--out', str(out)], env=ros_env,
                         capture_output=True, text=True, timeout=240)
    assert res.returncode == 0, res.stdout + res.stderr
    summary = (out / 'summary.txt').read_text()
    for mode in ('stop', 'forward', 'backward', 'turn_left', 'turn_right'):
        assert f'{mode} ' in summary.split('gait modes: ')[1].splitlines()[0], summary
    assert 'orientations: #0 (top 1, front 2) -> #' in summary          # the session's remap
    assert ', 0 refused, 0 write errors' in summary
    assert 'last write [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5] bar ' \
           '(closed cleanly)' in summary                                   # safe state at exit
    depth = [line for line in summary.splitlines() if line.startswith('depth frames')]
    assert depth and int(depth[0].split()[2].rstrip(',')) > 100
    assert (out / 'demo.png').stat().st_size > 50000
    assert list((out / 'bag').glob('*.mcap')) and (out / 'bag' / 'metadata.yaml').is_file()
    assert 'mode forward' in res.stdout or 'mode turn' in res.stdout       # progress shown
