"""Child-process helpers: our console scripts found, stopped by SIGINT or killed."""

from pathlib import Path
import signal
import subprocess
import sys

from tetrabot_ros.processes import executable, stop_processes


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
