"""
Replay timing: map bag time (log time, ns) to a monotonic clock, with rate, pause and loop.

While playing, ``bag_time = anchor_bag + (clock() - anchor_clock) * rate``; pausing
freezes bag time, and resuming or changing the rate re-anchors it, so nothing jumps.
The clock and the sleep are parameters, so tests drive it with a fake clock.
"""

import math
import queue
import threading
import time


class ReplayScheduler:
    """
    When each bag time is due on the clock ``clock()`` (monotonic ns).

    ``start_ns`` is the bag time playback starts from (the bag's first log time plus
    the start offset); ``rate`` scales speed (2 = twice as fast); ``paused`` starts
    with bag time frozen at ``start_ns``.
    """

    def __init__(self, start_ns, rate=1.0, paused=False, clock=time.monotonic_ns):
        if not rate > 0 or math.isinf(rate):
            raise ValueError(f'rate must be a positive number, not {rate!r}')
        self._clock = clock
        self._rate = float(rate)
        self._paused = bool(paused)
        self._anchor_bag = int(start_ns)
        self._anchor_clock = clock()

    @property
    def rate(self):
        """Return the playback rate."""
        return self._rate

    @property
    def paused(self):
        """Whether bag time is frozen."""
        return self._paused

    def bag_now(self):
        """Return the current bag time in ns."""
        if self._paused:
            return self._anchor_bag
        return self._anchor_bag + int((self._clock() - self._anchor_clock) * self._rate)

    def _reanchor(self):
        self._anchor_bag = self.bag_now()
        self._anchor_clock = self._clock()

    def pause(self):
        """Freeze bag time."""
        self._reanchor()
        self._paused = True

    def resume(self):
        """Let bag time run again from where it stopped."""
        self._reanchor()
        self._paused = False

    def toggle_pause(self):
        """Pause if playing, resume if paused; return whether now paused."""
        (self.resume if self._paused else self.pause)()
        return self._paused

    def set_rate(self, rate):
        """Change the rate from now on, without a jump in bag time."""
        if not rate > 0 or math.isinf(rate):
            raise ValueError(f'rate must be a positive number, not {rate!r}')
        self._reanchor()
        self._rate = float(rate)

    def jump_to(self, bag_ns):
        """Set bag time to ``bag_ns`` now (a loop restarts this way)."""
        self._anchor_bag = int(bag_ns)
        self._anchor_clock = self._clock()

    def seconds_until(self, bag_ns):
        """Clock seconds until ``bag_ns`` is due (<= 0 if due; inf while paused)."""
        if self._paused:
            return math.inf
        ahead = int(bag_ns) - self.bag_now()
        return ahead / 1e9 if ahead <= 0 else ahead / self._rate / 1e9


def paced(messages, scheduler, sleep=time.sleep, should_stop=lambda: False, idle=None,
          max_sleep=0.05, release=None):
    """
    Yield each message of ``messages`` (with ``log_time_ns``) once it is due.

    Waits in sleeps of at most ``max_sleep`` seconds, calling ``idle()`` before
    each (keyboard, /clock, progress); stops when ``should_stop()``. While paused,
    ``release()`` returning true lets the next message out at once (play next).
    """
    for message in messages:
        while True:
            if should_stop():
                return
            if idle is not None:
                idle()
            if scheduler.paused and release is not None and release():
                scheduler.jump_to(message.log_time_ns)
                break
            wait = scheduler.seconds_until(message.log_time_ns)
            if wait <= 0:
                break
            sleep(min(wait, max_sleep))
        yield message


def playback_end_ns(first_ns, duration_s=-1.0, until_ns=-1):
    """
    Return the last bag time to play (None: to the end), as rosbag2's player.

    ``duration_s`` (``--playback-duration``) counts from ``first_ns``, the bag time
    playback starts at; ``until_ns`` (``--playback-until-*``) is a bag time. A
    negative value is off; with both on, the later of the two ends playback.
    """
    ends = []
    if duration_s is not None and duration_s >= 0:
        ends.append(int(first_ns) + int(round(duration_s * 1e9)))
    if until_ns is not None and until_ns >= 0:
        ends.append(int(until_ns))
    return max(ends) if ends else None


def until(messages, end_ns):
    """Yield the messages of ``messages`` up to log time ``end_ns`` (None: all)."""
    for message in messages:
        if end_ns is not None and message.log_time_ns > end_ns:
            return
        yield message


def read_ahead(items, size):
    """
    Yield ``items`` as they are produced by a thread that keeps up to ``size`` ready.

    ``--read-ahead-queue-size``: reading and decompressing the next chunk happens
    while the caller waits for the next message's time. An exception of the
    producer is raised here; closing the generator stops the producer.
    """
    if size <= 0:
        yield from items
        return
    ready = queue.Queue(maxsize=size)
    done = object()
    closing = threading.Event()

    def produce():
        try:
            for item in items:
                while not closing.is_set():
                    try:
                        ready.put((item, None), timeout=0.05)
                        break
                    except queue.Full:
                        continue
                if closing.is_set():
                    return
            result = (done, None)
        except BaseException as err:  # handed to the consumer
            result = (done, err)
        while not closing.is_set():
            try:
                ready.put(result, timeout=0.05)
                return
            except queue.Full:
                continue

    producer = threading.Thread(target=produce, name='tetrabot_read_ahead', daemon=True)
    producer.start()
    try:
        while True:
            item, err = ready.get()
            if item is done:
                if err is not None:
                    raise err
                return
            yield item
    finally:
        closing.set()
        producer.join(timeout=5)


def parse_remaps(rules):
    """Check ``old:=new`` topic remap rules; return them as ``{old: new}``."""
    result = {}
    for rule in rules or ():
        old, sep, new = rule.partition(':=')
        if not sep or not old.strip() or not new.strip() or ':=' in new:
            raise ValueError(f'remap rule {rule!r} is not of the form old_topic:=new_topic')
        result[old.strip()] = new.strip()
    return result


def format_progress(bag_ns, start_ns, end_ns, rate, paused, width=30):
    """One line of progress: bar, elapsed/total bag seconds, rate and state."""
    total = max(0, (end_ns or 0) - (start_ns or 0))
    elapsed = min(max(0, bag_ns - (start_ns or 0)), total) if total else 0
    filled = int(round(width * elapsed / total)) if total else width
    bar = '#' * filled + '-' * (width - filled)
    state = 'Paused ' if paused else 'Playing'
    return (f'[{bar}] {elapsed / 1e9:8.2f} / {total / 1e9:.2f} s  '
            f'rate {rate:.2f}  {state}')
