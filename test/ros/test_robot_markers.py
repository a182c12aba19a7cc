"""robot_markers over DDS: the published centre lines are the model's FK."""

import numpy as np
import pytest

from tetrabot_ros.model.kinematics import robot_centrelines

pytest.importorskip('rclpy')
pytestmark = [pytest.mark.ros, pytest.mark.slow]   # node processes over DDS


def test_markers_follow_limb_states(start_node, ros_node):
    from sensor_msgs.msg import JointState
    from visualization_msgs.msg import MarkerArray

    node = start_node('robot_markers', '-p', 'frame_id:=tetra', '-p', 'points:=7',
                      '-r', 'limb_states:=robot1/limb_states')
    got = []
    ros_node.create_subscription(MarkerArray, 'robot_markers', got.append, 10)
    pub = ros_node.create_publisher(JointState, 'robot1/limb_states', 10)
    theta = [0.0, 1.0, -2.0, 3.0]
    phi = [0.0, 0.4, 0.8, 1.2]
    names = [f'limb{k}_{q}' for k in (1, 2, 3, 4) for q in ('theta', 'phi')]
    msg = JointState(name=names, position=[v for pair in zip(theta, phi) for v in pair])
    bad = JointState(name=['limb1_theta'], position=[0.0])

    def published():
        pub.publish(bad)
        pub.publish(msg)
        return bool(got)

    assert ros_node.spin_until(published, 20.0), node.output()
    markers = {(m.ns, m.id): m for m in got[-1].markers}
    expected = robot_centrelines(theta, phi, 0.24, n=7)
    for k in range(4):
        line = markers[('limbs', k + 1)]
        assert line.header.frame_id == 'tetra'
        pts = np.array([[p.x, p.y, p.z] for p in line.points])
        assert np.allclose(pts, expected[k])
        tip = markers[('tips', k + 1)].pose.position
        assert np.allclose([tip.x, tip.y, tip.z], expected[k, -1])
    assert ('body', 0) in markers
    # the node's log reaches its file when rcutils flushes it: wait, do not read once
    assert ros_node.spin_until(lambda: 'ignoring limb_states' in node.output(), 10.0), \
        node.output()
    assert node.proc.poll() is None


def test_markers_stand_where_the_odometry_says(start_node, ros_node):
    import math

    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState
    from visualization_msgs.msg import MarkerArray

    node = start_node('robot_markers', '-p', 'odom_topic:=twin/odom', '-p', 'points:=5')
    got = []
    ros_node.create_subscription(MarkerArray, 'robot_markers', got.append, 10)
    limbs = ros_node.create_publisher(JointState, 'limb_states', 10)
    odom_pub = ros_node.create_publisher(Odometry, 'twin/odom', 10)
    theta, phi = [0.0, 1.0, 0.5, 0.2], [0.0, 0.4, 0.8, 1.2]
    names = [f'limb{k}_{q}' for k in (1, 2, 3, 4) for q in ('theta', 'phi')]
    msg = JointState(name=names, position=[v for pair in zip(theta, phi) for v in pair])
    odom = Odometry()
    odom.header.frame_id = 'odom'
    odom.pose.pose.position.x, odom.pose.pose.position.y = 1.0, 2.0
    odom.pose.pose.orientation.w = odom.pose.pose.orientation.z = math.sqrt(0.5)  # yaw 90 deg

    def placed():
        odom_pub.publish(odom)
        limbs.publish(msg)
        return bool(got) and got[-1].markers[0].header.frame_id == 'odom'

    assert ros_node.spin_until(placed, 20.0), node.output()
    markers = {(m.ns, m.id): m for m in got[-1].markers}
    local = robot_centrelines(theta, phi, 0.24, n=5)
    yaw90 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    for k in range(4):
        line = markers[('limbs', k + 1)]
        assert line.header.frame_id == 'odom'
        p, q = line.pose.position, line.pose.orientation
        assert (p.x, p.y, p.z, q.w, q.z) == pytest.approx((1.0, 2.0, 0.0, 0.7071, 0.7071),
                                                          abs=1e-4)
        assert np.allclose([[pt.x, pt.y, pt.z] for pt in line.points], local[k])
        tip = markers[('tips', k + 1)].pose.position
        assert np.allclose([tip.x, tip.y, tip.z], yaw90 @ local[k, -1] + [1.0, 2.0, 0.0])
