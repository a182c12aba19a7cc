"""
rclpy nodes: thin adapters that declare parameters, wire topics and call the core.

Every node's executable goes through :func:`run_node` (on
:mod:`tetrabot_ros.ros.session`'s lifecycle), which answers ``--help`` without
starting ROS, turns configuration errors (an unreadable or malformed
``--params-file``, a parameter of the wrong type or out of range) into one
``[FATAL]`` line and exit status 2, and owns SIGINT, SIGTERM and SIGHUP (a closed
terminal): rclpy's own handler would shut the context down before the node could
leave the hardware safe, so it is disabled and the node's ``on_shutdown()`` (if it
has one) runs while the context is still up.

Parameters are declared, and the type of every value given for them checked, by
:mod:`tetrabot_ros.ros.parameters`; run_node hands it the ``--params-file`` and ``-p``
layers of the command line (:func:`tetrabot_ros.model.params.ros_arg_layers`).
A node that must stop by itself (its hardware is gone) sets ``exit_code``; the
loop ends, ``on_shutdown()`` runs and the executable exits with that status.
A stop that hangs (a callback, the executor or rmw that does not return) must not
leave the process behind: once a stop signal arrives or the loop ends, the process
has :data:`SHUTDOWN_DEADLINE_S` to finish; then ``faulthandler`` prints every
thread's stack to stderr (the node's log) and exits with status 1.
Every node declares the one ``executor`` parameter (``parameters.EXECUTOR``: events or
single) and is spun on the executor it names (:func:`~tetrabot_ros.ros.session.executor_for`),
or on the one its ``make_executor()`` method returns.
"""

import contextlib
import faulthandler
import sys
import threading

from .parameters import check_overrides, ConfigError, LAYERS
from ..signals import routed

__all__ = ['ConfigError', 'run_node']

#: Seconds a node has from a stop signal (or the end of its loop) to exit (docstring).
SHUTDOWN_DEADLINE_S = 10.0


def shutdown_deadline():
    """
    Return ``arm(*_)``: its first call gives the process SHUTDOWN_DEADLINE_S s to exit.

    Past it ``faulthandler`` prints every thread's stack to stderr and exits with status
    1; ``faulthandler.cancel_dump_traceback_later()`` disarms it.
    """
    armed = []

    def arm(*_):
        if not armed:
            armed.append(True)
            faulthandler.dump_traceback_later(SHUTDOWN_DEADLINE_S, exit=True)
    return arm


def _rcl_message(err):
    """Return rcl's error message on one line, without its source locations."""
    text = ' '.join(str(err).split())
    return text.split(', at /')[0]


def run_node(make_node, argv=None, doc=''):
    """Create the node with ``make_node()``, spin it until a signal, shut down cleanly."""
    import rclpy
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
    from rclpy.impl.implementation_singleton import rclpy_implementation
    from rclpy.utilities import remove_ros_args

    from .session import initialised, spinning
    from ..model.params import ParamError, ros_arg_layers

    argv = list(sys.argv if argv is None else argv)
    try:
        LAYERS[:] = ros_arg_layers(argv)
        user_args = remove_ros_args(argv)[1:]
    except ParamError as err:
        print(f'[FATAL] {err}', file=sys.stderr)
        return 2
    except rclpy_implementation.RCLError as err:  # rcl's own parse of the arguments
        print(f'[FATAL] {_rcl_message(err)}', file=sys.stderr)
        return 2
    if '-h' in user_args or '--help' in user_args:
        print(doc.strip())
        return 0
    stop = threading.Event()
    status = 0
    arm_deadline = shutdown_deadline()

    def on_stop(*_):
        arm_deadline()
        stop.set()

    try:
        with routed(on_stop), contextlib.ExitStack() as stack:
            try:
                stack.enter_context(initialised(argv))
            except rclpy_implementation.RCLError as err:
                print(f'[FATAL] {_rcl_message(err)}', file=sys.stderr)
                return 2
            with spinning(make_node) as (node, executor):
                check_overrides(node)
                while (not stop.is_set() and rclpy.ok()
                       and getattr(node, 'exit_code', None) is None):
                    executor.spin_once(timeout_sec=0.05)
                arm_deadline()
                status = getattr(node, 'exit_code', None) or 0
    except (ConfigError, InvalidParameterTypeException, InvalidParameterValueException) as err:
        print(f'[FATAL] {err}', file=sys.stderr)
        status = 2
    finally:
        faulthandler.cancel_dump_traceback_later()
        LAYERS.clear()
    return status
