"""
``tetrabot demo`` on one clock: the twin's ``/clock``, whatever the load on the machine.

The demo runs twice, on a quiet machine and with both cores kept busy by a CPU burner
this test starts (two Python processes spinning, started with default signal
dispositions and stopped at the end): on simulated time the robot must end where it
ended on the quiet machine, within 5 % of the distance and 5 deg of yaw, however much
slower the twin stepped; and every time in the bag (log and publish times, header
stamps) is simulated time, within the run's simulated seconds.
"""

import os
import re
import subprocess
import sys
import time

from conftest import executable, wait_for
import numpy as np
import pytest
from tetrabot_ros.tools import domains
from tetrabot_ros.tools.graph import processes

pytest.importorskip('rclpy')
pytestmark = [pytest.mark.ros, pytest.mark.slow]   # two runs of the demo's whole graph
psutil = pytest.importorskip('psutil')

#: The bundled session's rows the runs play (forward, forward turning left, turning right
#: in place, backward, stop at 17.5 s), then a stop held to 21 s: the graph stops
#: (in some simulated time of its own) while the robot stands.
LAST_ROW_S, END_S = 17.5, 21.0

#: Simulated seconds each run lasts: into the stop.
SECONDS = 19.5

#: A process that keeps one core busy until stopped.
BURN = 'while True:\n    pass\n'

SUMMARY = re.compile(r'twin: net dx (?P<dx>[-+]\d+) mm, dy (?P<dy>[-+]\d+) mm, yaw '
                     r'(?P<yaw>[-+][\d.]+) deg')
CLOSING = re.compile(r'twin: (?P<sim>[\d.]+) s simulated, [\d.]+ s stepped in '
                     r'(?P<wall>[\d.]+) s of wall time \(real-time factor (?P<factor>[\d.]+)\)')


def write_session(path):
    """Write the bundled session up to LAST_ROW_S and a stop held to END_S."""
    from tetrabot_ros.tools.graph.demo import SESSION

    rows = [line for line in SESSION.read_text().splitlines()
            if not line[:1].isdigit() or float(line.split(',')[0]) <= LAST_ROW_S]
    path.write_text('\n'.join(rows + [f'{END_S},3.0,3.0,0']) + '\n')
    return path


def run_demo(out, session):
    """Run the demo on the twin (no depth, no video) for SECONDS; return its numbers."""
    with domains.reserved_domain() as domain:
        res = subprocess.run([executable('tetrabot'), 'demo', '--out', str(out), '--no-depth',
                              '--video-fps', '0', '--seconds', str(SECONDS),
                              '--session', str(session)],
                             env=domains.loopback_env(domain), capture_output=True, text=True,
                             timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    summary = (out / 'summary.txt').read_text()
    net, closing = SUMMARY.search(summary), CLOSING.search(summary)
    assert net and closing, summary
    return {'dx': float(net['dx']), 'dy': float(net['dy']), 'yaw': float(net['yaw']),
            'sim': float(closing['sim']), 'wall': float(closing['wall']),
            'factor': float(closing['factor']), 'summary': summary}


@pytest.fixture(scope='module')
def quiet_and_loaded(tmp_path_factory):
    """Run the demo on the machine as it is, then with both cores loaded; return both."""
    root = tmp_path_factory.mktemp('demo_clock')
    session = write_session(root / 'session.csv')
    quiet = run_demo(root / 'quiet', session)
    burners = [processes.start([sys.executable, '-c', BURN], log=root / f'burner{k}.log',
                               env=dict(os.environ))
               for k in range(2)]
    try:
        assert wait_for(lambda: all(psutil.Process(p.pid).cpu_times().user > 0.2
                                    for p in burners), 10)
        began = time.monotonic()
        loaded = run_demo(root / 'loaded', session)
        loaded['burnt'] = sum(psutil.Process(p.pid).cpu_times().user for p in burners)
        loaded['run_s'] = time.monotonic() - began
    finally:
        processes.stop_processes(burners, timeout=5)
    assert all(p.poll() is not None for p in burners)
    return root, quiet, loaded


def test_the_robot_ends_in_the_same_place_quiet_or_loaded(quiet_and_loaded):
    _, quiet, loaded = quiet_and_loaded
    numbers = {k: {n: v for n, v in run.items() if n != 'summary'}
               for k, run in (('quiet', quiet), ('loaded', loaded))}
    # the burner ran: over a core's worth of CPU through the loaded run (the machine is
    # shared, so the quiet run's factor is not always higher)
    assert loaded['burnt'] > 0.5 * loaded['run_s'], numbers
    end_q = np.array([quiet['dx'], quiet['dy']])
    end_l = np.array([loaded['dx'], loaded['dy']])
    assert np.hypot(*end_q) > 200.0, numbers                  # it walked: > 200 mm
    assert abs(np.hypot(*end_l) - np.hypot(*end_q)) <= 0.05 * np.hypot(*end_q), numbers
    assert np.hypot(*(end_l - end_q)) <= 0.05 * np.hypot(*end_q), numbers
    assert abs(loaded['yaw'] - quiet['yaw']) <= 5.0, numbers


@pytest.mark.parametrize('run', ['quiet', 'loaded'])
def test_every_time_in_the_bag_is_simulated_time(quiet_and_loaded, run):
    from tetrabot_ros.bag.decode import read_messages

    root, quiet, loaded = quiet_and_loaded
    sim = {'quiet': quiet, 'loaded': loaded}[run]['sim']
    topics = read_messages(root / run / 'bag', publish_time=True)
    assert {'/tetrabot_demo/joy', '/tetrabot_demo/gait/state', '/tetrabot_demo/twin/odom',
            '/diagnostics'} <= set(topics), sorted(topics)
    stamped = 0
    for topic, items in topics.items():
        for log_ns, publish_ns, msg in items:
            assert 0 <= log_ns * 1e-9 <= sim + 0.05 and publish_ns == log_ns, (topic, log_ns)
            header = getattr(msg, 'header', None)
            if header is None:
                continue
            stamp = header.stamp.sec + 1e-9 * header.stamp.nanosec
            # stamped by the sender on the same clock, received within 1 s of it
            assert 0 < stamp <= sim + 0.05 and abs(stamp - log_ns * 1e-9) < 1.0, (
                topic, stamp, log_ns * 1e-9)
            stamped += 1
    assert stamped > 1000


def test_the_session_plays_in_simulated_seconds(quiet_and_loaded):
    from tetrabot_ros.model.gait import Mode
    from tetrabot_ros.tools.graph.report import load, named

    root, _, loaded = quiet_and_loaded
    commands = [(t, list(Mode)[int(named(m)['mode'])]) for t, m in
                load(root / 'loaded' / 'bag')['gait/command']]
    changes = [(t, mode) for (t, mode), (_, before) in zip(commands[1:], commands)
               if mode != before]
    # the session: forward at 2 s (and turning left at 6 s), turning right in place at
    # 10 s, backward at 13.5 s, stop at 17.5 s: the mapper's commands follow each row
    # 8, 3.5 and 4 s of the twin apart, on the loaded machine too
    starts = {mode: t for t, mode in reversed(changes)}
    assert {Mode.FORWARD, Mode.TURN_RIGHT, Mode.BACKWARD, Mode.STOP} <= set(starts), changes
    assert starts[Mode.TURN_RIGHT] - starts[Mode.FORWARD] == pytest.approx(8.0, abs=0.05)
    assert starts[Mode.BACKWARD] - starts[Mode.TURN_RIGHT] == pytest.approx(3.5, abs=0.05)
    assert starts[Mode.STOP] - starts[Mode.BACKWARD] == pytest.approx(4.0, abs=0.05)
