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
