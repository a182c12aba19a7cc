"""``tetrabot demo``, the README's main job, run as a user runs it (and stopped as users do)."""

import os
import signal
import subprocess
import sys

from conftest import executable, wait_for
import numpy as np
import pytest
from tetrabot_ros.hardware.mock import read_record
from tetrabot_ros.model.gait import Mode
from tetrabot_ros.model.pressure import PA_PER_BAR
from tetrabot_ros.tools import domains
from tetrabot_ros.tools.graph import processes

pytest.importorskip('rclpy')
pytestmark = [pytest.mark.ros, pytest.mark.slow]   # the demo's whole graph
psutil = pytest.importorskip('psutil')
linux = pytest.mark.skipif(not sys.platform.startswith('linux'), reason='reads /proc')


@pytest.fixture(scope='module')
def twin_demo(tmp_path_factory):
    """Run ``tetrabot demo`` as the README does (the twin, depth, video) once for the module."""
    out = tmp_path_factory.mktemp('twin_demo') / 'demo'
    with domains.reserved_domain() as domain:
        res = subprocess.run([executable('tetrabot'), 'demo', '--out', str(out)],
                             env=domains.loopback_env(domain), capture_output=True, text=True,
                             timeout=240)
    return res, out


def test_demo_runs_the_whole_graph_and_reports(twin_demo):
    res, out = twin_demo
    assert res.returncode == 0, res.stdout + res.stderr
    assert 'on the sim backend' in res.stdout
    summary = (out / 'summary.txt').read_text()
    for mode in ('stop', 'forward', 'backward', 'turn_left', 'turn_right'):
        assert f'{mode} ' in summary.split('gait modes: ')[1].splitlines()[0], summary
    assert 'orientations: #0 (top 1, front 2) -> #' in summary          # the session's remap
    assert ', 0 refused, 0 write errors' in summary
    depth = [line for line in summary.splitlines() if line.startswith('depth frames')]
    assert depth and int(depth[0].split()[2].rstrip(',')) > 100
    assert list((out / 'bag').glob('*.mcap')) and (out / 'bag' / 'metadata.yaml').is_file()
    assert 'mode forward' in res.stdout or 'mode turn' in res.stdout       # progress shown


def test_the_twin_moved_the_robot_forward_while_the_session_commanded_it(twin_demo):
    from tetrabot_ros.tools.graph.report import hub_path, load, mode_at, named

    res, out = twin_demo
    assert res.returncode == 0, res.stdout + res.stderr
    topics = load(out / 'bag')
    assert len(topics['twin/odom']) > 500, {t: len(m) for t, m in topics.items()}
    t, xy, yaw = hub_path(topics['twin/odom'])
    states = [(s, named(m)) for s, m in topics['gait/state']]
    forward = mode_at(states, t) == list(Mode).index(Mode.FORWARD)
    first = np.flatnonzero(forward)[0]
    end = first + np.flatnonzero(~forward[first:])[0]      # the session's first forward
    assert t[end] - t[first] > 5.0
    step = xy[end] - xy[first]
    heading = np.array([np.cos(yaw[first]), np.sin(yaw[first])])
    assert step @ heading > 0.05, (step, t[end] - t[first])  # > 50 mm ahead of the robot
    net = [line for line in (out / 'summary.txt').read_text().splitlines()
           if line.startswith('twin: net dx ')]
    assert net and ' mm travelled by the hub in ' in net[0]


def test_the_twin_demo_writes_its_picture_and_video(twin_demo):
    cv2 = pytest.importorskip('cv2')
    res, out = twin_demo
    assert res.returncode == 0, res.stdout + res.stderr
    picture = cv2.imread(str(out / 'demo.png'))
    assert picture is not None and picture.shape[1] > 2000    # three panels wide: the path
    closing = [line for line in (out / 'summary.txt').read_text().splitlines()
               if 's simulated, ' in line]
    assert closing and closing[0].endswith(' frames'), closing
    written = int(closing[0].split()[-2])
    simulated = float(closing[0].split('twin: ')[1].split()[0])
    assert written >= 0.9 * 15.0 * simulated > 100, closing  # 15 fps of simulated time
    video = cv2.VideoCapture(str(out / 'demo.mp4'))
    assert video.isOpened()
    frames = []
    while True:
        ok, frame = video.read()
        if not ok:
            break
        frames.append(frame)
    video.release()
    assert len(frames) == written                            # closed: every frame plays
    assert frames[-1].shape == (480, 640, 3)
    assert np.abs(frames[-1].astype(int) - frames[0]).mean() > 1.0   # the scene changed


def test_the_twin_demo_stops_the_graph_safe(twin_demo):
    res, out = twin_demo
    assert res.returncode == 0, res.stdout + res.stderr
    assert not graph_of(out)
    last = [line for line in (out / 'summary.txt').read_text().splitlines()
            if 's simulated, ' in line]
    assert last and 'last setpoints [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, ' \
        '0.5] bar' in last[0], last                        # the driver's safe state, in the twin
    assert 'wrote the safe state' in (out / 'logs' / 'pressure_driver.log').read_text()
    log = (out / 'logs' / 'twin.log').read_text()
    assert 'Traceback' not in log, log
    try:
        import tf2_msgs  # noqa: F401
    except ImportError:     # the venv: no /tf, said once at start
        assert log.count('/tf is off: tf2_msgs is not installed') == 1, log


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


#: ``bash -c`` runs "$@" as a background job, as ``tetrabot demo &`` in a script: without
#: job control the job starts with SIGINT (and SIGQUIT) ignored. Its pid goes to "$0".
BACKGROUND_JOB = '"$@" & echo $! > "$0"; wait'


@pytest.fixture
def demo(tmp_path):
    """
    Start ``tetrabot demo --no-depth --backend mock`` until it drives; reap it at teardown.

    Return (the demo's process, its folder, its graph). ``background=True`` starts it as a
    background job of a non-interactive shell; the process is then a psutil.Process.
    """
    out = tmp_path / 'demo'
    started = []

    def _start(env, background=False):
        argv = [executable('tetrabot'), 'demo', '--out', str(out), '--no-depth',
                '--backend', 'mock', '--seconds', '60']
        pidfile = tmp_path / 'demo.pid'
        if background:
            argv = ['bash', '-c', BACKGROUND_JOB, str(pidfile), *argv]
        proc = processes.start(argv, log=tmp_path / 'demo.log', env=env)
        started.append(proc)
        if background:
            assert wait_for(lambda: pidfile.exists() and pidfile.read_text().strip(), 20)
            proc = psutil.Process(int(pidfile.read_text()))
        own = [p.pid for p in started] + [proc.pid]

        def ended():
            return not proc.is_running() if background else proc.poll() is not None

        assert wait_for(lambda: ended() or (
            (out / 'logs' / 'daq_joystick.log').exists()
            and (out / 'regulator_writes.csv').exists() and len(graph_of(out, own)) >= 6),
            60), (tmp_path / 'demo.log').read_text()
        assert not ended(), (tmp_path / 'demo.log').read_text()
        assert wait_for(lambda: driving(out), 30)   # past the session's opening stop
        return proc, out, graph_of(out, own)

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
@pytest.mark.parametrize('sig', ['SIGINT', 'SIGTERM'])
def test_a_demo_started_as_a_background_job_stops_safe(demo, ros_env, tmp_path, sig):
    """Started with SIGINT ignored (``tetrabot demo &`` in a script), it still stops in order."""
    sig = getattr(signal, sig)
    job, out, graph = demo(ros_env, background=True)
    if sig == signal.SIGINT:
        os.killpg(os.getpgid(job.pid), sig)   # the shell's process group, the demo in it
    else:
        job.send_signal(sig)
    job.wait(timeout=60)
    assert wait_for(lambda: not graph_of(out), 5), [p.info['cmdline'] for p in graph_of(out)]
    assert not [p for p in graph if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
    assert_safe_and_closed(out)
    log = (tmp_path / 'demo.log').read_text()
    assert 'Traceback' not in log, log
    assert f'interrupted by {signal.Signals(sig).name} after ' in log, log


@linux
def test_the_graph_dies_with_a_killed_demo_and_ends_safe(demo, ros_env):
    proc, out, graph = demo(ros_env)
    proc.kill()
    assert proc.wait(timeout=10) == -signal.SIGKILL
    gone, alive = psutil.wait_procs(graph, timeout=30)   # the parent-death signal
    assert not alive, [p.cmdline() for p in alive]
    assert_safe_and_closed(out)
