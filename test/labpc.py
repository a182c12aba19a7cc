"""
The lab PC in tests: the package built with colcon, ``ros2`` and ``ros2 launch``.

On a ROS 2 Jazzy PC these come from apt; in a virtualenv from ``./run install``,
which installs ros2cli, launch and launch_ros from ``../shared/lab-pc`` where that
exists. Tests that need them skip without them, and fail under
``TETRABOT_REQUIRE_ROS=1`` (CI; test/needs.py). The workspace is built once per
session (test_package.py's colcon helpers); every command runs in the environment
``install/setup.sh`` gives, on the test's own ROS_DOMAIN_ID, and is tagged so that a
``/proc`` scan finds whatever it left running (ros2's daemon included).
"""

import importlib.util
import os
from pathlib import Path
import re
import shutil
import subprocess
import sys
import time
import uuid

import needs
from tetrabot_ros.tools import faults
from tetrabot_ros.tools.graph import processes
from tetrabot_ros.tools.graph.processes import wait_for

PACKAGE = 'tetrabot_ros'
#: What the harness adds to the ROS wheels: ros2cli and launch_ros (modules).
MODULES = ('ros2cli', 'ros2launch', 'launch', 'launch_ros')

_built = {}


def ros2_path():
    """Return the ``ros2`` executable, or skip (fail under TETRABOT_REQUIRE_ROS=1)."""
    missing = [m for m in MODULES if importlib.util.find_spec(m) is None]
    here = Path(sys.executable).parent / 'ros2'
    found = str(here) if here.is_file() else shutil.which('ros2')
    if found is None:
        missing.append('the ros2 command')
    if missing:
        needs.missing('ROS', 'the ROS CLI and launch (' + ', '.join(missing) + ')')
    return found


def workspace(tmp_path_factory):
    """Return the session's colcon workspace with the package built (test_package.py)."""
    from test_package import _colcon, _copy_source, _output, Workspace

    if 'ws' not in _built:
        ws = Workspace(tmp_path_factory.mktemp('lab_pc_ws'))
        _copy_source(ws.src)
        ws.build = _colcon(ws.root, 'build', '--base-paths', 'src', '--build-base', 'build',
                           '--install-base', 'install', '--executor', 'sequential')
        assert ws.build.returncode == 0, f'colcon build failed:\n{_output(ws.build)}'
        _built['ws'] = ws
    return _built['ws']


def lab_env(ws, base_env):
    """
    Return ``base_env`` after ``. install/setup.sh``, tagged for :func:`leftovers`.

    The virtualenv's ROS (the wheels and the harness) goes on AMENT_PREFIX_PATH first,
    as /opt/ros/jazzy/setup.bash would put apt's, and its bin on PATH.
    """
    from test_package import _setup_sh_env

    env = dict(base_env)
    prefixes = [p for p in env.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    if (Path(sys.prefix) / 'share' / 'ament_index').is_dir() and sys.prefix not in prefixes:
        prefixes.append(sys.prefix)
    env['AMENT_PREFIX_PATH'] = os.pathsep.join(prefixes)
    env['PATH'] = os.pathsep.join([str(Path(sys.executable).parent), env.get('PATH', '')])
    env = _setup_sh_env(ws.install, env)
    env[faults.TAG] = uuid.uuid4().hex
    env['PYTHONUNBUFFERED'] = '1'
    return env


def leftovers(env, daemon=True):
    """Return (pid, command line) of the processes still running with ``env``'s tag."""
    return [(pid, cmd) for pid, cmd in faults.leftovers(env[faults.TAG])
            if daemon or 'ros2cli.daemon' not in cmd]


def ros2(env, *args, timeout=60.0, cwd=None):
    """Run ``ros2 ARGS`` in ``env``; return the completed process (text)."""
    return until_discovered(lambda: subprocess.run(
        [ros2_path(), *args], env=env, capture_output=True, text=True, timeout=timeout,
        stdin=subprocess.DEVNULL, cwd=cwd))


def until_discovered(run, timeout=20.0):
    """
    Return ``run()`` (a ros2 CLI call), run again while it says "Node not found".

    A fresh ros2 process (or the daemon) discovers the graph asynchronously, so a node
    that ``ros2 node list`` showed may not be known yet to the next call: wait until it
    is, up to ``timeout``.
    """
    deadline = time.monotonic() + timeout
    while True:
        proc = run()
        if (proc.returncode == 0 or 'Node not found' not in proc.stdout + proc.stderr
                or time.monotonic() >= deadline):
            return proc


def stop_daemon(env):
    """Stop the ros2 daemon the CLI may have spawned on ``env``'s domain."""
    subprocess.run([ros2_path(), 'daemon', 'stop'], env=env, capture_output=True,
                   timeout=60, stdin=subprocess.DEVNULL)


def node_list(env):
    """
    Return the node names ``ros2 node list`` shows.

    Through ros2's daemon (the first call starts it), so that later ``ros2 param`` calls
    find the nodes the daemon has already discovered.
    """
    proc = ros2(env, 'node', 'list')
    return set(proc.stdout.split()) if proc.returncode == 0 else set()


class Launch:
    """``ros2 launch tetrabot_ros teleop.launch.py ARGS`` as a child in ``children``."""

    def __init__(self, children, env, log, *arguments):
        self.env = env
        self.log = Path(log)
        self.proc = children.start('ros2 launch', [
            ros2_path(), 'launch', PACKAGE, 'teleop.launch.py', *arguments], log=log, env=env)

    def output(self):
        """Return what launch and its nodes printed so far."""
        return self.log.read_text(errors='replace')

    def started(self):
        """Return {process name: [pids]} from launch's 'process started' lines."""
        found = {}
        for name, pid in re.findall(r'\[INFO\] \[([\w-]+)-\d+\]: process started with pid '
                                    r'\[(\d+)\]', self.output()):
            found.setdefault(name, []).append(int(pid))
        return found

    def nodes(self):
        """Return the node names ``ros2 node list`` shows."""
        return node_list(self.env)

    def interrupt(self, timeout=5.0):
        """
        Ctrl-C: SIGINT ``ros2 launch``'s process group; return the s until all of it is gone.

        A terminal signals the whole foreground group, the launch and its nodes. Signalled
        alone, launch can sit on its Shutdown event while its nodes print nothing
        (ros2/launch_ros#199): in one CI check it forwarded nothing in 5 s.
        """
        import os

        start = time.monotonic()
        os.killpg(self.proc.pid, 2)
        try:
            self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            pass
        wait_for(lambda: not leftovers(self.env, daemon=False),
                 max(timeout - (time.monotonic() - start), 0))
        return time.monotonic() - start


def topic_rate(env, topic, log, seconds=6.0, window=200, during=None):
    """
    Return the rates ``ros2 topic hz --window WINDOW TOPIC`` prints in ``seconds`` s.

    Or while ``during()`` runs, if given. Each is the mean rate over the last ``window``
    messages from receive times in hz's own process, which a loaded machine delays: for
    information (:func:`publish_times` gives the publisher's); ``log`` keeps the output.
    """
    proc = processes.start([ros2_path(), 'topic', 'hz', '--window', str(window), topic],
                           log=log, env=env)
    try:
        if during is None:
            proc.wait(timeout=seconds)  # the measurement window: hz runs until stopped
        else:
            during()
    except subprocess.TimeoutExpired:
        pass
    finally:
        processes.stop_processes([proc], timeout=5)
    return [float(x) for x in re.findall(r'average rate: ([0-9.]+)', Path(log).read_text())]


def publish_times(node, msg_type, topic, stamp=None, depth=100):
    """
    Subscribe rclpy ``node`` to ``topic`` (reliable, ``depth``); return the list it fills.

    One (publication sequence number or None, time [s]) per message: the time the
    publisher's DDS writer stamped it with, or ``stamp(msg)`` [s] (a header stamp).
    """
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    times = []

    def on_message(msg, info):
        t = info['source_timestamp'] * 1e-9 if stamp is None else stamp(msg)
        times.append((info.get('publication_sequence_number'), t))

    node.create_subscription(msg_type, topic, on_message,
                             QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE))
    return times


def mean_rate(times):
    """
    Return the publisher's mean rate [Hz] over :func:`publish_times` ``times``.

    Counted by sequence numbers where the DDS gives them (a message the reader dropped
    does not lower it), else by the messages received; 0.0 for fewer than two.
    """
    if len(times) < 2:
        return 0.0
    (first_seq, first), (last_seq, last) = times[0], times[-1]
    published = len(times) - 1 if None in (first_seq, last_seq) else last_seq - first_seq
    return published / (last - first) if last > first else 0.0
