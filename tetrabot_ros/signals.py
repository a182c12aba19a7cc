"""
The stop signals every process of ours handles alike, and routing them (no rclpy).

SIGINT (Ctrl-C), SIGTERM (``kill``, a demo or a test stopping us) and SIGHUP (a
closed terminal) all mean "stop cleanly": a node leaves the hardware safe, the
recorder closes its bag, a parent stops its children in order. On Linux a child can
also ask to be signalled when its parent dies (:func:`die_with_parent`).
"""

import contextlib
import ctypes
import functools
import signal
import sys

PR_SET_PDEATHSIG = 1   # <linux/prctl.h>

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


@functools.lru_cache(maxsize=None)
def libc_prctl():
    """Return libc's prctl (Linux), or None."""
    if not sys.platform.startswith('linux'):
        return None
    prctl = ctypes.CDLL(None, use_errno=True).prctl
    prctl.argtypes = [ctypes.c_int, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong,
                      ctypes.c_ulong]
    prctl.restype = ctypes.c_int
    return prctl


def die_with_parent(sig=signal.SIGTERM):
    """
    Have this process get ``sig`` when its parent (the thread that started it) ends.

    Linux only (``prctl(PR_SET_PDEATHSIG)``); elsewhere nothing. For pool workers, whose
    parent may be killed without closing the pool: they would wait for work forever.
    """
    prctl = libc_prctl()
    if prctl is not None:
        prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0)
