"""
The one rclpy lifecycle of our processes: init, a node in an executor, clean shutdown.

rclpy's own signal handler would shut the context down at SIGINT before a node could
leave the hardware safe, or before the recorder wrote what it had received; so
:func:`initialised` starts rclpy without it, and the stop signals are ours
(:func:`tetrabot_ros.signals.routed`). :func:`spinning` creates the node and its
executor and, at the end, runs the node's ``on_shutdown()`` (if it has one) while
the context is still up, then shuts the executor, the node and the context down.
:func:`session` is both, for a node created by name. The node executables go
through :func:`tetrabot_ros.ros.lifecycle.run_node`, ``tetrabot record`` and
``replay``, the demo's probe and the fault injection's rogue publisher through these.
"""

import contextlib
import threading
import time

#: The choices of every node's ``executor`` parameter.
EXECUTORS = ('events', 'single')


class StopSignal:
    """Set by the first stop signal, with the wall time (ns) at which it came."""

    def __init__(self):
        self.event = threading.Event()
        self.time_ns = None
        self.on_trip = []  # called at each trip, e.g. to wake an executor

    def trip(self, *_):
        """Note the time of the first call, set the event, call ``on_trip``; a signal handler."""
        if self.time_ns is None:
            self.time_ns = time.time_ns()
        self.event.set()
        for callback in self.on_trip:
            callback()

    def is_set(self):
        """Whether a stop came."""
        return self.event.is_set()


@contextlib.contextmanager
def initialised(args=None, context=None):
    """
    Initialise rclpy (on ``context``, default the global one) without its signal handlers.

    Yields the context; it is shut down when the block ends. ``args``: the command
    line (``--ros-args`` and all) as for ``rclpy.init``.
    """
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(args=args, context=context, signal_handler_options=SignalHandlerOptions.NO)
    try:
        yield context if context is not None else rclpy.get_default_context()
    finally:
        rclpy.try_shutdown(context=context)


def executor_for(kind, context=None):
    """
    Return a new rclpy executor of ``kind`` (one of :data:`EXECUTORS`) on ``context``.

    ``events``: rclpy's EventsExecutor (its C++ event queue; no wait set rebuilt per
    callback); ``single``: SingleThreadedExecutor. Another kind raises ConfigError.
    """
    from rclpy.executors import SingleThreadedExecutor

    if kind not in EXECUTORS:
        from .parameters import ConfigError
        raise ConfigError(f'executor must be {" or ".join(EXECUTORS)}, not {kind!r}')
    if kind == 'events':
        from rclpy.experimental.events_executor import EventsExecutor
        return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)


def _node_executor(node, context):
    """Return the executor the node's ``executor`` parameter names (``single`` without one)."""
    kind = node.get_parameter('executor').value if node.has_parameter('executor') else 'single'
    return executor_for(kind, context)


@contextlib.contextmanager
def spinning(make_node, context=None, make_executor=None):
    """
    Yield (node, executor): ``make_node()`` added to an executor on ``context``.

    ``make_executor()`` gives the executor; default: the node's own ``make_executor``
    method, else :func:`executor_for` its ``executor`` parameter (every node of ours has
    it; SingleThreadedExecutor for a plain node without one, as :func:`session` makes).
    When the block ends the node's ``on_shutdown()`` runs first, while the context is
    up, then executor and node go.
    """
    node = make_node()
    executor = None
    try:
        if make_executor is None:
            make_executor = getattr(node, 'make_executor',
                                    lambda: _node_executor(node, context))
        executor = make_executor()
        executor.add_node(node)
        yield node, executor
    finally:
        on_shutdown = getattr(node, 'on_shutdown', None)
        if on_shutdown is not None:
            on_shutdown()
        if executor is not None:
            executor.shutdown()
        node.destroy_node()


@contextlib.contextmanager
def session(name, args=None, namespace=None, own_context=False, sim_time=False):
    """
    Yield (node, executor) for a plain node ``name``: :func:`initialised` + :func:`spinning`.

    ``own_context``: a context of the block's own, so a process can run this next
    to other rclpy users (the demo's probe); ``sim_time``: the node's clock follows
    ``/clock`` (``use_sim_time``).
    """
    import rclpy
    from rclpy.parameter import Parameter

    context = rclpy.Context() if own_context else None
    overrides = [Parameter('use_sim_time', value=True)] if sim_time else []
    with initialised(args, context) as ctx:
        def make_node():
            return rclpy.create_node(name, namespace=namespace, context=ctx,
                                     parameter_overrides=overrides)
        with spinning(make_node, ctx) as (node, executor):
            yield node, executor
