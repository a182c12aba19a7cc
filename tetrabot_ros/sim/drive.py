"""
Drive the twin with the canonical gait, no ROS: the pressure path of the real robot.

:func:`run_gait` steps :class:`~tetrabot_ros.model.gait.Gait` at the control tick,
sends its 12 pressures into :class:`~tetrabot_ros.sim.twin.Twin` and records the hub
path; :func:`summary` reduces a run to the numbers ``tetrabot twin`` prints.
"""

from dataclasses import dataclass, field
import math
import time

import numpy as np

from ..model.gait import Gait, GaitCommand, Mode
from ..model.heading import HeadingHold


@dataclass
class Run:
    """A twin run: hub path, headings, uprightness and gait counts, one row per tick."""

    t: np.ndarray
    xy: np.ndarray          # (n, 2) m, in the start frame
    yaw: np.ndarray         # (n,) rad, unwrapped, from the start heading
    upright: np.ndarray     # (n,) cos(limb 1, up)
    saturated_ticks: int    # muscle-ticks the pressure map clipped
    limited_ticks: int      # muscle-ticks held back by max_step_bar
    wall_s: float           # wall time of the commanded part
    extra: dict = field(default_factory=dict)


def run_gait(twin, command, seconds, settle_s=1.0, gait=None, on_tick=None):
    """
    Return the :class:`Run` of ``command`` (a GaitCommand) for ``seconds`` in ``twin``.

    The robot first settles for ``settle_s`` at rest; the start frame is its pose then
    (origin at the hub, +X its heading). ``on_tick(twin, k)`` is called after each tick.
    With the ``heading_*`` gains set, the twin's IMU feeds the heading hold, as the gait
    generator's does (:mod:`~tetrabot_ros.model.heading`).
    """
    params = twin.params
    gait = gait or Gait(params)
    hold = HeadingHold(params)
    tick = params.tick
    rest = GaitCommand(Mode.STOP)
    k = 0

    def steered(command):
        if not hold.enabled:
            return command
        acc, gyro, _ = twin.imu()
        norm = float(np.linalg.norm(acc))
        up = acc / norm if norm > 0.0 else None
        hold.update(gyro, up, k * tick)
        return hold.apply(command, None if up is None else
                          np.asarray(gait.orientation.rotation) @ up)

    for _ in range(int(round(settle_s / tick))):
        twin.command(gait.step(k * tick, steered(rest)).pressures)
        twin.advance(tick)
        k += 1
    origin, _ = twin.pose()
    yaw0 = twin.yaw()
    c, s = math.cos(yaw0), math.sin(yaw0)
    n = int(round(seconds / tick))
    t, xy, yaw, up = (np.zeros(n + 1), np.zeros((n + 1, 2)), np.zeros(n + 1),
                      np.zeros(n + 1))
    up[0] = twin.upright()
    saturated = limited = 0
    wall = time.perf_counter()
    for i in range(1, n + 1):
        out = gait.step(k * tick, steered(command))
        saturated += out.saturated
        limited += out.limited
        twin.command(out.pressures)
        twin.advance(tick)
        k += 1
        d = twin.pose()[0] - origin
        t[i] = i * tick
        xy[i] = (c * d[0] + s * d[1], -s * d[0] + c * d[1])
        yaw[i] = yaw[i - 1] + _wrap(twin.yaw() - yaw0 - yaw[i - 1])
        up[i] = twin.upright()
        if on_tick is not None:
            on_tick(twin, i)
    return Run(t, xy, yaw, up, saturated, limited, time.perf_counter() - wall)


def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def summary(run):
    """Return the numbers of a run: net dx, dy, yaw (start frame), speed, upright, rtf."""
    dx, dy = (float(v) for v in run.xy[-1])
    seconds = float(run.t[-1])
    return {
        'dx_m': dx,
        'dy_m': dy,
        'yaw_rad': float(run.yaw[-1]),
        'speed_m_s': math.hypot(dx, dy) / seconds if seconds > 0 else 0.0,
        'upright': float(run.upright[-1]),
        'saturated_ticks': int(run.saturated_ticks),
        'limited_ticks': int(run.limited_ticks),
        'seconds': seconds,
        'rtf': seconds / run.wall_s if run.wall_s > 0 else math.inf,
    }
