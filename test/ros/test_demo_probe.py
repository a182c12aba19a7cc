"""The demo's probe: a stop signal during its spin is the demo's Interrupted, never an error."""

import signal
import threading

import pytest

pytest.importorskip('rclpy')
pytestmark = pytest.mark.ros


def test_a_stop_signal_while_rclpy_takes_a_message_is_an_orderly_interrupt(
        ros_node, monkeypatch):
    """
    SIGINT arriving while rclpy builds a message it took is raised as Interrupted.

    The signal is raised inside JointState's constructor, which rclpy calls from C++
    when the probe takes ``gait/state``: there, an exception of the signal handler
    came out as pybind11's RuntimeError ("Unable to convert call argument"), and the
    demo exited 1 instead of 130 (the flake of the SIGINT demo test).
    """
    from sensor_msgs.msg import JointState
    from tetrabot_ros.ros.demo_probe import watch
    from tetrabot_ros.tools.graph.processes import Children, Interrupted

    pub = ros_node.create_publisher(JointState, '/probe_ns/gait/state', 10)
    msg = JointState(name=['mode', 'orientation'], position=[0.0, 0.0])
    armed = {'taken': 0}
    init = JointState.__init__

    def init_raising(self, *args, **kwargs):
        if armed['taken'] == 0:        # the first one built after arming: rclpy's take
            armed['taken'] += 1
            signal.raise_signal(signal.SIGINT)
        init(self, *args, **kwargs)

    done = threading.Event()

    def publish():                     # publishing needs no spinning; the message is built
        while not done.wait(0.02):
            pub.publish(msg)

    thread = threading.Thread(target=publish, daemon=True)
    thread.start()
    try:
        with Children() as children:
            monkeypatch.setattr(JointState, '__init__', init_raising)
            with pytest.raises(Interrupted) as stop:
                watch(children, 5.0, 'probe_ns', False, lambda: None)
    finally:
        done.set()
        thread.join()
    assert stop.value.exit_status == 128 + signal.SIGINT
    assert armed['taken'] == 1
