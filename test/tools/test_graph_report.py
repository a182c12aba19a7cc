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
