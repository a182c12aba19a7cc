"""
The top limb from an IMU: :class:`UpTracker` filters "up" and adds hysteresis.

Times ``t`` are in seconds on any one clock (the node's ROS clock).
"""

from __future__ import annotations

import math
from typing import Optional, Sequence

import numpy as np
import numpy.typing as npt

from .commands import MalformedInput
from ..model.kinematics import top_limb_from_up


class UpTracker:
    """
    Filtered "up" from an accelerometer and the top limb it indicates, with hysteresis.

    The IMU is taken as mounted in the robot's physical frame (limb 1 along +Z); at rest
    its linear acceleration points up. ``filter_time`` [s] low-passes it; another limb
    replaces the current top limb only when its axis is nearer up by more than
    ``hysteresis`` (in cosine) for ``hold`` s without a break.
    """

    def __init__(self, hysteresis: float = 0.3, hold: float = 0.5,
                 filter_time: float = 0.2) -> None:
        """Set the hysteresis (cosine margin), the hold time [s] and the filter time [s]."""
        self.hysteresis = hysteresis
        self.hold = hold
        self.filter_time = filter_time
        self.up: Optional[npt.NDArray[np.float64]] = None
        self.t_last: Optional[float] = None
        self._candidate: Optional[int] = None
        self._since: Optional[float] = None

    def update(self, accel: Sequence[float], t: float) -> None:
        """Filter in one acceleration sample [m/s^2] at ``t``; raise MalformedInput if unusable."""
        a = np.asarray(accel, dtype=float)
        with np.errstate(over='ignore', invalid='ignore'):   # overflow: inf, refused below
            norm = float(np.linalg.norm(a))
        if a.shape != (3,) or not math.isfinite(norm) or norm == 0.0:
            raise MalformedInput(f'unusable acceleration {a.tolist()}')
        a = a / norm
        if self.up is None or self.t_last is None:
            self.up = a
        else:
            dt = max(t - self.t_last, 0.0)
            k = 1.0 if self.filter_time <= 0.0 else 1.0 - math.exp(-dt / self.filter_time)
            self.up = self.up + k * (a - self.up)
        self.t_last = t

    def fresh_up(self, t: float, timeout: float) -> Optional[npt.NDArray[np.float64]]:
        """Return the unit up vector if a sample arrived within ``timeout`` s, else None."""
        if self.up is None or self.t_last is None or t - self.t_last > timeout:
            return None
        norm = float(np.linalg.norm(self.up))
        return self.up / norm if norm > 0.0 else None

    def switch_to(self, current_top: int, t: float) -> Optional[int]:
        """Return the limb (1..4) to put on top at ``t``, or None to keep ``current_top``."""
        if self.up is None or not np.linalg.norm(self.up) > 0.0:
            return None
        best, cos = top_limb_from_up(self.up)
        if best == current_top or cos[best - 1] - cos[current_top - 1] <= self.hysteresis:
            self._candidate = self._since = None
            return None
        if best != self._candidate or self._since is None:
            self._candidate, self._since = best, t
        if t - self._since >= self.hold:
            self._candidate = self._since = None
            return int(best)
        return None
