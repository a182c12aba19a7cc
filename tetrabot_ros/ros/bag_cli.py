"""
The ``tetrabot record`` and ``tetrabot replay`` subcommands (rclpy only inside the run functions).

``record`` subscribes to topics raw (serialized) and writes an MCAP bag as
``ros2 bag record -s mcap`` does; ``replay`` publishes a bag's recorded bytes with
the recorded timing and QoS, with the options of ``ros2 bag play``.
"""

import argparse
import sys


def _positive_float(text):
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f'{text} is not a positive number')
    return value


def _non_negative_float(text):
    value = float(text)
    if not value >= 0:
        raise argparse.ArgumentTypeError(f'{text} is negative')
    return value


def register(subparsers):
    """Add the ``record`` and ``replay`` parsers."""
    rec = subparsers.add_parser(
        'record', help='record topics to an MCAP bag (as ros2 bag record -s mcap)',
        description='Record topics to an MCAP bag as rosbag2 writes it (a directory with '
                    'NAME_0.mcap and metadata.yaml). Without topics, records every topic and '
                    'keeps discovering new ones. Ctrl-C stops and closes the bag.')
    rec.add_argument('topics', nargs='*', help='topics to record (default: all)')
    rec.add_argument('-a', '--all', action='store_true',
                     help='record all topics (the default when no topic is given)')
    rec.add_argument('-o', '--output', help='bag directory to create '
                     '(default: rosbag2_YYYY_MM_DD-HH_MM_SS); a name ending in .mcap writes '
                     'that file alone')
    rec.add_argument('-e', '--regex', default='',
                     help='also record topics whose name matches this regular expression')
    rec.add_argument('--exclude-regex', default='',
                     help='do not record topics whose name matches this regular expression')
    rec.add_argument('--include-hidden-topics', action='store_true',
                     help='also record hidden topics (a name part starting with _)')
    rec.add_argument('-p', '--polling-interval', type=int, default=100, metavar='MS',
                     help='how often to look for new topics, in ms (default 100)')
    rec.add_argument('--compression', choices=('zstd', 'lz4', 'none'), default='zstd',
                     help='chunk compression (default zstd)')
    rec.add_argument('--flush-interval', type=_non_negative_float, default=1.0, metavar='S',
                     help='write the chunk in progress to disk this often, so a crash loses '
                          'at most this much (default 1 s; 0: only when a chunk is full)')
    rec.set_defaults(func=run_record)

    play = subparsers.add_parser(
        'replay', help='play back an MCAP bag (ours or ros2 bag record -s mcap)',
        description='Publish the recorded messages of a bag (a directory with metadata.yaml, '
                    'or an .mcap file) with their recorded timing and QoS. Keys: space '
                    'pause/resume, right arrow play next while paused, up/down rate +-10%; '
                    'SIGUSR1 toggles pause too.')
    play.add_argument('bag', help='bag directory or .mcap file')
    play.add_argument('-r', '--rate', type=_positive_float, default=1.0,
                      help='playback rate (default 1.0)')
    play.add_argument('-l', '--loop', action='store_true', help='play again and again')
    play.add_argument('--topics', nargs='+', default=[], metavar='TOPIC',
                      help='topics to play (default: all)')
    play.add_argument('-m', '--remap', nargs='+', default=[], metavar='OLD:=NEW',
                      help='remap topics, e.g. /cmd:=/replayed/cmd')
    play.add_argument('--clock', type=_positive_float, nargs='?', const=40.0, default=0.0,
                      metavar='HZ', help='publish the bag time on /clock at HZ '
                      '(default 40 when given), for nodes with use_sim_time')
    play.add_argument('--start-offset', type=_non_negative_float, default=0.0, metavar='S',
                      help='start this many seconds into the bag')
    play.add_argument('-p', '--start-paused', action='store_true', help='start paused')
    play.add_argument('-d', '--delay', type=_non_negative_float, default=0.0, metavar='S',
                      help='wait this long before playing (each loop), in seconds')
    play.add_argument('--progress-bar', type=float, nargs='?', const=3.0, default=None,
                      metavar='HZ', help='print progress at HZ (default 3 on a terminal; '
                      '0 disables)')
    play.add_argument('--disable-keyboard-controls', action='store_true',
                      help='do not read keys from the terminal')
    play.set_defaults(func=run_replay)


# -- shared helpers (rclpy imported when called) ---------------------------------------

def load_msg_class(type_name):
    """Import the Python class of ``pkg/msg/Type``; ImportError if it is not installed."""
    import importlib

    from tetrabot_ros.bag.msgdefs import split_type

    try:
        package, kind, name = split_type(type_name)
        return getattr(importlib.import_module(f'{package}.{kind}'), name)
    except (ValueError, AttributeError, ImportError) as err:
        raise ImportError(f'cannot load message type {type_name!r}: {err}') from None


def qos_to_dict(profile):
    """Convert an rclpy QoSProfile to a rosbag2 profile dict."""
    from tetrabot_ros.bag.qos import qos_profile

    return qos_profile(
        history=profile.history.name.lower(), depth=profile.depth,
        reliability=profile.reliability.name.lower(),
        durability=profile.durability.name.lower(),
        deadline_ns=profile.deadline.nanoseconds, lifespan_ns=profile.lifespan.nanoseconds,
        liveliness=profile.liveliness.name.lower(),
        liveliness_lease_duration_ns=profile.liveliness_lease_duration.nanoseconds,
        avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions)


def qos_from_dict(profile):
    """Convert a rosbag2 profile dict to an rclpy QoSProfile ('unknown' becomes default)."""
    from rclpy.duration import Duration
    from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                           ReliabilityPolicy)

    from tetrabot_ros.bag.qos import DEFAULT_DEPTH, duration_ns, normalize_profile

    profile = normalize_profile(profile)

    def policy(enum, key, fallback):
        value = enum[profile[key].upper()]
        return fallback if value.name == 'UNKNOWN' else value

    history = policy(HistoryPolicy, 'history', HistoryPolicy.KEEP_LAST)
    depth = profile['depth'] or DEFAULT_DEPTH
    return QoSProfile(
        history=history, depth=depth,
        reliability=policy(ReliabilityPolicy, 'reliability', ReliabilityPolicy.RELIABLE),
        durability=policy(DurabilityPolicy, 'durability', DurabilityPolicy.VOLATILE),
        deadline=Duration(nanoseconds=duration_ns(profile['deadline'])),
        lifespan=Duration(nanoseconds=duration_ns(profile['lifespan'])),
        liveliness=policy(LivelinessPolicy, 'liveliness', LivelinessPolicy.SYSTEM_DEFAULT),
        liveliness_lease_duration=Duration(
            nanoseconds=duration_ns(profile['liveliness_lease_duration'])),
        avoid_ros_namespace_conventions=profile['avoid_ros_namespace_conventions'])


class StopSignal:
    """Set by the first stop signal, with the wall time (ns) at which it came."""

    def __init__(self):
        import threading

        self.event = threading.Event()
        self.time_ns = None
        self.on_trip = []  # called at each trip, e.g. to wake an executor

    def trip(self):
        """Note the time of the first call, set the event, call ``on_trip``."""
        import time

        if self.time_ns is None:
            self.time_ns = time.time_ns()
        self.event.set()
        for callback in self.on_trip:
            callback()

    def is_set(self):
        """Whether a stop came."""
        return self.event.is_set()


def _own_signals(stop, extra=None):
    """
    Route SIGINT, SIGTERM and SIGHUP to ``stop.trip`` (SIGUSR1 to ``extra``).

    Ctrl-C, a ``kill`` (or a demo stopping us) and a closed terminal all end the
    run cleanly. Returns the old handlers.
    """
    import signal

    handlers = {getattr(signal, name): lambda *_: stop.trip()
                for name in ('SIGINT', 'SIGTERM', 'SIGHUP') if hasattr(signal, name)}
    if extra is not None and hasattr(signal, 'SIGUSR1'):
        handlers[signal.SIGUSR1] = lambda *_: extra()
    return {sig: signal.signal(sig, handler) for sig, handler in handlers.items()}


def _restore_signals(previous):
    import signal

    for sig, handler in previous.items():
        signal.signal(sig, handler)


# -- record ----------------------------------------------------------------------------

class Recorder:
    """
    Subscribes (raw) to the topics that match and writes every message to a BagWriter.

    A message is written if rmw received it before the stop (``stop.time_ns``): its
    log time is its receive time, so the bag ends at the signal.
    """

    def __init__(self, node, writer, topics=(), regex='', exclude_regex='',
                 include_hidden=False, stop=None):
        import re

        from rclpy.expand_topic_name import expand_topic_name

        self.node = node
        self.writer = writer
        self.stop = stop if stop is not None else StopSignal()
        self.dropped = 0
        self.requested = {expand_topic_name(t, node.get_name(), node.get_namespace())
                          for t in topics}
        self.regex = re.compile(regex) if regex else None
        self.exclude = re.compile(exclude_regex) if exclude_regex else None
        self.all = not topics and not regex
        self.include_hidden = include_hidden
        self.subscriptions = {}
        self._warned = set()

    def _wanted(self, name):
        if self.exclude is not None and self.exclude.search(name):
            return False
        if name in self.requested:
            return True
        if self.regex is not None and self.regex.search(name):
            return True
        if not self.all:
            return False
        return self.include_hidden or not any(p.startswith('_') for p in name.split('/'))

    def _warn_once(self, key, text):
        if key not in self._warned:
            self._warned.add(key)
            self.node.get_logger().warning(text)

    def discover(self):
        """Subscribe to every wanted topic that has a publisher and is not subscribed yet."""
        from functools import partial

        from tetrabot_ros.bag.msgdefs import DefinitionNotFound
        from tetrabot_ros.bag.qos import adapt_request_to_offers

        for name, types in self.node.get_topic_names_and_types():
            if name in self.subscriptions or not self._wanted(name):
                continue
            if len(types) != 1:
                self._warn_once(name, f'topic {name} has several types {types}; not recorded')
                continue
            try:
                msg_class = load_msg_class(types[0])
            except ImportError as err:
                self._warn_once(name, f'topic {name} not recorded: {err}')
                continue
            endpoints = self.node.get_publishers_info_by_topic(name)
            if not endpoints:
                continue  # subscribe once a publisher offers its QoS
            offers = [qos_to_dict(e.qos_profile) for e in endpoints]
            type_hash = str(endpoints[0].topic_type_hash)
            type_hash = type_hash if type_hash.startswith('RIHS') else None
            try:
                self.writer.add_topic(name, types[0], qos_profiles=offers, type_hash=type_hash)
            except DefinitionNotFound as err:
                self._warn_once(name, f'{err}; {name} is recorded without a definition')
                self.writer.add_topic(name, types[0], qos_profiles=offers,
                                      type_hash=type_hash, definition='')
            self.subscriptions[name] = self.node.create_subscription(
                msg_class, name, partial(self._on_message, name),
                qos_from_dict(adapt_request_to_offers(offers)), raw=True)
            self.node.get_logger().info(f"Subscribed to topic '{name}'")

    def _on_message(self, topic, data, info):
        """Write one message received before the stop; return whether it was."""
        import time

        now = time.time_ns()
        received = info.get('received_timestamp') or 0
        log_time = received if received and abs(received - now) < 10 ** 10 else now
        stop_ns = self.stop.time_ns
        if stop_ns is not None and log_time > stop_ns:
            self.dropped += 1
            return False
        self.writer.write(topic, data, log_time, info.get('source_timestamp') or log_time)
        return True

    def drain(self, budget=0.3):
        """
        After the stop, write what rmw had received before it; take for at most ``budget`` s.

        Takes from each subscription's queue, never waiting, until it is empty: a
        message still to come would have been received after the stop.
        """
        import time

        deadline = time.monotonic() + budget
        pending = dict(self.subscriptions)
        while pending and time.monotonic() < deadline:
            for topic, sub in list(pending.items()):
                with sub.handle:
                    taken = sub.handle.take_message(sub.msg_type, sub.raw)
                if taken is None:
                    del pending[topic]
                else:
                    self._on_message(topic, *taken)

    def close(self):
        """Stop receiving."""
        for sub in self.subscriptions.values():
            self.node.destroy_subscription(sub)


def run_record(args):
    """Record until SIGINT, SIGTERM or SIGHUP, then close the bag; return the exit status."""
    stop = StopSignal()
    previous = _own_signals(stop)  # before the bag exists: it is always closed
    try:
        from tetrabot_ros.bag.writer import BagWriter, default_bag_name

        writer = BagWriter(args.output or default_bag_name(), compression=args.compression)
        try:
            _record(args, writer, stop)
        finally:
            info = writer.close()
    finally:
        _restore_signals(previous)
    where = writer.directory or writer.mcap_path
    try:
        print(f'Recorded {info["message_count"]} messages on '
              f'{len(info["topics_with_message_count"])} topics to {where}', flush=True)
    except OSError:
        pass  # the terminal went away (SIGHUP); the bag is closed
    return 0


def _record(args, writer, stop):
    """
    Spin the recorder until ``stop``, then drain it.

    The executor spins in a thread so that the main thread, waiting for it, runs the
    signal handler (notes the stop time, wakes the executor) the moment a signal comes.
    """
    import threading

    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(args=['tetrabot_record'], signal_handler_options=SignalHandlerOptions.NO)
    node = recorder = executor = None
    failed = []
    try:
        node = rclpy.create_node('tetrabot_recorder')
        recorder = Recorder(node, writer, args.topics, args.regex, args.exclude_regex,
                            args.include_hidden_topics, stop=stop)
        node.create_timer(max(args.polling_interval, 1) / 1000.0, recorder.discover)
        if args.flush_interval > 0:
            node.create_timer(args.flush_interval, writer.flush)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        node.get_logger().info(f'Recording to {writer.directory or writer.mcap_path}')

        def spin():
            try:
                recorder.discover()
                while not stop.is_set():
                    executor.spin_once(timeout_sec=0.1)
            except BaseException as err:  # ends the recording, raised in the main thread
                failed.append(err)
                stop.trip()

        stop.on_trip.append(executor.wake)
        spinner = threading.Thread(target=spin, name='tetrabot_record_spin', daemon=True)
        spinner.start()
        spinner.join()  # a signal's handler runs at once in here
        if failed:
            raise failed[0]
        recorder.drain()
        if recorder.dropped:
            node.get_logger().info(f'{recorder.dropped} messages received after the signal '
                                   'were not recorded')
    finally:
        stop.on_trip.clear()
        if recorder is not None:
            recorder.close()
        if executor is not None:
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


# -- replay ----------------------------------------------------------------------------

class Keyboard:
    """rosbag2's playback keys from a terminal: space, right arrow, up and down arrows."""

    KEYS = {b' ': 'pause', b'\x1b[C': 'next', b'\x1b[A': 'faster', b'\x1b[B': 'slower'}

    def __init__(self, stream):
        import termios
        import tty

        self.fd = stream.fileno()
        self._saved = termios.tcgetattr(self.fd)
        tty.setcbreak(self.fd)

    def keys(self):
        """Return the keys pressed since the last call."""
        import os
        import select

        data = b''
        while select.select([self.fd], [], [], 0)[0]:
            chunk = os.read(self.fd, 64)
            if not chunk:
                break
            data += chunk
        found = []
        while data:
            for seq, name in self.KEYS.items():
                if data.startswith(seq):
                    found.append(name)
                    data = data[len(seq):]
                    break
            else:
                data = data[1:]
        return found

    def restore(self):
        """Give the terminal back as it was."""
        import termios

        termios.tcsetattr(self.fd, termios.TCSADRAIN, self._saved)


class Player:
    """The rclpy side of replay: publishers, /clock, keys, progress (timing is in the core)."""

    def __init__(self, node, reader, args, log=print):
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        from tetrabot_ros.bag.qos import adapt_offer_to_recorded_offers

        self.node, self.reader, self.args = node, reader, args
        self.log = log
        self.publishers = {}
        wanted = set(args.topics)
        topics = reader.topics
        for name in sorted(wanted - set(topics)):
            log(f'[WARN] topic {name} is not in the bag')
        for name, info in sorted(topics.items()):
            if wanted and name not in wanted:
                continue
            if info.serialization_format != 'cdr':
                log(f'[WARN] skipping {name}: serialization {info.serialization_format!r}')
                continue
            try:
                msg_class = load_msg_class(info.msg_type)
            except ImportError as err:
                log(f'[WARN] skipping {name}: {err}')
                continue
            qos, mixed = adapt_offer_to_recorded_offers(info.qos_profiles)
            if mixed:
                log(f'[WARN] {name}: recorded publishers offered different QoS; '
                    'publishing with the default profile')
            self.publishers[name] = node.create_publisher(msg_class, name, qos_from_dict(qos))
        self.clock_publisher = None
        if args.clock:
            from rosgraph_msgs.msg import Clock
            self.clock_publisher = node.create_publisher(
                Clock, '/clock', QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))
        self.published = 0

    def wait_matched(self, topic, timeout=1.0):
        """
        Wait (bounded) until the publisher matched every subscriber the graph knows of.

        Discovery is not symmetric: a subscriber may already see this publisher while
        the publisher has not matched it yet, and a message published then is lost.
        """
        import time

        publisher = self.publishers[topic]
        deadline = time.monotonic() + timeout
        while (publisher.get_subscription_count() < self.node.count_subscribers(
                publisher.topic_name) and time.monotonic() < deadline):
            time.sleep(0.01)

    def wait_for_all_acked(self, timeout=1.0):
        """Give reliable subscribers up to ``timeout`` s to acknowledge what was published."""
        import time

        from rclpy.duration import Duration

        deadline = time.monotonic() + timeout
        for publisher in self.publishers.values():
            left = max(0.0, deadline - time.monotonic())
            publisher.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))

    def publish_clock(self, bag_ns):
        """Publish ``bag_ns`` on /clock."""
        from builtin_interfaces.msg import Time
        from rosgraph_msgs.msg import Clock

        self.clock_publisher.publish(Clock(clock=Time(sec=bag_ns // 10**9,
                                                      nanosec=bag_ns % 10**9)))


def run_replay(args):
    """Play a bag; return the exit status."""
    import time

    from tetrabot_ros.bag import require_extra

    require_extra('mcap', 'zstandard', 'lz4')  # whatever the bag's chunks need
    from tetrabot_ros.bag.reader import open_bag
    from tetrabot_ros.bag.schedule import format_progress, paced, parse_remaps, ReplayScheduler

    import rclpy
    from rclpy.signals import SignalHandlerOptions

    def log(text):
        print(text, file=sys.stderr, flush=True)

    remaps = parse_remaps(args.remap)
    reader = open_bag(args.bag)
    start, end = reader.start_time_ns, reader.end_time_ns
    reported = set()

    def report_problems():
        for problem in reader.problems:
            if problem not in reported:
                reported.add(problem)
                log(f'[WARN] {problem}')

    report_problems()
    if start is None:
        log(f'[WARN] {args.bag}: no messages to play')
        return 0
    ros_args = ['tetrabot_replay', '--ros-args']
    for old, new in remaps.items():
        ros_args += ['--remap', f'{old}:={new}']
    stop = StopSignal()
    toggles = []
    previous = _own_signals(stop, extra=lambda: toggles.append('pause'))
    rclpy.init(args=ros_args, signal_handler_options=SignalHandlerOptions.NO)
    node = keyboard = player = None
    progress_hz = args.progress_bar
    if progress_hz is None:
        progress_hz = 3.0 if sys.stderr.isatty() else 0.0
    try:
        node = rclpy.create_node('tetrabot_player')
        player = Player(node, reader, args, log)
        if not player.publishers:
            log('[WARN] nothing to play')
            return 0
        if not args.disable_keyboard_controls and sys.stdin.isatty():
            keyboard = Keyboard(sys.stdin)
        first = start + int(args.start_offset * 1e9)
        scheduler = ReplayScheduler(first, rate=args.rate, paused=args.start_paused)
        next_clock = [0.0]
        next_progress = [0.0]
        play_next = []

        def idle():
            keys = list(toggles) + (keyboard.keys() if keyboard is not None else [])
            toggles.clear()
            for key in keys:
                if key == 'pause':
                    log('[INFO] Paused' if scheduler.toggle_pause() else '[INFO] Resumed')
                elif key == 'next' and scheduler.paused:
                    play_next.append(True)
                elif key in ('faster', 'slower'):
                    scheduler.set_rate(scheduler.rate * (1.1 if key == 'faster' else 1 / 1.1))
                    log(f'[INFO] rate {scheduler.rate:.2f}')
            now = time.monotonic()
            if player.clock_publisher is not None and now >= next_clock[0]:
                player.publish_clock(scheduler.bag_now())
                next_clock[0] = now + 1.0 / args.clock
            if progress_hz > 0 and now >= next_progress[0]:
                line = format_progress(scheduler.bag_now(), start, end, scheduler.rate,
                                       scheduler.paused)
                if sys.stderr.isatty():
                    sys.stderr.write('\r' + line)
                    sys.stderr.flush()
                else:
                    log(line)
                next_progress[0] = now + 1.0 / progress_hz

        def release():
            return bool(play_next and play_next.pop())

        if args.start_paused:
            log('[INFO] Paused: space (or SIGUSR1) resumes')
        while not stop.is_set():
            deadline = time.monotonic() + args.delay
            while time.monotonic() < deadline and not stop.is_set():
                scheduler.jump_to(first)  # bag time (and /clock) waits with the delay
                idle()
                time.sleep(0.02)
            scheduler.jump_to(first)
            messages = reader.messages(topics=player.publishers, start_time_ns=first)
            matched = set()
            for message in paced(messages, scheduler, should_stop=stop.is_set, idle=idle,
                                 release=release):
                if message.topic not in matched:  # bag time waits for discovery
                    matched.add(message.topic)
                    was_paused = scheduler.paused
                    scheduler.pause()
                    player.wait_matched(message.topic)
                    if not was_paused:
                        scheduler.resume()
                player.publishers[message.topic].publish(message.data)
                player.published += 1
            report_problems()
            if not args.loop:
                break
        if player.clock_publisher is not None:
            player.publish_clock(scheduler.bag_now())
        player.wait_for_all_acked()  # the last messages must not die with the process
    finally:
        if keyboard is not None:
            keyboard.restore()
        if progress_hz > 0 and sys.stderr.isatty():
            sys.stderr.write('\n')
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        _restore_signals(previous)
    report_problems()
    log(f'[INFO] Published {player.published if player else 0} messages')
    return 0
