"""Child processes: found, started in a session of their own, stopped in order, never orphaned."""

import os
from pathlib import Path
import signal
import subprocess
import sys

from conftest import wait_for
import pytest
from tetrabot_ros.tools.graph import processes
from tetrabot_ros.tools.graph.processes import Children, executable, Interrupted, stop_processes

linux = pytest.mark.skipif(not sys.platform.startswith('linux'), reason='PR_SET_PDEATHSIG')

# A child that reports the signal that ends it in a file (argv[1]), once it is ready.
REPORTER = """
import pathlib, signal, sys, time
out = pathlib.Path(sys.argv[1])
def on(sig, _):
    out.write_text(signal.Signals(sig).name)
    sys.exit(0)
for sig in (signal.SIGINT, signal.SIGTERM):
    signal.signal(sig, on)
pathlib.Path(str(out) + '.ready').touch()
time.sleep(60)
"""


def exited(pid):
    """Return whether ``pid`` is gone (or a zombie, waiting for its parent)."""
    try:
        return Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[0] == 'Z'
    except FileNotFoundError:
        return True


def reporter(tmp_path, name):
    """Return (argv of a REPORTER child, the file it reports to)."""
    out = tmp_path / name
    return [sys.executable, '-c', REPORTER, str(out)], out


def test_executable_is_next_to_the_interpreter_or_the_bare_name():
    assert executable('tetrabot') == str(Path(sys.executable).parent / 'tetrabot')
    assert executable('no-such-tetrabot-tool') == 'no-such-tetrabot-tool'


def test_stop_sigints_then_kills_what_ignores_it():
    polite = subprocess.Popen([sys.executable, '-c', (
        'import time; print("ready", flush=True); time.sleep(60)')], stdout=subprocess.PIPE,
        text=True)
    stubborn = subprocess.Popen([sys.executable, '-c', (
        'import signal, sys, time; signal.signal(signal.SIGINT, signal.SIG_IGN); '
        'print("ready", flush=True); time.sleep(60)')], stdout=subprocess.PIPE, text=True)
    assert [p.stdout.readline().strip() for p in (polite, stubborn)] == ['ready'] * 2
    stop_processes([polite, stubborn], timeout=1.0)
    assert polite.returncode in (1, -signal.SIGINT)   # ended by the SIGINT, not killed
    assert stubborn.returncode == -signal.SIGKILL     # ignored the SIGINT, so killed


def test_a_child_starts_with_the_default_stop_signals_whatever_we_inherited(tmp_path):
    """A background job of a shell has SIGINT ignored; its children must not inherit that."""
    report = ('import signal\n'
              'for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):\n'
              '    ignored = signal.getsignal(s) is signal.SIG_IGN\n'
              '    print(s.name, "ignored" if ignored else "default")\n')
    previous = {s: signal.signal(s, signal.SIG_IGN) for s in processes.STOP_SIGNALS}
    try:
        proc = processes.start([sys.executable, '-c', report], log=tmp_path / 'child.log')
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    assert proc.wait(timeout=20) == 0
    assert (tmp_path / 'child.log').read_text().splitlines() == [
        'SIGINT default', 'SIGTERM default', 'SIGHUP default']


def test_start_logs_in_a_session_of_its_own(tmp_path):
    proc = processes.start([sys.executable, '-c', 'import os; print("pid", os.getpid())'],
                           log=tmp_path / 'child.log')
    assert proc.wait(timeout=20) == 0
    assert (tmp_path / 'child.log').read_text().split() == ['pid', str(proc.pid)]
    sleeper = processes.start([sys.executable, '-c', 'import time; time.sleep(60)'])
    try:
        assert os.getsid(sleeper.pid) == sleeper.pid != os.getsid(0)
    finally:
        stop_processes([sleeper], timeout=5)


def test_children_kills_what_ignores_sigint_after_the_deadline(tmp_path):
    ignore = ('import pathlib, signal, sys, time; signal.signal(signal.SIGINT, signal.SIG_IGN); '
              'pathlib.Path(sys.argv[1]).touch(); time.sleep(60)')
    argv, out = reporter(tmp_path, 'polite')
    with Children(timeout=1.0) as children:
        stubborn = children.start('stubborn', [sys.executable, '-c', ignore, str(tmp_path / 's')])
        polite = children.start('polite', argv)
        assert wait_for(lambda: (tmp_path / 's').exists() and Path(f'{out}.ready').exists())
        assert children.running() == ['stubborn', 'polite']
    assert stubborn.returncode == -signal.SIGKILL
    assert polite.returncode == 0 and out.read_text() == 'SIGINT'


@pytest.mark.parametrize('sig', ['SIGTERM', 'SIGHUP', 'SIGINT'])
def test_children_turns_a_stop_signal_into_interrupted_and_restores_handlers(sig):
    sig = getattr(signal, sig)
    before = {s: signal.getsignal(s) for s in processes.STOP_SIGNALS}
    with pytest.raises(Interrupted) as caught:
        with Children():
            os.kill(os.getpid(), sig)
            wait_for(lambda: False, timeout=10.0)   # the handler raises in here
    assert caught.value.signum == sig and caught.value.exit_status == 128 + sig
    assert {s: signal.getsignal(s) for s in processes.STOP_SIGNALS} == before


def test_a_signal_while_stopping_is_held_until_every_child_is_stopped(tmp_path):
    # the child answers our SIGINT with a SIGHUP to us, and takes a while to exit
    hup = ('import os, pathlib, signal, sys, time\n'
           'def on(*_):\n'
           '    os.kill(os.getppid(), signal.SIGHUP); time.sleep(0.5); sys.exit(3)\n'
           'signal.signal(signal.SIGINT, on)\n'
           'pathlib.Path(sys.argv[1]).touch(); time.sleep(60)\n')
    with pytest.raises(Interrupted) as caught:
        with Children(timeout=10.0) as children:
            child = children.start('hup', [sys.executable, '-c', hup, str(tmp_path / 'ready')])
            assert wait_for((tmp_path / 'ready').exists)
    assert caught.value.signum == signal.SIGHUP
    assert child.returncode == 3      # it finished its stop: neither interrupted nor killed


def test_a_signal_while_holding_waits_for_check():
    reached = []
    with pytest.raises(Interrupted) as caught:
        with Children() as children:
            with children.holding():
                signal.raise_signal(signal.SIGTERM)
                reached.append('after the signal')     # not interrupted here
                children.check()
                reached.append('after check')
    assert reached == ['after the signal'] and caught.value.signum == signal.SIGTERM


@linux
def test_a_child_gets_the_parent_death_signal_when_its_parent_is_killed(tmp_path):
    argv, out = reporter(tmp_path, 'orphan')
    parent = subprocess.Popen([sys.executable, '-c', (
        'import sys, time; from tetrabot_ros.tools.graph import processes; '
        'print(processes.start(sys.argv[1:]).pid, flush=True); time.sleep(60)'), *argv],
        stdout=subprocess.PIPE, text=True)
    child = int(parent.stdout.readline())
    try:
        assert wait_for(Path(f'{out}.ready').exists)
        parent.kill()
        parent.wait(timeout=10)
        assert wait_for(lambda: exited(child))
        assert out.read_text() == processes.PARENT_DEATH_SIGNAL.name
    finally:
        if not exited(child):
            os.kill(child, signal.SIGKILL)
