"""
A node or a recorder whose stop hangs still exits: the shutdown deadline (faulthandler).

A node process of run_node whose ``on_shutdown`` never returns gets SIGTERM; it must
exit with status 1 soon after the deadline (set to 1 s here) and leave every thread's
stack in its log, naming the call that hung.
"""

import signal
import sys
import textwrap

import pytest
from tetrabot_ros.tools.graph import processes

SCRIPT = textwrap.dedent("""
    import sys, threading
    from rclpy.node import Node
    from tetrabot_ros.ros import lifecycle

    lifecycle.SHUTDOWN_DEADLINE_S = 1.0

    class Stuck(Node):
        def __init__(self):
            super().__init__('stuck_on_shutdown')
            print('spinning', flush=True)

        def on_shutdown(self):
            threading.Event().wait()   # never returns

    sys.exit(lifecycle.run_node(Stuck, [sys.argv[0]]))
""")


def stop_hanging(argv, ready, log, env):
    """Start ``argv``, SIGTERM it once ``ready`` is in its log; assert status 1; return the log."""
    proc = processes.start(argv, log=log, env=env)
    try:
        assert processes.wait_for(lambda: ready in log.read_text()
                                  or proc.poll() is not None, 30), log.read_text()
        assert proc.poll() is None, log.read_text()
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=20) == 1, log.read_text()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return log.read_text()


@pytest.mark.ros
def test_a_node_whose_shutdown_hangs_exits_at_the_deadline_with_its_stacks(ros_env, tmp_path):
    out = stop_hanging([sys.executable, '-c', SCRIPT], 'spinning', tmp_path / 'stuck.log',
                       ros_env)
    assert 'Timeout (0:00:01)!' in out and 'in on_shutdown' in out, out


RECORDER = textwrap.dedent("""
    import sys, threading
    from tetrabot_ros.ros import bag_transport, lifecycle
    from tetrabot_ros.tools.cli import main

    lifecycle.SHUTDOWN_DEADLINE_S = 1.0
    bag_transport.Recorder.drain = lambda self, budget=0.3: threading.Event().wait()
    sys.exit(main(['record', '-o', sys.argv[1], 'chatter']))
""")


@pytest.mark.ros
def test_a_recorder_whose_stop_hangs_exits_at_the_deadline_with_its_stacks(ros_env, tmp_path):
    out = stop_hanging([sys.executable, '-c', RECORDER, str(tmp_path / 'bag')], 'Recording to',
                       tmp_path / 'recorder.log', ros_env)
    assert 'Timeout (0:00:01)!' in out and 'in <lambda>' in out, out
