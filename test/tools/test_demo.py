"""``tetrabot demo``, the README's main job, run as a user runs it (and stopped as users do)."""

import os
import signal
import subprocess
import sys

from conftest import executable, wait_for
import numpy as np
import pytest
from tetrabot_ros.hardware.mock import read_record
from tetrabot_ros.model.pressure import PA_PER_BAR
from tetrabot_ros.tools.graph import processes

pytest.importorskip('rclpy')
pytestmark = [pytest.mark.ros, pytest.mark.slow]   # the demo's whole graph
psutil = pytest.importorskip('psutil')
linux = pytest.mark.skipif(not sys.platform.startswith('linux'), reason='reads /proc')


def test_demo_runs_the_whole_graph_and_reports(ros_env, tmp_path):
    out = tmp_path / 'demo'
    res = subprocess.run([executable('tetrabot'), 'demo', '--out', str(out)], env=ros_env,
                         capture_output=True, text=True, timeout=240)
    assert res.returncode == 0, res.stdout + res.stderr
    summary = (out / 'summary.txt').read_text()
    for mode in ('stop', 'forward', 'backward', 'turn_left', 'turn_right'):
        assert f'{mode} ' in summary.split('gait modes: ')[1].splitlines()[0], summary
    assert 'orientations: #0 (top 1, front 2) -> #' in summary          # the session's remap
    assert ', 0 refused, 0 write errors' in summary
    assert 'last write [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5] bar ' \
           '(closed cleanly)' in summary                                   # safe state at exit
    depth = [line for line in summary.splitlines() if line.startswith('depth frames')]
    assert depth and int(depth[0].split()[2].rstrip(',')) > 100
    assert (out / 'demo.png').stat().st_size > 50000
    assert list((out / 'bag').glob('*.mcap')) and (out / 'bag' / 'metadata.yaml').is_file()
    assert 'mode forward' in res.stdout or 'mode turn' in res.stdout       # progress shown


def graph_of(out, but=()):
    """Return the processes whose arguments name the demo folder ``out`` (its graph)."""
    found = []
    for proc in psutil.process_iter(['pid', 'cmdline', 'status']):
        try:
            if proc.info['status'] != psutil.STATUS_ZOMBIE and proc.pid not in but and \
                    any(str(out) in arg for arg in proc.info['cmdline'] or ()):
                found.append(proc)
        except psutil.Error:
            continue
    return found


def driving(out):
    """Return whether the regulators' last write is away from the safe 0.5 bar."""
    pa = read_record(out / 'regulator_writes.csv').pa
    return len(pa) > 0 and bool(np.abs(pa[-1] / PA_PER_BAR - 0.5).max() > 0.05)


@pytest.fixture
def demo(tmp_path):
    """Start ``tetrabot demo --no-depth`` until the graph drives the mock; reap it at teardown."""
    out = tmp_path / 'demo'
    started = []

    def _start(env):
        argv = [executable('tetrabot'), 'demo', '--out', str(out), '--no-depth',
                '--seconds', '60']
        proc = processes.start(argv, log=tmp_path / 'demo.log', env=env)
        started.append(proc)
        assert wait_for(lambda: proc.poll() is not None or (
            (out / 'logs' / 'daq_joystick.log').exists()
            and (out / 'regulator_writes.csv').exists() and len(graph_of(out, [proc.pid])) >= 6),
            60), (tmp_path / 'demo.log').read_text()
        assert proc.poll() is None, (tmp_path / 'demo.log').read_text()
        assert wait_for(lambda: driving(out), 30)   # past the session's opening stop
        return proc, out, graph_of(out, [proc.pid])

    yield _start
    processes.stop_processes(started, timeout=20)
    left = graph_of(out)          # a failed test must not leave a graph driving a mock
    for proc in left:
        proc.send_signal(signal.SIGINT)
    for proc in psutil.wait_procs(left, timeout=10)[1]:
        proc.kill()


def assert_safe_and_closed(out):
    """Assert the regulators' last write is the safe 0.5 bar on all 12, the bag has metadata."""
    record = read_record(out / 'regulator_writes.csv')
    assert np.allclose(record.pa[-1] / PA_PER_BAR, 0.5, atol=0.01), record.pa[-1] / PA_PER_BAR
    assert record.closed
    assert (out / 'bag' / 'metadata.yaml').is_file()


@linux
@pytest.mark.parametrize('sig', ['SIGTERM', 'SIGHUP', 'SIGINT'])
def test_a_signal_stops_the_whole_graph_safe(demo, ros_env, tmp_path, sig):
    sig = getattr(signal, sig)
    env = dict(ros_env)
    if sig == signal.SIGINT:      # and the demo reserves a domain of its own when none is set
        env.pop('ROS_DOMAIN_ID')
    proc, out, graph = demo(env)
    if sig == signal.SIGINT:
        os.killpg(proc.pid, sig)  # Ctrl-C: the terminal signals the foreground process group
    else:
        proc.send_signal(sig)
    assert proc.wait(timeout=60) == 128 + sig
    log = (tmp_path / 'demo.log').read_text()
    assert wait_for(lambda: not graph_of(out), 5), [p.info['cmdline'] for p in graph_of(out)]
    assert not [p for p in graph if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
    assert_safe_and_closed(out)
    assert 'Traceback' not in log, log
    assert f'interrupted by {signal.Signals(sig).name} after ' in log, log
    assert 'regulators: ' in (out / 'summary.txt').read_text()   # the partial bag, summarised
    if sig == signal.SIGINT:
        domain = int(log.split('(ROS_DOMAIN_ID ')[1].split(')')[0])
        assert 1 <= domain <= 100, log


@linux
def test_the_graph_dies_with_a_killed_demo_and_ends_safe(demo, ros_env):
    proc, out, graph = demo(ros_env)
    proc.kill()
    assert proc.wait(timeout=10) == -signal.SIGKILL
    gone, alive = psutil.wait_procs(graph, timeout=30)   # the parent-death signal
    assert not alive, [p.cmdline() for p in alive]
    assert_safe_and_closed(out)
