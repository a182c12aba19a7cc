"""
Fault injection on the running teleop graph (docs/faults.md).

CI cost about 90 s on 2 cores: one graph (real processes over DDS, mock backend)
serves every case; each case injects one fault, is judged on the mock's write record
and repairs the graph. One repeat per case: ``benchmarks/bench_faults.py`` repeats
them for docs/faults.md's figures (median and maximum).
"""

import os
import signal
import subprocess
import sys

from conftest import executable, wait_for
import pytest
from tetrabot_ros.tools import domains, faults

pytest.importorskip('rclpy')
pytestmark = [pytest.mark.ros, pytest.mark.slow]   # one graph for every case


@pytest.fixture(scope='module')
def teleop_graph(tmp_path_factory):
    """Yield one running graph on a domain of its own; stop it at the end."""
    with domains.reserved_domain() as domain:
        g = faults.Graph(tmp_path_factory.mktemp('faults'), domains.loopback_env(domain))
        try:
            g.start_all()
            yield g
        finally:
            g.stop()


@pytest.mark.parametrize('case', faults.CASES, ids=[c.name for c in faults.CASES])
def test_fault(teleop_graph, case):
    outcome = faults.run_case(teleop_graph, case)
    assert not outcome.problems, (f'{case.name} (expected: {case.expected}): '
                                  f'{outcome.problems}; {outcome.notes}; logs in '
                                  f'{teleop_graph.dir}')
    assert outcome.seconds is not None
    assert not teleop_graph.strays(), 'a process of the case outlived it'


def test_recorder_kept_everything_and_nothing_is_left_running(teleop_graph):
    status, said = teleop_graph.stop_recorder()
    assert status == 0 and said, teleop_graph.log('record')
    assert faults.bag_messages(teleop_graph.bag) == said     # rosbags: an independent reader
    assert said > 100
    assert teleop_graph.stop() == []


def test_nothing_is_left_running_when_the_demo_ends(tmp_path):
    with domains.reserved_domain() as domain:
        tag = f'demo-{os.getpid()}'
        env = dict(domains.loopback_env(domain), **{faults.TAG: tag})
        res = subprocess.run([executable('tetrabot'), 'demo', '--no-depth', '--seconds', '2',
                              '--out', str(tmp_path / 'demo')], env=env, capture_output=True,
                             text=True, timeout=120)
        assert res.returncode == 0, res.stdout + res.stderr
        assert faults.leftovers(tag) == []


def _alive(pid):
    """Return whether process ``pid`` runs (a zombie, dead but not reaped, does not)."""
    try:
        status = open(f'/proc/{pid}/status').read()
    except OSError:
        return False
    return '\nState:\tZ' not in status


@pytest.mark.skipif(not sys.platform.startswith('linux'), reason='PR_SET_PDEATHSIG')
def test_a_graph_member_dies_with_the_process_that_started_it(tmp_path, ros_env):
    code = ('import os, sys, time\n'
            'from tetrabot_ros.tools import faults\n'
            'g = faults.Graph(sys.argv[1], dict(os.environ))\n'
            "print(g.start('robot_markers').pid, flush=True)\n"
            'time.sleep(120)\n')
    parent = subprocess.Popen([sys.executable, '-c', code, str(tmp_path)], env=ros_env,
                              stdout=subprocess.PIPE, text=True)
    member = int(parent.stdout.readline())
    try:
        assert wait_for(lambda: faults.catches(member, signal.SIGTERM), 30), 'it never ran'
        parent.kill()   # no chance to stop its children: the parent-death signal must
        parent.wait(10)
        assert wait_for(lambda: not _alive(member), 20), 'the member outlived its starter'
    finally:
        if _alive(member):
            os.kill(member, signal.SIGKILL)
