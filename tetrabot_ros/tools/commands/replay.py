"""
``tetrabot replay``: play back an MCAP bag (ours or ros2 bag record -s mcap).

Publish the recorded messages of a bag (a directory with metadata.yaml, or an
.mcap file) with their recorded timing and QoS. Keys: space pause/resume, right
arrow play next while paused, up/down rate +-10%; SIGUSR1 toggles pause too.
"""

from . import non_negative_float, positive_float


def add_arguments(parser):
    """Add the options of ``replay`` (those of ``ros2 bag play``)."""
    parser.add_argument('bag', help='bag directory or .mcap file')
    parser.add_argument('-r', '--rate', type=positive_float, default=1.0,
                        help='playback rate (default 1.0)')
    parser.add_argument('-l', '--loop', action='store_true', help='play again and again')
    parser.add_argument('--topics', nargs='+', default=[], metavar='TOPIC',
                        help='topics to play (default: all)')
    parser.add_argument('-m', '--remap', nargs='+', default=[], metavar='OLD:=NEW',
                        help='remap topics, e.g. /cmd:=/replayed/cmd')
    parser.add_argument('--clock', type=positive_float, nargs='?', const=40.0, default=0.0,
                        metavar='HZ', help='publish the bag time on /clock at HZ '
                        '(default 40 when given), for nodes with use_sim_time')
    parser.add_argument('--start-offset', type=non_negative_float, default=0.0, metavar='S',
                        help='start this many seconds into the bag')
    parser.add_argument('-p', '--start-paused', action='store_true', help='start paused')
    parser.add_argument('-d', '--delay', type=non_negative_float, default=0.0, metavar='S',
                        help='wait this long before playing (each loop), in seconds')
    parser.add_argument('--progress-bar', type=float, nargs='?', const=3.0, default=None,
                        metavar='HZ', help='print progress at HZ (default 3 on a terminal; '
                        '0 disables)')
    parser.add_argument('--disable-keyboard-controls', action='store_true',
                        help='do not read keys from the terminal')


def run(args):
    """Play the bag (:func:`tetrabot_ros.ros.bag_transport.replay`); return the exit status."""
    from ...ros.bag_transport import replay

    return replay(args)
