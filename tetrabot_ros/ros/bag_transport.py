"""
The rclpy side of ``tetrabot record`` and ``tetrabot replay`` (rosbag2_transport's job).

:func:`record` subscribes to topics raw (serialized) and writes an MCAP bag as
``ros2 bag record -s mcap`` does; :func:`replay` publishes a bag's recorded bytes
with the recorded timing and QoS, as ``ros2 bag play`` does. The arguments are those
of :mod:`tetrabot_ros.tools.commands.record` and :mod:`~tetrabot_ros.tools.commands.replay`;
bag reading, writing and the replay timing are :mod:`tetrabot_ros.bag` (no rclpy).
"""

import signal
import sys
import time

from .session import session, StopSignal
from ..signals import routed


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


def record(args):
    """Record until SIGINT, SIGTERM or SIGHUP, then close the bag; return the exit status."""
    stop = StopSignal()
    with routed(stop.trip):  # before the bag exists: it is always closed
        from tetrabot_ros.bag.writer import BagWriter, default_bag_name

        writer = BagWriter(args.output or default_bag_name(), compression=args.compression)
        try:
            _record(args, writer, stop)
        finally:
            info = writer.close()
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

    failed = []
    with session('tetrabot_recorder', args=['tetrabot_record']) as (node, executor):
        recorder = Recorder(node, writer, args.topics, args.regex, args.exclude_regex,
                            args.include_hidden_topics, stop=stop)
        try:
            node.create_timer(max(args.polling_interval, 1) / 1000.0, recorder.discover)
            if args.flush_interval > 0:
                node.create_timer(args.flush_interval, writer.flush)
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
                node.get_logger().info(f'{recorder.dropped} messages received after the '
                                       'signal were not recorded')
        finally:
            stop.on_trip.clear()
            recorder.close()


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
    """
    Plays one bag: publishers with the recorded QoS, the pacing loop, /clock, keys, progress.

    The timing itself is :class:`tetrabot_ros.bag.schedule.ReplayScheduler`. Created
    before ROS starts (the bag may have nothing to play); :meth:`advertise` makes the
    publishers on a node, :meth:`run` plays until the end (or forever with ``loop``)
    or a stop.
    """

    def __init__(self, reader, args, log=print):
        from tetrabot_ros.bag.schedule import ReplayScheduler

        self.reader, self.args, self.log = reader, args, log
        self.start, self.end = reader.start_time_ns, reader.end_time_ns
        self.first = None if self.start is None else self.start + int(args.start_offset * 1e9)
        self.scheduler = ReplayScheduler(self.first or 0, rate=args.rate,
                                         paused=args.start_paused)
        self.node = None
        self.publishers = {}
        self.clock_publisher = None
        self.keyboard = None
        self.published = 0
        self.progress_hz = args.progress_bar
        if self.progress_hz is None:
            self.progress_hz = 3.0 if sys.stderr.isatty() else 0.0
        self._reported = set()
        self._requests = []          # keys, and 'pause' from SIGUSR1
        self._play_next = False
        self._next_clock = 0.0
        self._next_progress = 0.0

    def report_problems(self):
        """Log the reader's problems not logged yet (a damaged file, skipped parts)."""
        for problem in self.reader.problems:
            if problem not in self._reported:
                self._reported.add(problem)
                self.log(f'[WARN] {problem}')

    def request_pause_toggle(self, *_):
        """Toggle pause at the next idle moment; a signal handler (SIGUSR1)."""
        self._requests.append('pause')

    def advertise(self, node):
        """Create a publisher per playable topic on ``node``; return whether there is one."""
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        from tetrabot_ros.bag.qos import adapt_offer_to_recorded_offers

        self.node, log = node, self.log
        wanted = set(self.args.topics)
        topics = self.reader.topics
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
        if self.args.clock:
            from rosgraph_msgs.msg import Clock
            self.clock_publisher = node.create_publisher(
                Clock, '/clock', QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))
        return bool(self.publishers)

    def run(self, stop):
        """Play (each loop after ``delay``) until the end or ``stop``; then let acks arrive."""
        if not self.args.disable_keyboard_controls and sys.stdin.isatty():
            self.keyboard = Keyboard(sys.stdin)
        try:
            if self.args.start_paused:
                self.log('[INFO] Paused: space (or SIGUSR1) resumes')
            while not stop.is_set():
                self._delay(stop)
                self._play_once(stop)
                self.report_problems()
                if not self.args.loop:
                    break
            if self.clock_publisher is not None:
                self.publish_clock(self.scheduler.bag_now())
            self.wait_for_all_acked()  # the last messages must not die with the process
        finally:
            if self.keyboard is not None:
                self.keyboard.restore()
            if self.progress_hz > 0 and sys.stderr.isatty():
                sys.stderr.write('\n')

    def _delay(self, stop):
        """Wait ``delay`` s before a pass; bag time (and /clock) waits with it."""
        deadline = time.monotonic() + self.args.delay
        while time.monotonic() < deadline and not stop.is_set():
            self.scheduler.jump_to(self.first)
            self.idle()
            time.sleep(0.02)
        self.scheduler.jump_to(self.first)

    def _play_once(self, stop):
        """Publish the bag once from ``first``, paced by the scheduler."""
        from tetrabot_ros.bag.schedule import paced

        scheduler = self.scheduler
        messages = self.reader.messages(topics=self.publishers, start_time_ns=self.first)
        matched = set()
        for message in paced(messages, scheduler, should_stop=stop.is_set, idle=self.idle,
                             release=self._release):
            if message.topic not in matched:  # bag time waits for discovery
                matched.add(message.topic)
                was_paused = scheduler.paused
                scheduler.pause()
                self.wait_matched(message.topic)
                if not was_paused:
                    scheduler.resume()
            self.publishers[message.topic].publish(message.data)
            self.published += 1

    def idle(self):
        """Between messages: handle keys and SIGUSR1, publish /clock, show progress."""
        from tetrabot_ros.bag.schedule import format_progress

        scheduler = self.scheduler
        keys = self._requests + (self.keyboard.keys() if self.keyboard is not None else [])
        self._requests = []
        for key in keys:
            if key == 'pause':
                self.log('[INFO] Paused' if scheduler.toggle_pause() else '[INFO] Resumed')
            elif key == 'next' and scheduler.paused:
                self._play_next = True
            elif key in ('faster', 'slower'):
                scheduler.set_rate(scheduler.rate * (1.1 if key == 'faster' else 1 / 1.1))
                self.log(f'[INFO] rate {scheduler.rate:.2f}')
        now = time.monotonic()
        if self.clock_publisher is not None and now >= self._next_clock:
            self.publish_clock(scheduler.bag_now())
            self._next_clock = now + 1.0 / self.args.clock
        if self.progress_hz > 0 and now >= self._next_progress:
            line = format_progress(scheduler.bag_now(), self.start, self.end, scheduler.rate,
                                   scheduler.paused)
            if sys.stderr.isatty():
                sys.stderr.write('\r' + line)
                sys.stderr.flush()
            else:
                self.log(line)
            self._next_progress = now + 1.0 / self.progress_hz

    def _release(self):
        """Whether the next message goes out while paused (the right-arrow key)."""
        released, self._play_next = self._play_next, False
        return released

    def wait_matched(self, topic, timeout=1.0):
        """
        Wait (bounded) until the publisher matched every subscriber the graph knows of.

        Discovery is not symmetric: a subscriber may already see this publisher while
        the publisher has not matched it yet, and a message published then is lost.
        """
        publisher = self.publishers[topic]
        deadline = time.monotonic() + timeout
        while (publisher.get_subscription_count() < self.node.count_subscribers(
                publisher.topic_name) and time.monotonic() < deadline):
            time.sleep(0.01)

    def wait_for_all_acked(self, timeout=1.0):
        """Give reliable subscribers up to ``timeout`` s to acknowledge what was published."""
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


def replay(args):
    """Play a bag; return the exit status."""
    from tetrabot_ros.bag import require_extra

    require_extra('mcap', 'zstandard', 'lz4')  # whatever the bag's chunks need
    from tetrabot_ros.bag.reader import open_bag
    from tetrabot_ros.bag.schedule import parse_remaps

    def log(text):
        print(text, file=sys.stderr, flush=True)

    remaps = parse_remaps(args.remap)
    player = Player(open_bag(args.bag), args, log)
    player.report_problems()
    if player.start is None:
        log(f'[WARN] {args.bag}: no messages to play')
        return 0
    ros_args = ['tetrabot_replay', '--ros-args']
    for old, new in remaps.items():
        ros_args += ['--remap', f'{old}:={new}']
    stop = StopSignal()
    extra = {signal.SIGUSR1: player.request_pause_toggle} if hasattr(signal, 'SIGUSR1') else {}
    with routed(stop.trip, extra=extra), session('tetrabot_player', args=ros_args) as (node, _):
        if not player.advertise(node):
            log('[WARN] nothing to play')
            return 0
        player.run(stop)
    player.report_problems()
    log(f'[INFO] Published {player.published} messages')
    return 0
