"""
The study and the tuner on a Dask cluster (``--scheduler``) give the local pool's numbers.

The cluster is started here: a scheduler on loopback and two worker processes of one
thread (``distributed.LocalCluster``), closed at the end; then every process the tests
started is gone. ``distributed`` is in the test extra (it installs on the compat stack
too), so these tests do not skip without it: they fail.
"""

import json
from multiprocessing import resource_tracker
import socket
import sys
import time

import distributed
import psutil
import pytest

from tetrabot_ros.sim.executors import ClusterError, import_distributed, open_executor
from tetrabot_ros.tools.cli import main

pytest.importorskip('mujoco')
pytest.importorskip('cma')

#: The tiny study: 2 samples x the 7 cases at rho = rho_max, 0.5 simulated seconds each.
STUDY = ['twin', '--randomize', '2', '--seed', '5', '--seconds', '0.5', '--rho', '0.12',
         '--json']
#: The tiny tuner: 3 evaluations of 1 sample x 7 cases, two parameters.
TUNE = ['tune', '--n', '1', '--seconds', '0.5', '--rho', '0.12', '--params', 'shaped_beta',
        'shaped_lead_s', '--popsize', '2', '--seed', '3', '--evaluations', '3']


def children():
    """Return the pids of this process's descendants, less multiprocessing's tracker."""
    tracker = getattr(resource_tracker._resource_tracker, '_pid', None)
    return {p.pid for p in psutil.Process().children(recursive=True) if p.pid != tracker}


@pytest.fixture
def cluster():
    """Yield a local Dask cluster of two one-thread worker processes on 127.0.0.1."""
    before = children()
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host='127.0.0.1', dashboard_address=None) as local:
        assert local.scheduler_address.startswith('tcp://127.0.0.1:')
        yield local
    deadline = time.monotonic() + 20.0
    while children() - before and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not children() - before, 'processes of the test outlive it'


def free_port():
    """Return a loopback port nothing listens on."""
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


@pytest.mark.slow    # 2 x 14 runs of 0.5 simulated seconds, then 2 x 3 x 7
def test_the_study_and_the_tuner_on_a_dask_cluster_equal_the_local_pool(
        cluster, capsys, tmp_path):
    before = children()
    address = cluster.scheduler_address
    runs = {}
    for name, where in (('pool', ['--jobs', '2']), ('dask', ['--scheduler', address])):
        assert main(STUDY + where + ['--plot', str(tmp_path / f'{name}.png')]) == 0
        captured = capsys.readouterr()
        runs[name] = json.loads(captured.out)
        assert '[14/14]' in captured.err
        assert (f'on the Dask scheduler {address}' in captured.err) == (name == 'dask')
    assert (runs['pool']['scheduler'], runs['dask']['scheduler']) == (None, address)
    # the same machine and MuJoCo: every run's numbers are the same, bit for bit
    assert runs['dask']['samples'] == runs['pool']['samples']
    assert runs['dask']['cases'] == runs['pool']['cases']

    logs = {}
    for name, where in (('pool', ['--jobs', '2']), ('dask', ['--scheduler', address])):
        log = tmp_path / f'{name}.jsonl'
        assert main(TUNE + where + ['--log', str(log), '-o', str(tmp_path / f'{name}.yaml')]) == 0
        logs[name] = [json.loads(line) for line in log.read_text().splitlines()]
    capsys.readouterr()
    assert len(logs['dask']) == 1 + 3
    for key in ('header', 'i', 'x', 'score', 'cases'):
        assert [r.get(key) for r in logs['dask']] == [r.get(key) for r in logs['pool']], key
    # the local pools close with their study and tuner run: no process of theirs is left
    assert not children() - before


def test_a_scheduler_that_does_not_answer_is_an_error_within_the_timeout(capsys):
    address = f'tcp://127.0.0.1:{free_port()}'
    start = time.monotonic()
    with pytest.raises(ClusterError, match='no Dask scheduler answered at ' + address):
        with open_executor(scheduler=address, timeout_s=1.0):
            pass
    assert time.monotonic() - start < 10.0
    with pytest.raises(SystemExit):
        main(['twin', '--randomize', '1', '--scheduler', 'localhost:8786'])
    assert 'PROTOCOL://HOST:PORT' in capsys.readouterr().err
    assert main(['twin', '--scheduler', address]) == 1
    assert '--randomize' in capsys.readouterr().err


def test_without_distributed_the_error_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, 'distributed', None)
    with pytest.raises(ImportError, match=r'pip install "dask\[distributed\]"'):
        import_distributed()
