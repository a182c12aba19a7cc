"""Shared fixtures: isolated DDS domains and node processes started as a user would."""

import os
from pathlib import Path
import signal
import time

import pytest
from tetrabot_ros.tools import domains
from tetrabot_ros.tools.graph import processes
from tetrabot_ros.tools.graph.processes import wait_for  # noqa: F401 (tests import it)

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / 'config'
DATA = ROOT / 'test' / 'data'
#: Fixtures that put a test on DDS: a test that uses one must carry the ``ros`` marker.
ROS_FIXTURES = frozenset({'ros_env', 'start_node', 'ros_node'})

# A suite started as a background job of a non-interactive shell (`./run test &`, nohup,
# a CI runner without a terminal) inherits SIGINT ignored, and so would every child it
# starts: Python's own handler here, so children start with SIGINT's default as from a
# terminal (a handler, unlike SIG_IGN, is reset by exec).
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

# MuJoCo picks its GL backend when first imported (test modules import it at collection):
# headless EGL, as tetrabot_ros.sim.twin.import_mujoco sets it, for tests that render.
os.environ.setdefault('MUJOCO_GL', 'egl')


def pytest_configure(config):
    """Fail early where ROS is required (./run test) but rclpy does not import."""
    if os.environ.get('TETRABOT_REQUIRE_ROS') == '1':
        try:
            import rclpy  # noqa: F401
        except ImportError as err:  # pragma: no cover - environment problem
            raise pytest.UsageError(f'TETRABOT_REQUIRE_ROS=1 but rclpy does not import: {err}')


def pytest_collection_modifyitems(config, items):
    """Refuse a test that uses a DDS fixture without the ``ros`` marker (pytest.ini)."""
    unmarked = [item.nodeid for item in items
                if ROS_FIXTURES & set(getattr(item, 'fixturenames', ()))
                and item.get_closest_marker('ros') is None]
    if unmarked:
        raise pytest.UsageError('tests on DDS without @pytest.mark.ros (see pytest.ini):\n  '
                                + '\n  '.join(unmarked))
    try:   # without ROS (./run compat) the `ros` tests skip; ./run test requires ROS
        import rclpy  # noqa: F401
    except ImportError as err:
        skip = pytest.mark.skip(reason=f'needs ROS 2 (rclpy): {err}')
        for item in items:
            if item.get_closest_marker('ros') is not None:
                item.add_marker(skip)


def pytest_terminal_summary(terminalreporter):
    """End with what was not checked here, grouped by the reason (test/needs.py says how)."""
    reasons = {}
    for report in terminalreporter.stats.get('skipped', ()):
        if isinstance(report.longrepr, tuple):
            reason = report.longrepr[2].removeprefix('Skipped: ')
            reasons[reason] = reasons.get(reason, 0) + 1
    if reasons:
        terminalreporter.section('not checked here')
        for reason, count in sorted(reasons.items(), key=lambda kv: -kv[1]):
            terminalreporter.line(f'{count:4d} skipped: {reason}')


def executable(name):
    """Path of one of our console scripts, next to the running interpreter first."""
    found = processes.executable(name)
    if not Path(found).is_file():
        pytest.fail(f'executable {name!r} not found; is the package installed?')
    return found


@pytest.fixture
def ros_env(monkeypatch):
    """
    Environment with a DDS domain of this test's own (1-100, reserved), loopback only.

    Sets ROS_DOMAIN_ID for this process too, so rclpy contexts created in the test
    talk to the node processes started with the returned environment.
    """
    with domains.reserved_domain() as domain:
        env = domains.loopback_env(domain)
        for key in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE'):
            monkeypatch.setenv(key, env[key])
        yield env


class NodeProcess:
    """A node started with its console script, one of ``children``; its output goes to a log."""

    def __init__(self, argv, env, log_path, children):
        self.argv = argv
        self.log_path = log_path
        self.proc = children.start(Path(argv[0]).name, argv, log=log_path, env=env)

    def output(self):
        """Everything the process printed so far."""
        return Path(self.log_path).read_text(errors='replace')

    def signal(self, sig=signal.SIGINT):
        """Send a signal to the process."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)

    def wait(self, timeout=10.0):
        """Wait for exit and return the exit code."""
        return self.proc.wait(timeout=timeout)

    def stop(self):
        """Stop the process: SIGINT, then SIGKILL if it lingers."""
        processes.stop_processes([self.proc], timeout=5)


@pytest.fixture
def start_node(ros_env, tmp_path):
    """
    Start ``name`` with ROS arguments; every process is stopped at teardown.

    The nodes die with pytest (parent-death signal); SIGINT, SIGTERM or SIGHUP of
    pytest interrupts the session, and teardown stops them as it always does.
    """
    with processes.Children(timeout=5) as children:

        def _start(name, *ros_args, args=(), env=None):
            argv = [executable(name), *args]
            if ros_args:
                argv += ['--ros-args', *ros_args]
            log = tmp_path / f'{name}-{len(children.procs)}.log'
            return NodeProcess(argv, env or ros_env, log, children)

        yield _start


@pytest.fixture
def ros_node(ros_env):
    """Yield an rclpy node of the test's own on the test's domain, spun by the helpers below."""
    rclpy = pytest.importorskip('rclpy')
    context = rclpy.context.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('test_probe', context=context)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    node.spin_until = lambda cond, timeout=10.0: spin_until(executor, cond, timeout)
    yield node
    executor.shutdown()
    node.destroy_node()
    rclpy.shutdown(context=context)


def spin_until(executor, condition, timeout=10.0):
    """Spin until ``condition()`` is true; return whether it became true in time."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        executor.spin_once(timeout_sec=0.02)
    return bool(condition())
