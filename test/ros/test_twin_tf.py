"""The twin's ground truth: twin/odom and the TF odom -> base_link carry one pose."""

import math

import needs
import pytest

pytest.importorskip('rclpy')


def test_odometry_and_transform_are_built_from_the_same_pose():
    from builtin_interfaces.msg import Time
    from tetrabot_ros.ros.twin import ground_truth

    half = math.radians(30.0) / 2            # 30 deg about z, as (w, x, y, z)
    quat = (math.cos(half), 0.0, 0.0, math.sin(half))
    stamp = Time(sec=12, nanosec=340000000)
    odom, tf = ground_truth(stamp, ('odom', 'base_link'), (0.1, -0.2, 0.05), quat,
                            (0.01, 0.02, 0.03), (0.0, 0.0, 0.5))
    assert (odom.header.frame_id, odom.child_frame_id) == ('odom', 'base_link')
    assert (tf.header.frame_id, tf.child_frame_id) == ('odom', 'base_link')
    assert tf.header.stamp == odom.header.stamp == stamp
    p, q = odom.pose.pose.position, odom.pose.pose.orientation
    assert (p.x, p.y, p.z) == pytest.approx((0.1, -0.2, 0.05))
    assert (q.w, q.x, q.y, q.z) == pytest.approx(quat)
    t, r = tf.transform.translation, tf.transform.rotation
    assert (t.x, t.y, t.z) == (p.x, p.y, p.z)
    assert (r.w, r.x, r.y, r.z) == (q.w, q.x, q.y, q.z)
    v, w = odom.twist.twist.linear, odom.twist.twist.angular
    assert (v.x, v.y, v.z, w.x, w.y, w.z) == pytest.approx((0.01, 0.02, 0.03, 0.0, 0.0, 0.5))


def test_the_transform_fits_a_tf_message_where_tf2_msgs_is_installed():
    try:
        import tf2_msgs.msg
    except ImportError:
        needs.missing('ROS', 'tf2_msgs (no PyPI wheel)')
    from builtin_interfaces.msg import Time
    from tetrabot_ros.ros.twin import ground_truth

    _, tf = ground_truth(Time(), ('odom', 'base_link'), (0, 0, 0), (1, 0, 0, 0), (0, 0, 0),
                         (0, 0, 0))
    assert tf2_msgs.msg.TFMessage(transforms=[tf]).transforms[0].child_frame_id == 'base_link'
