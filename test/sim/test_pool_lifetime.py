"""The study's local pool workers end with the process that opened the pool, even killed."""

import signal
import sys
import textwrap

import psutil
import pytest

from tetrabot_ros.tools.graph import processes

SCRIPT = textwrap.dedent("""
    import time
    import psutil
    from tetrabot_ros.sim.executors import open_executor

    with open_executor(jobs=2) as pool:
        list(pool.map(time.sleep, [0.5, 0.5, 0.5, 0.5]))   # both workers started
        print(*[p.pid for p in psutil.Process().children(recursive=True)], flush=True)
        time.sleep(600)
""")


@pytest.mark.skipif(not sys.platform.startswith('linux'), reason='parent-death signal: Linux')
def test_pool_workers_end_when_the_study_is_killed(tmp_path):
    log = tmp_path / 'study.log'
    proc = processes.start([sys.executable, '-c', SCRIPT], log=log)
    try:
        assert processes.wait_for(lambda: log.read_text().strip() or proc.poll() is not None,
                                  60), log.read_text()
        # the two workers and multiprocessing's resource tracker
        workers = [psutil.Process(int(pid)) for pid in log.read_text().split()]
        assert len(workers) >= 2 and proc.poll() is None, log.read_text()
    finally:
        proc.send_signal(signal.SIGKILL)   # no clean-up of ours can run
        proc.wait()
    gone, alive = psutil.wait_procs(workers, timeout=20)
    for p in alive:
        p.kill()
    assert not alive, [p.pid for p in alive]
