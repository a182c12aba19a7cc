"""The summary of a teleop bag (tetrabot demo's report) is decoded without rclpy."""

from pathlib import Path
import subprocess
import sys

DATA = Path(__file__).resolve().parents[1] / 'data'


def test_the_report_of_a_bag_needs_no_rclpy():
    code = ('import sys\n'
            "sys.modules['rclpy'] = None\n"
            'from tetrabot_ros.tools.graph.report import report\n'
            'print(report(sys.argv[1]))\n')
    res = subprocess.run([sys.executable, '-c', code, str(DATA / 'demo_expected')],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr[-2000:]
    lines = res.stdout.splitlines()
    assert 'gait/state' in lines[0] and 'pressure/command' in lines[0], lines
    assert any(line.startswith('gait modes: ') and 'forward' in line for line in lines), lines
    assert any(line.startswith('orientations: #') for line in lines), lines
    assert any(line.startswith('commanded pressures ') for line in lines), lines


def test_the_hub_path_is_in_the_start_frame_and_modes_follow_gait_state():
    import math
    from types import SimpleNamespace as NS

    import numpy as np
    from tetrabot_ros.tools.graph.report import hub_path, mode_at

    def odom(x, y, yaw):
        q = NS(w=math.cos(yaw / 2), x=0.0, y=0.0, z=math.sin(yaw / 2))
        return NS(pose=NS(pose=NS(position=NS(x=x, y=y, z=0.05), orientation=q)))

    # starts at (1, 2) facing +y of odom, moves 0.1 m along +y, then turns 30 deg left
    items = [(0.0, odom(1.0, 2.0, math.pi / 2)), (1.0, odom(1.0, 2.1, math.pi / 2)),
             (2.0, odom(1.0, 2.1, math.pi / 2 + math.radians(30)))]
    t, xy, yaw = hub_path(items)
    assert np.allclose(xy, [[0, 0], [0.1, 0], [0.1, 0]])       # ahead, in the start frame
    assert np.allclose(np.degrees(yaw), [0, 0, 30])
    states = [(0.5, {'mode': 1.0}), (1.5, {'mode': 3.0})]
    assert mode_at(states, np.array([0.0, 0.5, 1.0, 2.0])).tolist() == [0, 1, 1, 3]
