"""
The demo's probe: a node that starts the joystick once the graph listens, shows progress.

It runs in a context of its own (:func:`tetrabot_ros.ros.session.session`), without
rclpy's signal handlers: SIGINT and the others are the demo's
(:class:`tetrabot_ros.tools.graph.processes.Children`). They are held while rclpy
runs and raised between two spins, before the check for a dead child: raised inside
rclpy (while it builds a message it took) a stop would come out as a RuntimeError,
and a child stopped by the same signal would read as one that died.
"""

import sys
import time

from .session import session

#: Wall seconds the twin's /clock may stand still during a run on simulated time.
CLOCK_STALL_S = 15.0


def watch(children, seconds, namespace, depth, start_joystick, sim_time=False):
    """
    Start the joystick once the graph listens, then show progress for ``seconds``.

    ``children``: the demo's :class:`~tetrabot_ros.tools.graph.processes.Children`;
    their ``procs`` are watched for an early death. ``sim_time``: ``seconds`` are
    seconds of the twin's ``/clock``.
    Return 1 if a process died; raise :class:`~tetrabot_ros.tools.graph.processes.Interrupted`
    if a stop signal came.
    """
    with children.holding():
        with session('demo_progress', namespace=namespace, own_context=True,
                     sim_time=sim_time) as (node, executor):
            status = progress(node, executor, children, seconds, namespace, depth,
                              start_joystick, sim_time)
    children.check()
    return status


def progress(node, executor, children, seconds, namespace, depth, start_joystick,
             sim_time=False):
    """
    Wait for the graph, start the joystick, show progress; return 1 if a process died.

    The joystick starts once the mapper subscribes ``joy``, the gait generator runs and
    the recorder records; its session plays from its first row once the mapper, the
    recorder and this probe receive ``joy``, and ``seconds`` count from then, on the
    node's clock with ``sim_time`` (the deadlines of the waits are wall time).
    """
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState, Joy, Range

    from ..model.gait import Mode

    seen = {'mode': None, 'orientation': None, 'depth': 0, 'joy': None}
    clock = node.get_clock()

    def now():
        return clock.now().nanoseconds * 1e-9 if sim_time else time.monotonic()

    def on_state(msg):
        values = dict(zip(msg.name, msg.position))
        seen['mode'] = list(Mode)[int(values.get('mode', 0))].value
        seen['orientation'] = int(values.get('orientation', 0))

    node.create_subscription(JointState, 'gait/state', on_state, 10)
    node.create_subscription(Joy, 'joy', lambda _: seen.__setitem__(
        'joy', seen['joy'] or now()), 10)
    node.create_subscription(Range, 'obstacle_range',
                             lambda _: seen.__setitem__('depth', seen['depth'] + 1),
                             qos_profile_sensor_data)
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline and not (   # mapper on joy, recorder on gait/state
            node.count_subscribers(f'/{namespace}/joy') >= 1 and seen['mode'] is not None
            and node.count_subscribers(f'/{namespace}/gait/state') >= 2):
        executor.spin_once(timeout_sec=0.1)
        children.check()
    start_joystick()
    # the session plays once its subscribers listen (daq_joystick start_after_subscribers,
    # this probe one of them): the demo's time counts from its first row
    deadline = time.monotonic() + 30.0
    while seen['joy'] is None and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.1)
        children.check()
        if any(p.poll() is not None for _, p in children.procs):
            break
    start = seen['joy'] or now()
    tty = sys.stdout.isatty()
    shown = -1.0
    status = 0
    last, moved = start, time.monotonic()
    while (elapsed := (t := now()) - start) < seconds:
        executor.spin_once(timeout_sec=0.1)
        children.check()
        dead = [name for name, p in children.procs if p.poll() is not None]
        if dead:
            print(f'\n{", ".join(dead)} stopped early; see its log', file=sys.stderr)
            status = 1
            break
        if t != last:
            last, moved = t, time.monotonic()
        elif time.monotonic() - moved > CLOCK_STALL_S:
            print(f"\nthe clock stood still for {CLOCK_STALL_S:g} s; see the twin's log",
                  file=sys.stderr)
            status = 1
            break
        if elapsed - shown < (0.25 if tty else 5.0):
            continue
        shown = elapsed
        done = int(30 * elapsed / seconds)
        line = (f'[{"#" * done}{"." * (30 - done)}] {elapsed:5.1f}/{seconds:.0f} s  '
                f'mode {seen["mode"] or "-":<10} orientation {seen["orientation"]}')
        if depth:
            line += f'  depth frames {seen["depth"]}'
        print('\r' + line if tty else line, end='' if tty else '\n', flush=True)
    if tty:
        print()
    return status
