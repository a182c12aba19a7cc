"""
Orientation self-correction (Sec. V-F): turn in place until the body limb is up.

Times ``t`` are in seconds on any one clock (the node's ROS clock).
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np
import numpy.typing as npt

from ..model.gait import GaitCommand, Mode


class SelfCorrection:
    """
    Orientation correction (Sec. V-F): turn in place until the body limb is up.

    ``up`` is the upward unit vector in the gait frame (the active orientation's
    rotation applied to the IMU's up), or None without a fresh IMU. The turn goes
    right when the robot lies toppled to its left (up has y < 0), left otherwise;
    it ends when up is within ``tolerance`` rad of the body limb (+Z) or after
    ``timeout`` s. Without an IMU it turns ``default_turn`` for ``duration`` s.
    """

    def __init__(self, rho: float, duration: float, timeout: float, tolerance: float,
                 default_turn: Mode = Mode.TURN_RIGHT) -> None:
        """Set the turn radius [m] and the time limits [s]."""
        self.rho = rho
        self.duration = duration
        self.timeout = timeout
        self.tolerance = tolerance
        self.default_turn = default_turn
        self.active = False
        self.turn: Optional[Mode] = None
        self.result = ''
        self._t_end = 0.0
        self._imu = False

    def upright(self, up: Optional[npt.NDArray[np.float64]]) -> bool:
        """Return whether ``up`` (gait frame) is within the tolerance of +Z."""
        return up is not None and bool(up[2] >= math.cos(self.tolerance))

    def start(self, t: float, up: Optional[npt.NDArray[np.float64]] = None) -> tuple[bool, str]:
        """Start (or restart) the turn at ``t``; return (started, message)."""
        if self.upright(up):
            self.active = False
            self.result = 'already upright'
            return False, self.result
        if up is not None:
            self._imu = True
            self.turn = Mode.TURN_RIGHT if up[1] < 0.0 else Mode.TURN_LEFT
            self._t_end = t + self.timeout
            how = f'until upright (tilt {math.degrees(_tilt(up)):.0f} deg), at most '
            how += f'{self.timeout:g} s'
        else:
            self._imu = False
            self.turn = self.default_turn
            self._t_end = t + self.duration
            how = f'for {self.duration:g} s (no IMU)'
        self.active = True
        self.result = ''
        return True, f'self-correction: {self.turn.value} {how}'

    def cancel(self, why: str = 'cancelled') -> None:
        """Stop the correction."""
        if self.active:
            self.active = False
            self.result = why

    def update(self, t: float,
               up: Optional[npt.NDArray[np.float64]] = None) -> Optional[GaitCommand]:
        """Return the GaitCommand of the turn at ``t``, or None once it has ended."""
        if not self.active:
            return None
        if self._imu and self.upright(up):
            self.active, self.result = False, 'upright'
        elif t >= self._t_end:
            self.active = False
            self.result = 'timed out' if self._imu else 'done'
        if not self.active or self.turn is None:
            return None
        return GaitCommand(self.turn, self.rho, self.rho)


def _tilt(up: npt.NDArray[np.float64]) -> float:
    """Return the angle [rad] between ``up`` and +Z."""
    return math.acos(max(-1.0, min(1.0, float(up[2]) / float(np.linalg.norm(up)))))
