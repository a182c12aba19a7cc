"""
The stop signals every process of ours handles alike, and routing them (no rclpy).

SIGINT (Ctrl-C), SIGTERM (``kill``, a demo or a test stopping us) and SIGHUP (a
closed terminal) all mean "stop cleanly": a node leaves the hardware safe, the
recorder closes its bag, a parent stops its children in order.
"""

import contextlib
import signal

#: The signals that stop a process of ours cleanly.
STOP_SIGNALS = tuple(getattr(signal, name) for name in ('SIGINT', 'SIGTERM', 'SIGHUP')
                     if hasattr(signal, name))


@contextlib.contextmanager
def routed(handler, signals=STOP_SIGNALS, extra=None):
    """
    Call ``handler(signum, frame)`` on each of ``signals`` inside the ``with`` block.

    ``extra`` maps further signals to handlers (e.g. SIGUSR1 to a pause toggle).
    Python runs handlers in the main thread only, so enter the block from there.
    The previous handlers come back when the block ends.
    """
    handlers = dict.fromkeys(signals, handler)
    handlers.update(extra or {})
    previous = {sig: signal.signal(sig, h) for sig, h in handlers.items()}
    try:
        yield
    finally:
        for sig, h in previous.items():
            signal.signal(sig, h)
