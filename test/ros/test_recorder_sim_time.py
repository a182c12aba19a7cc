"""The recorder on use_sim_time writes nothing before the first /clock (as ros2 bag record)."""

import pytest

pytest.importorskip('rclpy')
pytestmark = pytest.mark.ros   # a node of the test on its domain
from tetrabot_ros.ros.bag_transport import Recorder  # noqa: E402


class Clock:
    def __init__(self):
        self.ns = 0

    def now(self):
        return type('Time', (), {'nanoseconds': self.ns})()


class Writer:
    def __init__(self):
        self.written = []

    def add_topic(self, name, type_name, **_):
        pass

    def write(self, topic, data, log_time, publish_time):
        self.written.append((topic, log_time, publish_time))


def test_messages_before_the_first_clock_are_not_written(ros_node):
    clock, writer = Clock(), Writer()
    recorder = Recorder(ros_node, writer, clock=clock)
    assert recorder._on_message('/limb_states', b'x', {}) is False   # the clock still at 0
    clock.ns = 1_000_000_000                                          # /clock: 1 s
    assert recorder._on_message('/limb_states', b'y', {}) is True
    assert writer.written == [('/limb_states', 10 ** 9, 10 ** 9)]
    assert recorder.before_clock == 1


def test_a_latched_topic_before_the_first_clock_is_written_at_it(ros_node):
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from std_msgs.msg import String

    from conftest import wait_for

    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    ros_node.create_publisher(String, 'latched_state', latched)
    clock, writer = Clock(), Writer()
    recorder = Recorder(ros_node, writer, topics=['latched_state', 'limb_states'], clock=clock)
    name = f'{ros_node.get_namespace().rstrip("/")}/latched_state'
    assert wait_for(lambda: recorder.discover() or name in recorder.subscriptions, 10.0)
    assert recorder._on_message(name, b'a', {}) is False       # held: the clock still at 0
    assert recorder._on_message(name, b'b', {}) is False       # within the request's depth
    assert recorder._on_message('/limb_states', b'x', {}) is False
    clock.ns = 2_000_000_000
    assert recorder._on_message('/limb_states', b'y', {}) is True
    assert writer.written == [(name, 2 * 10 ** 9, 2 * 10 ** 9), (name, 2 * 10 ** 9, 2 * 10 ** 9),
                              ('/limb_states', 2 * 10 ** 9, 2 * 10 ** 9)]
    assert recorder.before_clock == 1
