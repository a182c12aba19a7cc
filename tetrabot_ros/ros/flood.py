"""
The rogue publisher of the fault injection's flood cases: a child process, rclpy only here.

``python -m tetrabot_ros.ros.flood TOPIC PAYLOAD`` waits until ``--subscribers``
subscriptions matched, publishes ``--rate`` messages per second for ``--seconds``
and prints its report as one line, :data:`REPORT_PREFIX` then JSON
{start, end, sent} (``time.monotonic()``, the clock the faults are timed with).
PAYLOAD: ``valid`` (every muscle at ``--value`` Pa), ``nan``, ``length`` (11
values) or ``joy`` (``--axes`` and ``--buttons``).
"""

import argparse
import json
import sys
import time

from .session import session

#: What starts the report line.
REPORT_PREFIX = 'flood report: '


def parse_args(argv):
    """Return the parsed command line."""
    parser = argparse.ArgumentParser(prog='python -m tetrabot_ros.ros.flood',
                                     description=__doc__.strip().splitlines()[0])
    parser.add_argument('topic')
    parser.add_argument('payload', choices=('valid', 'nan', 'length', 'joy'))
    parser.add_argument('--rate', type=float, default=5000.0, help='messages per second')
    parser.add_argument('--seconds', type=float, default=1.0, help='how long')
    parser.add_argument('--subscribers', type=int, default=1,
                        help='subscriptions to wait for (20 s at most)')
    parser.add_argument('--value', type=float, default=1.25e5, help='valid pressure, Pa')
    parser.add_argument('--axes', type=float, nargs='*', default=[0.0, 1.0])
    parser.add_argument('--buttons', type=int, nargs='*', default=[0])
    return parser.parse_args(argv)


def rogue_message(args):
    """Return (message type, message) of the payload."""
    if args.payload == 'joy':
        from sensor_msgs.msg import Joy
        return Joy, Joy(axes=args.axes, buttons=args.buttons)
    from std_msgs.msg import Float64MultiArray

    from .messages import pressure_msg

    msg = pressure_msg([args.value] * 12)
    if args.payload == 'nan':
        msg.data = [float('nan')] * 12
    elif args.payload == 'length':
        msg.data = [args.value] * 11
    return Float64MultiArray, msg


def main(argv=None):
    """Flood; print the report; return the exit status."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    args = parse_args(sys.argv[1:] if argv is None else argv)
    msg_type, msg = rogue_message(args)
    with session('rogue') as (node, _):
        pub = node.create_publisher(msg_type, args.topic, QoSProfile(
            depth=10, reliability=ReliabilityPolicy.RELIABLE))
        deadline = time.monotonic() + 20.0
        while pub.get_subscription_count() < args.subscribers and time.monotonic() < deadline:
            time.sleep(0.01)
        if pub.get_subscription_count() < args.subscribers:
            print(f'{pub.get_subscription_count()} subscribers on {args.topic}, expected '
                  f'{args.subscribers}', file=sys.stderr)
            return 1
        count = int(args.rate * args.seconds)
        start = time.monotonic()
        for i in range(count):
            due = start + i / args.rate
            while time.monotonic() < due:
                pass
            pub.publish(msg)
        end = time.monotonic()
    print(REPORT_PREFIX + json.dumps({'start': start, 'end': end, 'sent': count}), flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
