"""Exact-stamp pairing of several streams, as message_filters' ExactTime policy."""


class ExactSync:
    """Collect one message per input with equal stamps and pass each full set to ``callback``."""

    def __init__(self, inputs, callback, queue_size=5):
        """Pair ``inputs`` streams, keeping at most ``queue_size`` incomplete stamps."""
        self.inputs, self.callback, self.queue_size = inputs, callback, queue_size
        self._pending = {}
        self.dropped = 0

    def add(self, index, stamp, message):
        """Add ``message`` of input ``index`` with ``stamp`` (any ordered, hashable value)."""
        slots = self._pending.setdefault(stamp, [None] * self.inputs)
        slots[index] = message
        if all(m is not None for m in slots):
            for old in [s for s in self._pending if s <= stamp]:
                if old != stamp:
                    self.dropped += 1
                del self._pending[old]
            self.callback(*slots)
        while len(self._pending) > self.queue_size:
            del self._pending[min(self._pending)]
            self.dropped += 1

    def clear(self):
        """Forget every incomplete set."""
        self._pending.clear()
