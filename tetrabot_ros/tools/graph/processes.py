"""
Our child processes: started, stopped, and never left behind (no rclpy).

:func:`start` is the one way to start a child: in a session of its own (a
terminal's Ctrl-C or hang-up reaches only us, and we stop the child in order),
its output in a log, SIGINT, SIGTERM and SIGHUP at their defaults whatever we
inherited, and on Linux with a parent-death signal
(``prctl(PR_SET_PDEATHSIG)``): it gets ``PARENT_DEATH_SIGNAL`` when the thread
that started it ends, so when we die, even by SIGKILL. Start children from the
main thread. :func:`stop_processes` SIGINTs children (nodes write their safe
state, ``tetrabot record`` closes its bag) and SIGKILLs those left after a
deadline. :class:`Children` ties both to a ``with`` block and turns SIGINT,
SIGTERM and SIGHUP into an orderly stop.
"""

import contextlib
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import threading
import time

from ...signals import libc_prctl, PR_SET_PDEATHSIG, STOP_SIGNALS

#: What a child gets when its parent dies: our nodes and ``tetrabot record`` leave
#: the hardware safe and close their bag on it, as on SIGINT.
PARENT_DEATH_SIGNAL = signal.SIGTERM


class Interrupted(KeyboardInterrupt):
    """A stop signal arrived; ``exit_status`` is the shell's 128 + signal number."""

    def __init__(self, signum):
        self.signum = signum
        self.name = signal.Signals(signum).name
        self.exit_status = 128 + int(signum)
        super().__init__(f'interrupted by {self.name}')


def executable(name):
    """Return the path of our console script ``name``: next to this interpreter, else PATH."""
    here = Path(sys.executable).parent / name
    # A colcon install (lab PC): lib/tetrabot_ros of the prefixes install/setup.bash gives.
    ament = [Path(p) / 'lib' / 'tetrabot_ros' / name
             for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    found = [str(p) for p in [here, *ament] if p.is_file()]
    return found[0] if found else (shutil.which(name) or name)


def _child_hook():
    """
    Return the preexec_fn that readies a child between fork and exec.

    The stop signals get their default disposition: a shell starts a background job
    with SIGINT ignored, exec keeps an ignored signal ignored, and Python leaves it so,
    so a child of such a parent would ignore our SIGINT and be killed at the deadline
    instead of writing its safe state. On Linux it also sets the parent-death signal,
    resolved here in the parent so that the child only makes the call; should we die
    before the call, the child exits at once.
    """
    prctl = libc_prctl()
    parent, sig = os.getpid(), int(PARENT_DEATH_SIGNAL)

    def hook():
        for stop in STOP_SIGNALS:
            signal.signal(stop, signal.SIG_DFL)
        if prctl is not None:
            prctl(PR_SET_PDEATHSIG, sig, 0, 0, 0)
            if os.getppid() != parent:
                os._exit(128 + sig)
    return hook


def start(argv, log=None, env=None):
    """
    Start ``argv`` as a child and return its Popen.

    Its stdout and stderr go to the file ``log`` (a path, truncated) or, without one,
    to /dev/null; ``env`` as for Popen. See the module's docstring for the session
    and the parent-death signal.
    """
    out = open(log, 'wb') if log is not None else subprocess.DEVNULL
    try:
        return subprocess.Popen(argv, env=env, stdin=subprocess.DEVNULL, stdout=out,
                                stderr=subprocess.STDOUT, start_new_session=True,
                                preexec_fn=_child_hook())
    finally:
        if log is not None:
            out.close()   # the child has its own descriptor


def stop_processes(procs, timeout=10.0):
    """SIGINT the running ``procs`` (nodes go to a safe state); kill those left at ``timeout``."""
    procs = list(procs)
    for proc in procs:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
    deadline = time.monotonic() + timeout
    for proc in procs:
        try:
            proc.wait(timeout=max(deadline - time.monotonic(), 0.0))
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


class Children:
    """
    The children started in a ``with`` block; all of them are stopped when it ends.

    Inside the block the first SIGINT, SIGTERM or SIGHUP raises :class:`Interrupted`
    in the main thread (``signum`` tells which). While children start or stop, or
    inside :meth:`holding`, a signal is held and raised afterwards: at :meth:`check`,
    when the block ends, or at the next :meth:`start`. Later signals are ignored: the
    stop is already under way, and it has its deadline. The previous handlers come
    back when the block ends.
    """

    def __init__(self, timeout=10.0):
        self.timeout = timeout
        self.procs = []             #: (name, Popen) in the order started
        self.signum = None          #: the stop signal received, if any
        self._holding = False
        self._raised = False
        self._previous = {}

    def __enter__(self):
        """Own the stop signals (:data:`tetrabot_ros.signals.STOP_SIGNALS`; main thread only)."""
        if threading.current_thread() is threading.main_thread():
            self._previous = {sig: signal.signal(sig, self._on_signal) for sig in STOP_SIGNALS}
        return self

    def __exit__(self, exc_type, exc, tb):
        """Stop every child still running, restore the handlers, raise a held signal."""
        try:
            self.stop()
        finally:
            for sig, handler in self._previous.items():
                signal.signal(sig, handler)
            self._previous = {}
        if exc_type is None:
            self._raise_held()
        return False

    def _on_signal(self, signum, frame):
        if self.signum is None:
            self.signum = signum
            if not self._holding:
                self._raise_held()

    def _raise_held(self):
        if self.signum is not None and not self._raised:
            self._raised = True
            raise Interrupted(self.signum)

    def check(self):
        """Raise :class:`Interrupted` if a stop signal came (a held one too)."""
        self._raise_held()

    @contextlib.contextmanager
    def holding(self):
        """
        Hold stop signals in the ``with`` block: they are raised at :meth:`check` or after.

        For code that must not be interrupted anywhere, such as rclpy's: an exception
        raised while it builds a message comes out as a RuntimeError instead.
        """
        outer, self._holding = self._holding, True
        try:
            yield
        finally:
            self._holding = outer

    def start(self, name, argv, log=None, env=None):
        """Start ``argv`` (see :func:`start`) as the child ``name``; return its Popen."""
        self._raise_held()
        with self.holding():
            proc = start(argv, log, env)
            self.procs.append((name, proc))
        self._raise_held()
        return proc

    def stop(self, *names, timeout=None):
        """Stop the children ``names`` (default: all) together; see :func:`stop_processes`."""
        with self.holding():
            stop_processes([p for n, p in self.procs if not names or n in names],
                           self.timeout if timeout is None else timeout)

    def running(self):
        """Return the names of the children still running."""
        return [name for name, proc in self.procs if proc.poll() is None]


def wait_for(condition, timeout=20.0, poll=0.02):
    """Poll ``condition()`` until true or ``timeout`` s passed; return its last value."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(poll)
    return condition()


def run_main(main, *args):
    """Return the exit status of ``main(*args)``; 128 + the signal's number if it was stopped."""
    try:
        return main(*args)
    except Interrupted as sig:
        print(f'{sig}; its children are stopped', file=sys.stderr)
        return sig.exit_status
