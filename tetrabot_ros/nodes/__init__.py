"""rclpy nodes: thin adapters that declare parameters, wire topics and call the core.

Every node's executable goes through :func:`run_node`, which answers ``--help``
without starting ROS, turns configuration errors into one clear line and exit
status 2, and owns SIGINT/SIGTERM: rclpy's own handler would shut the context
down before the node could leave the hardware safe, so it is disabled and the
node's ``on_shutdown()`` (if it has one) runs while the context is still up.
"""

import signal
import sys
import threading


class ConfigError(ValueError):
    """A parameter or file that the node cannot start with; the message says what to fix."""


def run_node(make_node, argv=None, doc=''):
    """Create the node with ``make_node()``, spin it until a signal, shut down cleanly."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    from rclpy.utilities import remove_ros_args

    argv = list(sys.argv if argv is None else argv)
    user_args = remove_ros_args(argv)[1:]
    if '-h' in user_args or '--help' in user_args:
        print(doc.strip())
        return 0
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    previous = {sig: signal.signal(sig, lambda *_: stop.set())
                for sig in (signal.SIGINT, signal.SIGTERM)}
    node = None
    status = 0
    try:
        node = make_node()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=0.05)
    except ConfigError as err:
        print(f'[FATAL] {err}', file=sys.stderr)
        status = 2
    finally:
        if node is not None:
            on_shutdown = getattr(node, 'on_shutdown', None)
            if on_shutdown is not None:
                on_shutdown()
            node.destroy_node()
        rclpy.try_shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return status
