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
    log time is its receive time, so the bag ends at the signal. With ``clock`` (the
    node's clock on ``use_sim_time``, as ``ros2 bag record --use-sim-time``) its log and
    publish times are that clock's time at its arrival: the bag is on simulated time, and
    what arrives before the first /clock (the clock still at 0) is not written, but for a
    latched topic's (transient local) last messages: they hold at the start, and are
    written at the first time the clock gives.
    """

    def __init__(self, node, writer, topics=(), regex='', exclude_regex='',
                 include_hidden=False, stop=None, exclude_topics=(), qos_overrides=None,
                 clock=None):
        from rclpy.expand_topic_name import expand_topic_name

        from tetrabot_ros.bag.selection import TopicSelection

        def expand(names):
            return [expand_topic_name(t, node.get_name(), node.get_namespace()) for t in names]

        self.node = node
        self.writer = writer
        self.clock = clock
        self.stop = stop if stop is not None else StopSignal()
        self.dropped = 0
        self.before_clock = 0   # on sim time, messages that came before the first /clock
        self._held = {}         # latched topic: its messages before the first /clock (deque)
        self.selection = TopicSelection(expand(topics), regex, exclude_regex,
                                        expand(exclude_topics), include_hidden)
        self.qos_overrides = dict(qos_overrides or {})
        self.subscriptions = {}
        self._warned = set()

    def _before_clock(self):
        """Return whether the recorder is on sim time and its clock has not started."""
        return self.clock is not None and self.clock.now().nanoseconds == 0

    def _wanted(self, name):
        return self.selection.wanted(name)

    def _warn_once(self, key, text):
        if key not in self._warned:
            self._warned.add(key)
            self.node.get_logger().warning(text)

    def discover(self):
        """Subscribe to every wanted topic that has a publisher and is not subscribed yet."""
        from collections import deque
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
            request = self.qos_overrides.get(name) or adapt_request_to_offers(offers)
            if request.get('durability') == 'transient_local' and self._before_clock():
                self._held[name] = deque(maxlen=max(1, int(request.get('depth') or 1)))
            self.subscriptions[name] = self.node.create_subscription(
                msg_class, name, partial(self._on_message, name), qos_from_dict(request),
                raw=True)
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
        if self.clock is not None:
            log_time = self.clock.now().nanoseconds
            if log_time == 0:   # no /clock yet: not recorded, as ros2 bag record does
                if topic in self._held:
                    self._held[topic].append(data)
                else:
                    self.before_clock += 1
                self._warn_once('/clock', 'use_sim_time: waiting for /clock; messages '
                                'before it are not recorded (latched topics are, at the '
                                'first /clock)')
                return False
            for name, held in self._held.items():   # once, at the first /clock
                for data_held in held:
                    self.writer.write(name, data_held, log_time, log_time)
            self._held.clear()
            self.writer.write(topic, data, log_time, log_time)
            return True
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
    """
    Record until SIGINT, SIGTERM or SIGHUP, then close the bag; return the exit status.

    From the signal on the recorder has the nodes' shutdown deadline to exit
    (:func:`~.lifecycle.shutdown_deadline`: a hang prints every thread's stack).
    """
    import faulthandler

    from tetrabot_ros.bag.qos import load_overrides

    from .lifecycle import shutdown_deadline

    overrides = (load_overrides(args.qos_profile_overrides_path)
                 if args.qos_profile_overrides_path else {})
    stop = StopSignal()
    arm_deadline = shutdown_deadline()

    def on_stop(*signal_args):
        arm_deadline()
        stop.trip(*signal_args)

    try:
        return _record_until(args, stop, on_stop, overrides)
    finally:
        faulthandler.cancel_dump_traceback_later()


def _record_until(args, stop, on_stop, overrides):
    """Open the bag, record until ``stop``, close the bag, say what it holds; return 0."""
    with routed(on_stop):  # before the bag exists: it is always closed
        from tetrabot_ros.bag.writer import BagWriter, default_bag_name

        writer = BagWriter(args.output or default_bag_name(), compression=args.compression,
                           max_file_size=args.max_bag_size,
                           max_file_duration_s=args.max_bag_duration)
        try:
            _record(args, writer, stop, overrides)
        finally:
            info = writer.close()
    where = writer.directory or writer.mcap_path
    files = len(info['relative_file_paths'])
    try:
        print(f'Recorded {info["message_count"]} messages on '
              f'{len(info["topics_with_message_count"])} topics to {where}'
              + (f' ({files} files)' if files > 1 else ''), flush=True)
    except OSError:
        pass  # the terminal went away (SIGHUP); the bag is closed
    return 0


def _record(args, writer, stop, overrides):
    """
    Spin the recorder until ``stop``, then drain it.

    The executor spins in a thread so that the main thread, waiting for it, runs the
    signal handler (notes the stop time, wakes the executor) the moment a signal comes.
    """
    import threading

    failed = []
    sim_time = getattr(args, 'use_sim_time', False)
    with session('tetrabot_recorder', args=['tetrabot_record'], sim_time=sim_time) as (
            node, executor):
        recorder = Recorder(node, writer, args.topics, args.regex, args.exclude_regex,
                            args.include_hidden_topics, stop=stop,
                            exclude_topics=args.exclude_topics, qos_overrides=overrides,
                            clock=node.get_clock() if sim_time else None)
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

    def __init__(self, reader, args, log=print, qos_overrides=None):
        from tetrabot_ros.bag.schedule import playback_end_ns, ReplayScheduler
        from tetrabot_ros.bag.selection import TopicSelection

        self.reader, self.args, self.log = reader, args, log
        self.start, self.end = reader.start_time_ns, reader.end_time_ns
        self.first = None if self.start is None else self.start + int(args.start_offset * 1e9)
        until_ns = (int(round(args.playback_until_sec * 1e9)) if args.playback_until_sec >= 0
                    else args.playback_until_nsec)
        self.until = playback_end_ns(self.first or 0, args.playback_duration, until_ns)
        self.selection = TopicSelection(args.topics, args.regex, args.exclude_regex,
                                        args.exclude_topics)
        self.qos_overrides = dict(qos_overrides or {})
        self.scheduler = ReplayScheduler(self.first or 0, rate=args.rate,
                                         paused=args.start_paused)
        self.node = None
        self.executor = None
        self._seek_to = None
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

    def advertise(self, node, executor=None):
        """
        Create a publisher per playable topic on ``node``; return whether there is one.

        Also the control services and parameters, served by ``executor`` in :meth:`idle`.
        """
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        from tetrabot_ros.bag.qos import adapt_offer_to_recorded_offers

        self.node, self.executor, log = node, executor, self.log
        topics = self.reader.topics
        for name in sorted(set(self.args.topics) - set(topics)):
            log(f'[WARN] topic {name} is not in the bag')
        for name in sorted(set(self.qos_overrides) - set(topics)):
            log(f'[WARN] QoS override for {name}, which is not in the bag')
        for name, info in sorted(topics.items()):
            if not self.selection.wanted(name):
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
            if name in self.qos_overrides:
                qos = self.qos_overrides[name]
            elif mixed:
                log(f'[WARN] {name}: recorded publishers offered different QoS; '
                    'publishing with the default profile')
            self.publishers[name] = node.create_publisher(msg_class, name, qos_from_dict(qos))
        if self.args.clock:
            from rosgraph_msgs.msg import Clock
            self.clock_publisher = node.create_publisher(
                Clock, '/clock', QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))
        if self.publishers:
            self._serve(node)
        return bool(self.publishers)

    def _serve(self, node):
        """
        Serve the controls: std_srvs/Trigger services and parameters ``rate``, ``seek``.

        ``seek`` is seconds from the bag's start: setting it plays on from there.
        """
        from rcl_interfaces.msg import SetParametersResult
        from std_srvs.srv import Trigger

        scheduler = self.scheduler

        def trigger(action):
            def callback(_, response):
                response.success, response.message = action()
                return response
            return callback

        def pause():
            scheduler.pause()
            return True, 'paused'

        def resume():
            scheduler.resume()
            return True, 'playing'

        def toggle():
            return True, 'paused' if scheduler.toggle_pause() else 'playing'

        def play_next():
            if not scheduler.paused:
                return False, 'not paused: play_next plays one message while paused'
            self._play_next = True
            return True, 'the next message goes out'

        for name, action in (('pause', pause), ('resume', resume), ('toggle_paused', toggle),
                             ('play_next', play_next)):
            node.create_service(Trigger, f'~/{name}', trigger(action))
        node.declare_parameter('rate', float(scheduler.rate))
        node.declare_parameter('seek', -1.0)

        def on_set(parameters):
            for parameter in parameters:
                if parameter.name == 'rate':
                    if not isinstance(parameter.value, float) or not parameter.value > 0:
                        return SetParametersResult(
                            successful=False, reason='rate must be a number > 0')
                elif parameter.name == 'seek':
                    if not isinstance(parameter.value, float) or parameter.value < 0:
                        return SetParametersResult(
                            successful=False, reason='seek is seconds >= 0 from the bag start')
            for parameter in parameters:
                if parameter.name == 'rate':
                    scheduler.set_rate(parameter.value)
                elif parameter.name == 'seek':
                    self._seek_to = min(self.start + int(parameter.value * 1e9), self.end)
            return SetParametersResult(successful=True)

        node.add_on_set_parameters_callback(on_set)

    def wait_for_subscribers(self, count, timeout, stop):
        """
        Hold bag time until every publisher matched ``count`` subscribers.

        Return the topics (as published, remapped) still short of them after
        ``timeout`` s (0: no limit), or [] once all have matched or at a stop.
        """
        deadline = time.monotonic() + timeout if timeout > 0 else None

        def short():
            return sorted(p.topic_name for p in self.publishers.values()
                          if p.get_subscription_count() < count)
        missing = short()
        if missing:
            self.log(f'[INFO] waiting for {count} subscriber(s) on {", ".join(missing)}')
        while missing and not stop.is_set():
            if deadline is not None and time.monotonic() >= deadline:
                return missing
            self.scheduler.jump_to(self.first)
            self.idle()
            time.sleep(0.01)
            missing = short()
        self.scheduler.jump_to(self.first)
        return []

    def run(self, stop):
        """
        Play (each loop after ``delay``) until the end or ``stop``; then let acks arrive.

        Return the exit status: 1 if ``--wait-for-subscribers`` timed out.
        """
        if not self.args.disable_keyboard_controls and sys.stdin.isatty():
            self.keyboard = Keyboard(sys.stdin)
        try:
            if self.args.wait_for_subscribers:
                missing = self.wait_for_subscribers(self.args.wait_for_subscribers,
                                                    self.args.wait_timeout, stop)
                if missing:
                    self.log(f'[ERROR] no {self.args.wait_for_subscribers} subscriber(s) '
                             f'within {self.args.wait_timeout:g} s on: {", ".join(missing)}')
                    return 1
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
            return 0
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
        """Publish the bag once from ``first`` (or a seek's time) to the end or ``until``."""
        start, matched = self.first, set()
        while start is not None:
            start = self._play_from(start, stop, matched)

    def _play_from(self, start, stop, matched):
        """Publish from bag time ``start``, paced; return where a seek goes on, else None."""
        from tetrabot_ros.bag.schedule import paced, read_ahead, until

        scheduler = self.scheduler
        scheduler.jump_to(start)
        messages = read_ahead(until(self.reader.messages(
            topics=self.publishers, start_time_ns=start), self.until),
            self.args.read_ahead_queue_size)
        try:
            for message in paced(messages, scheduler, idle=self.idle, release=self._release,
                                 should_stop=lambda: stop.is_set() or self._seek_to is not None):
                self._play(message, matched)
        finally:
            messages.close()
        seek, self._seek_to = self._seek_to, None
        if seek is not None and not stop.is_set():
            self.log(f'[INFO] seek to {(seek - self.start) / 1e9:.3f} s')
            return seek
        return None

    def _play(self, message, matched):
        """Publish one message; the first of a topic waits for its discovery."""
        scheduler = self.scheduler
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
        if self.executor is not None:
            self.executor.spin_once(timeout_sec=0)   # the services and parameters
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

    from tetrabot_ros.bag.qos import load_overrides

    remaps = parse_remaps(args.remap)
    overrides = (load_overrides(args.qos_profile_overrides_path)
                 if args.qos_profile_overrides_path else {})
    player = Player(open_bag(args.bag), args, log, overrides)
    player.report_problems()
    if player.start is None:
        log(f'[WARN] {args.bag}: no messages to play')
        return 0
    ros_args = ['tetrabot_replay', '--ros-args']
    for old, new in remaps.items():
        ros_args += ['--remap', f'{old}:={new}']
    stop = StopSignal()
    extra = {signal.SIGUSR1: player.request_pause_toggle} if hasattr(signal, 'SIGUSR1') else {}
    with routed(stop.trip, extra=extra), session('tetrabot_player', args=ros_args) as (
            node, executor):
        if not player.advertise(node, executor):
            log('[WARN] nothing to play')
            return 0
        status = player.run(stop)
    player.report_problems()
    log(f'[INFO] Published {player.published} messages')
    return status
