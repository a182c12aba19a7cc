"""
The traffic of joystick_mapper or gait_generator with none of their work: rclpy's floor.

usage: rclpy_floor.py mapper|generator [--ros-args -r __ns:=/ns]

``mapper``: takes each ``joy`` (sensor_msgs/Joy) and publishes a fixed ``gait/command``
with the Joy's stamp. ``generator``: takes each ``gait/command`` and publishes fixed
``pressure/command``, ``limb_states`` and ``gait/state`` (its ``command_stamp`` the
command's stamp) at once, restarting a 100 Hz timer that publishes them too, as the gait
generator steps a changed command. Same QoS, executor (events) and serialized publication
as the nodes, so its CPU and latency are what any rclpy node with this traffic costs;
bench_teleop_latency.py runs it beside the nodes as their baseline.
"""

import sys

import rclpy
from sensor_msgs.msg import JointState, Joy
from tetrabot_ros.interfaces import (COMMAND_NAMES, LIMB_STATE_NAMES, stamp_seconds, STATE_NAMES,
                                     Topic)
from tetrabot_ros.ros.messages import COMMAND_QOS, Preallocated, pressure_buffer
from tetrabot_ros.ros.session import executor_for

PERIOD = 0.01   # config/teleop.yaml: rate_hz 100


def mapper(node):
    """Wire the mapper's traffic: a gait/command for each Joy."""
    command = Preallocated(JointState(name=list(COMMAND_NAMES)), 'position',
                           len(COMMAND_NAMES))
    pub = node.create_publisher(JointState, Topic.GAIT_COMMAND, COMMAND_QOS)

    def on_joy(msg):
        command.set_stamp(msg.header.stamp.sec, msg.header.stamp.nanosec)
        command.publish(pub)

    node.create_subscription(Joy, Topic.JOY, on_joy, COMMAND_QOS)


def generator(node):
    """Wire the generator's traffic: three messages for each command and each tick."""
    state = Preallocated(JointState(name=list(STATE_NAMES)), 'position', len(STATE_NAMES))
    outputs = [(node.create_publisher(type(m.msg), topic, COMMAND_QOS), m) for topic, m in (
        (Topic.PRESSURE_COMMAND, pressure_buffer()),
        (Topic.LIMB_STATES, Preallocated(JointState(name=list(LIMB_STATE_NAMES)), 'position',
                                         len(LIMB_STATE_NAMES))),
        (Topic.GAIT_STATE, state))]
    stamp_at = STATE_NAMES.index('command_stamp')

    def publish():
        for pub, message in outputs:
            message.publish(pub)

    timer = node.create_timer(PERIOD, publish)

    def on_command(msg):
        state.values[stamp_at] = stamp_seconds(msg.header.stamp.sec, msg.header.stamp.nanosec)
        publish()
        timer.reset()

    node.create_subscription(JointState, Topic.GAIT_COMMAND, on_command, COMMAND_QOS)


def main(argv=None):
    """Run the floor node of the role in argv[1] until SIGINT."""
    argv = sys.argv if argv is None else argv
    roles = {'mapper': mapper, 'generator': generator}
    if len(argv) < 2 or argv[1] not in roles:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    rclpy.init(args=argv)
    node = rclpy.create_node(f'floor_{argv[1]}')
    roles[argv[1]](node)
    executor = executor_for('events')
    executor.add_node(node)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.05)
    except KeyboardInterrupt:
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
