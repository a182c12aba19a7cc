"""
``tetrabot replay``: play back an MCAP bag (ours or ros2 bag record -s mcap).

Publish the recorded messages of a bag (a directory with metadata.yaml, or an
.mcap file) with their recorded timing and QoS, with the options of Jazzy's
``ros2 bag play``. Keys: space pause/resume, right arrow play next while paused,
up/down rate +-10%; SIGUSR1 toggles pause too. Services ~/pause, ~/resume,
~/toggle_paused, ~/play_next (std_srvs/Trigger) and parameters rate and seek
control a running player.
"""

import argparse

from . import non_negative_float, positive_float, regex


def wait_count(text):
    """Return ``text`` as a subscriber count >= 1 (an argparse type)."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f'{text}: wait for at least 1 subscriber')
    return value


def add_arguments(parser):
    """Add the options of ``replay`` (those of ``ros2 bag play``, and more)."""
    parser.add_argument('bag', help='bag directory or .mcap file')
    parser.add_argument('-r', '--rate', type=positive_float, default=1.0,
                        help='playback rate (default 1.0)')
    parser.add_argument('-l', '--loop', action='store_true', help='play again and again')
    parser.add_argument('--topics', nargs='+', default=[], metavar='TOPIC',
                        help='topics to play (default: all)')
    parser.add_argument('-e', '--regex', type=regex, default='',
                        help='also play topics whose name matches this regular expression')
    parser.add_argument('-x', '--exclude-regex', type=regex, default='',
                        help='do not play topics whose name matches this regular expression')
    parser.add_argument('--exclude-topics', nargs='+', default=[], metavar='TOPIC',
                        help='topics not to play')
    parser.add_argument('-m', '--remap', nargs='+', default=[], metavar='OLD:=NEW',
                        help='remap topics, e.g. /cmd:=/replayed/cmd')
    parser.add_argument('--qos-profile-overrides-path', metavar='YAML',
                        help='publish these topics with these QoS profiles (rosbag2 format: '
                        'topic: {history, depth, reliability, durability, ...})')
    parser.add_argument('--read-ahead-queue-size', type=int, default=1000, metavar='N',
                        help='messages read ahead of playback in a thread (default 1000; '
                        '0 reads in line)')
    parser.add_argument('--clock', type=positive_float, nargs='?', const=40.0, default=0.0,
                        metavar='HZ', help='publish the bag time on /clock at HZ '
                        '(default 40 when given), for nodes with use_sim_time')
    parser.add_argument('--start-offset', type=non_negative_float, default=0.0, metavar='S',
                        help='start this many seconds into the bag')
    parser.add_argument('--playback-duration', type=float, default=-1.0, metavar='S',
                        help='play this many seconds of the bag (negative: to the end)')
    until = parser.add_mutually_exclusive_group()
    until.add_argument('--playback-until-sec', type=float, default=-1.0, metavar='T',
                       help='play until this bag time, seconds since the epoch (negative: off; '
                       'with --playback-duration the later end counts)')
    until.add_argument('--playback-until-nsec', type=int, default=-1, metavar='T',
                       help='the same in nanoseconds')
    parser.add_argument('-p', '--start-paused', action='store_true', help='start paused')
    parser.add_argument('-d', '--delay', type=non_negative_float, default=0.0, metavar='S',
                        help='wait this long before playing (each loop), in seconds')
    parser.add_argument('--wait-for-subscribers', type=wait_count, nargs='?', const=1,
                        default=0, metavar='N',
                        help='hold the start until N (default 1) subscribers matched every '
                        'replayed topic, so no first message is lost to discovery')
    parser.add_argument('--wait-timeout', type=non_negative_float, default=0.0, metavar='S',
                        help='give up the wait after S seconds and exit 1 naming the topics '
                        'without subscribers (default 0: wait until stopped)')
    parser.add_argument('--progress-bar', type=float, nargs='?', const=3.0, default=None,
                        metavar='HZ', help='print progress at HZ (default 3 on a terminal; '
                        '0 disables)')
    parser.add_argument('--disable-keyboard-controls', action='store_true',
                        help='do not read keys from the terminal')


def run(args):
    """Play the bag (:func:`tetrabot_ros.ros.bag_transport.replay`); return the exit status."""
    from ...ros.bag_transport import replay

    return replay(args)
