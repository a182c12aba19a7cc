"""
Where the study's (sample, case) runs go: this process, a local process pool, or a Dask cluster.

:func:`open_executor` is the one place that chooses. Without a scheduler address it is
this process (``jobs`` 1) or a ``ProcessPoolExecutor`` of ``jobs`` spawned processes;
given one (``tcp://HOST:PORT``) it connects a ``distributed.Client`` to that Dask
scheduler and hands out the client's ``concurrent.futures`` executor, so a lab cluster
runs the same study as one machine (docs/twin_study.md, "On a cluster"). Each run is a
pure function of its job, so where it runs does not change its numbers.

``distributed`` (``dask[distributed]``, in the ``sim`` extra) is imported only when a
scheduler is given. No ROS.
"""

from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
import importlib.metadata
import multiprocessing
import sys

from ..signals import die_with_parent

#: How long to wait for the scheduler to answer, and then for a worker to join [s].
CONNECT_TIMEOUT_S = 10.0


class ClusterError(OSError):
    """The scheduler did not answer in time, has no worker, or its workers lack the package."""


def import_distributed():
    """Return the ``distributed`` module, or raise ImportError saying what to install."""
    try:
        import distributed
    except ImportError:
        raise ImportError(
            "a --scheduler needs Dask's distributed package: "
            f'`{sys.executable} -m pip install "dask[distributed]"` (it is in '
            "tetrabot_ros's sim extra), here and on every worker") from None
    return distributed


@contextmanager
def open_executor(jobs=1, scheduler=None, timeout_s=CONNECT_TIMEOUT_S):
    """
    Yield the executor the runs go to, and close it (not the cluster) on leaving.

    ``None`` (run in this process) for ``jobs`` <= 1 without ``scheduler``; else a
    ``concurrent.futures.Executor``: ``jobs`` spawned processes (no inherited threads;
    each ends with us, :func:`~tetrabot_ros.signals.die_with_parent`),
    or, with ``scheduler`` (a Dask scheduler's address), the executor of a
    ``distributed.Client`` connected to it. Raises :class:`ClusterError` when the
    scheduler does not answer within ``timeout_s`` or no worker joins it by then. Left by
    an exception (KeyboardInterrupt too), the local pool drops the runs not started.
    """
    if scheduler:
        with _dask_client(scheduler, timeout_s) as client:
            yield client.get_executor(pure=False)
    elif jobs > 1:
        context = multiprocessing.get_context('spawn')
        # a worker whose parent is killed would wait for work forever
        pool = ProcessPoolExecutor(max_workers=jobs, mp_context=context,
                                   initializer=die_with_parent)
        try:
            yield pool
        except BaseException:   # Ctrl-C too: drop the queued runs, not wait for them all
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown(wait=True)
    else:
        yield None


@contextmanager
def _dask_client(address, timeout_s):
    """Yield a ``distributed.Client`` of ``address`` with a worker that has this package."""
    distributed = import_distributed()
    try:
        client = distributed.Client(address, timeout=timeout_s, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as err:
        raise ClusterError(
            f'no Dask scheduler answered at {address} within {timeout_s:g} s ({err}); start '
            'one with `dask scheduler` and give its tcp://HOST:PORT') from None
    try:
        try:
            client.wait_for_workers(1, timeout=timeout_s)
        except (OSError, TimeoutError) as err:
            raise ClusterError(
                f'the Dask scheduler at {address} has no worker after {timeout_s:g} s '
                f'({err}); start them with `dask worker {address}`') from None
        found = client.run(importlib.metadata.version, 'tetrabot_ros', on_error='return')
        lacking = sorted(w for w, v in found.items() if isinstance(v, BaseException))
        if lacking:
            raise ClusterError(
                f'Dask workers without tetrabot_ros: {", ".join(lacking)}; install the '
                'package (with its sim extra) in the environment each worker runs in')
        yield client
    finally:
        client.close()
