"""Our console scripts as child processes: find them, stop them (no rclpy)."""

from pathlib import Path
import shutil
import signal
import subprocess
import sys


def executable(name):
    """Return the path of our console script ``name``: next to this interpreter, else PATH."""
    here = Path(sys.executable).parent / name
    return str(here) if here.exists() else (shutil.which(name) or name)


def stop_processes(procs, timeout=10.0):
    """SIGINT the running ``procs`` (nodes go to a safe state); kill any left after ``timeout``."""
    for proc in procs:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
    for proc in procs:
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
