"""
``tetrabot record``: record topics to an MCAP bag (as ros2 bag record -s mcap).

Record topics to an MCAP bag as rosbag2 writes it (a directory with NAME_0.mcap
and metadata.yaml; a split recording has NAME_1.mcap and on). Without topics,
records every topic and keeps discovering new ones. Ctrl-C stops and closes the bag.
"""

from . import non_negative_float, regex


def add_arguments(parser):
    """Add the options of ``record`` (those of ``ros2 bag record``)."""
    parser.add_argument('topics', nargs='*', help='topics to record (default: all)')
    parser.add_argument('-a', '--all', action='store_true',
                        help='record all topics (the default when no topic is given)')
    parser.add_argument('-o', '--output', help='bag directory to create '
                        '(default: rosbag2_YYYY_MM_DD-HH_MM_SS); a name ending in .mcap writes '
                        'that file alone')
    parser.add_argument('-e', '--regex', type=regex, default='',
                        help='also record topics whose name matches this regular expression')
    parser.add_argument('-x', '--exclude-regex', '--exclude', type=regex, default='',
                        help='do not record topics whose name matches this regular expression')
    parser.add_argument('--exclude-topics', nargs='+', default=[], metavar='TOPIC',
                        help='topics not to record')
    parser.add_argument('--include-hidden-topics', action='store_true',
                        help='also record hidden topics (a name part starting with _)')
    parser.add_argument('-p', '--polling-interval', type=int, default=100, metavar='MS',
                        help='how often to look for new topics, in ms (default 100)')
    parser.add_argument('--compression', choices=('zstd', 'lz4', 'none'), default='zstd',
                        help='chunk compression (default zstd)')
    parser.add_argument('-b', '--max-bag-size', type=int, default=0, metavar='BYTES',
                        help='start the next file (NAME_1.mcap, ...) when one reaches this '
                        'size (default 0: no splitting)')
    parser.add_argument('-d', '--max-bag-duration', type=non_negative_float, default=0.0,
                        metavar='S', help='start the next file when one spans this many '
                        'seconds (default 0: no splitting)')
    parser.add_argument('--qos-profile-overrides-path', metavar='YAML',
                        help='subscribe to these topics with these QoS profiles (rosbag2 '
                        'format: topic: {history, depth, reliability, durability, ...})')
    parser.add_argument('--flush-interval', type=non_negative_float, default=1.0, metavar='S',
                        help='write the chunk in progress to disk this often, so a crash loses '
                        'at most this much (default 1 s; 0: only when a chunk is full)')
    parser.add_argument('--use-sim-time', action='store_true',
                        help="stamp messages with /clock's time at arrival (simulated time, "
                        'as ros2 bag record --use-sim-time), not the wall clock')


def run(args):
    """Record (:func:`tetrabot_ros.ros.bag_transport.record`); return the exit status."""
    from ...ros.bag_transport import record

    return record(args)
