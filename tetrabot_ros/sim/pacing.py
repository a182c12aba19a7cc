"""
How fast the twin steps against the wall clock, and what it gives up when it falls behind.

No rclpy, no MuJoCo: the twin node's step loop feeds :class:`CameraGovernor` its
simulated and wall times and the frames it rendered. On simulated time (the graph on
the twin's ``/clock``) a twin slower than its ``real_time_factor`` is still correct,
only slower; the stereo camera is what costs most (a pair of renders per frame), so
it goes first: while the measured factor stays below ``tolerance`` of the one asked
for, over windows of ``window_s`` of wall time in which frames were rendered, the
camera's rate is halved (not below ``min_fps``), once per window; each change is an
:class:`Lowered` the node logs once, with the numbers.
"""

from dataclasses import dataclass
import math
from typing import Optional


@dataclass(frozen=True)
class Lowered:
    """One lowering of the camera rate: from ``old_fps`` to ``new_fps`` at ``factor``."""

    old_fps: float
    new_fps: float
    factor: float     # simulated seconds per wall second over the window
    asked: float      # the real_time_factor asked for

    def __str__(self) -> str:
        """Return the log line's numbers."""
        return (f'the twin steps at {self.factor:.2f}x real time (asked {self.asked:g}x) '
                f'with the camera at {self.old_fps:g} fps: camera lowered to '
                f'{self.new_fps:g} fps of simulated time')


class RealTimeMeter:
    """Simulated seconds per wall second, from the first reading and over the last window."""

    def __init__(self) -> None:
        self.first: Optional[tuple[float, float]] = None
        self.last: Optional[tuple[float, float]] = None

    def update(self, sim_s: float, wall_s: float) -> None:
        """Take the loop's simulated and wall time [s]."""
        if self.first is None:
            self.first = (sim_s, wall_s)
        self.last = (sim_s, wall_s)

    def totals(self) -> tuple[float, float, float]:
        """Return (simulated s, wall s, their ratio; nan before two readings)."""
        if self.first is None or self.last is None:
            return 0.0, 0.0, math.nan
        sim, wall = self.last[0] - self.first[0], self.last[1] - self.first[1]
        return sim, wall, sim / wall if wall > 0 else math.nan


class CameraGovernor:
    """The camera's rate: halved while the twin steps slower than asked (see the module)."""

    def __init__(self, fps: float, asked: float, min_fps: float = 5.0,
                 tolerance: float = 0.9, window_s: float = 3.0) -> None:
        if not (fps >= 0 and asked > 0 and min_fps > 0 and 0 < tolerance <= 1 and window_s > 0):
            raise ValueError('need fps >= 0, asked > 0, min_fps > 0, 0 < tolerance <= 1, '
                             'window_s > 0')
        self.fps = fps
        self.asked = asked
        self.min_fps = min(min_fps, fps) if fps > 0 else min_fps
        self.tolerance = tolerance
        self.window_s = window_s
        self.lowered: list[Lowered] = []
        self._start: Optional[tuple[float, float]] = None
        self._frames = 0

    @property
    def period(self) -> Optional[float]:
        """Return the camera period [s of simulated time], None when off."""
        return 1.0 / self.fps if self.fps > 0 else None

    def update(self, sim_s: float, wall_s: float, frames: int = 0) -> Optional[Lowered]:
        """
        Take the loop's times and the frames rendered since the last call.

        Return the :class:`Lowered` when this call lowers the rate, else None.
        """
        self._frames += frames
        if self._start is None:
            self._start = (sim_s, wall_s)
            return None
        sim0, wall0 = self._start
        if wall_s - wall0 < self.window_s:
            return None
        factor = (sim_s - sim0) / (wall_s - wall0)
        rendered, self._frames, self._start = self._frames, 0, (sim_s, wall_s)
        if rendered == 0 or self.fps <= self.min_fps or factor >= self.tolerance * self.asked:
            return None
        change = Lowered(self.fps, max(self.min_fps, self.fps / 2.0), factor, self.asked)
        self.fps = change.new_fps
        self.lowered.append(change)
        return change
