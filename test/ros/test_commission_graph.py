"""``tetrabot commission`` refuses to step the regulators while a node publishes commands."""

import subprocess

from conftest import executable
import pytest

pytestmark = pytest.mark.ros


def commission(env, tmp_path, *args):
    return subprocess.run([executable('tetrabot'), 'commission', '--out', str(tmp_path),
                           '--graph-wait', '3', *args], capture_output=True, text=True,
                          env=env, timeout=60)


def test_a_command_publisher_is_named_and_nothing_runs(ros_env, ros_node, tmp_path):
    from std_msgs.msg import Float64MultiArray

    ros_node.create_publisher(Float64MultiArray, 'pressure/command', 10)
    res = commission(ros_env, tmp_path)
    assert res.returncode == 1
    assert 'refused: /test_probe publishes on /pressure/command' in res.stderr, res.stderr
    assert 'stepping' not in res.stdout and not (tmp_path / 'commission.txt').exists()


def test_without_a_publisher_it_goes_on(ros_env, ros_node, tmp_path):
    from std_msgs.msg import Float64MultiArray

    ros_node.create_publisher(Float64MultiArray, 'pressure/measured', 10)
    res = commission(ros_env, tmp_path, '--graph-wait', '0.5', '-p', 'mock.fault:=fire')
    assert 'refused' not in res.stderr and 'mock.fault must be one of' in res.stderr
