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


def test_the_imu_probe_gives_the_up_direction(ros_env, ros_node):
    import threading

    import numpy as np
    from sensor_msgs.msg import Imu
    from tetrabot_ros.ros.imu_probe import ImuProbe

    pub = ros_node.create_publisher(Imu, 'imu', 10)
    msg = Imu()
    msg.linear_acceleration.y, msg.linear_acceleration.z = 0.6 * 9.81, 0.8 * 9.81
    stop = threading.Event()

    def publish():
        while not stop.wait(0.02):
            pub.publish(msg)

    thread = threading.Thread(target=publish)
    thread.start()
    try:
        probe = ImuProbe('imu', wait_s=10.0)
        try:
            assert np.allclose(probe.up(), [0.0, 0.6, 0.8])
        finally:
            probe.close()
    finally:
        stop.set()
        thread.join()


def test_motion_without_an_imu_stops_before_anything_moves(ros_env, tmp_path):
    res = commission(ros_env, tmp_path, '--graph-wait', '0.5', '--motion')
    assert res.returncode == 1 and 'no IMU message on imu within 3 s' in res.stderr, res.stderr
    assert not (tmp_path / 'commission.txt').exists()
