"""
Heading hold for straight crawls: the gyro's yaw, a ferry angle from the side slope.

A crawl on a floor that falls to one side slides down it: the twin's study shows the
sideways drift growing with the side slope, not with the robot's yaw. An operator
corrects that by aiming a little uphill; :class:`HeadingHold` does it for the straight
commands (forward or backward, rho3 = rho4 > 0), with the lever the operator's own
curves use, the two sides' crawl radii made unequal (:func:`~.gait.targets`):

- the yaw psi is the gyro's rate about up, integrated: psi' = omega . u, u the unit up
  (both in the robot's frame, as the IMU gives them);
- when a straight command starts (a change of its radius keeps it), the reference
  psi_ref = psi + k_f u_y is latched, u_y the side component of up in the gait frame
  (the sine of the side slope, + when the floor falls to the right) and k_f the ferry
  gain of the direction (``heading_ferry``, ``heading_ferry_backward``);
- while it lasts, e = wrap(psi - psi_ref) and d = k_h e (forward) or -k_h e (backward),
  k_h the hold gain (``heading_hold_gain``, ``heading_hold_gain_backward``), ``|d|`` at
  most ``heading_max_steer``: the left limb's radius becomes (1 + d) rho and the
  right's (1 - d) rho (d > 0 steers right going forward); where that takes one above
  rho_max, both are lowered by the excess, so the difference 2 d rho stays.

Gains of 0 turn it off. Without a yaw (no gyro yet, or a gap in it longer than
:data:`MAX_GAP_S`) the command passes unchanged; when the yaw comes back under the same
command, the heading it then has is held, without the ferry again (the ferry of a
start is never added twice). A stale up vector does not drop a latched reference.
"""

from __future__ import annotations

import math
from typing import Optional, Sequence, TYPE_CHECKING, Union

import numpy as np
import numpy.typing as npt

from .gait import GaitCommand, Mode
from .kinematics import wrap_angle

if TYPE_CHECKING:
    from .params import ModelParams

#: A vector of three floats, as the IMU or the up tracker gives it.
Vector3 = Union[Sequence[float], npt.NDArray[np.float64]]

#: A gap between gyro samples longer than this [s] loses the integrated yaw.
MAX_GAP_S = 0.5


class HeadingHold:
    """The yaw integrator and the steer of a straight crawl (see the module)."""

    def __init__(self, params: ModelParams) -> None:
        """Take the gains from ``params`` (the ``heading_*`` parameters)."""
        self.params = params
        self.psi: Optional[float] = None   # integrated yaw [rad]; None: lost or not yet
        self.psi_ref: Optional[float] = None
        self.steer = 0.0                   # the last d
        self._t: Optional[float] = None
        self._latched: Optional[Mode] = None   # the straight mode psi_ref is of

    @property
    def enabled(self) -> bool:
        """Whether either direction's hold gain is non-zero."""
        p = self.params
        return p.heading_hold_gain > 0.0 or p.heading_hold_gain_backward > 0.0

    def update(self, gyro: Vector3, up: Optional[Vector3], t: float) -> None:
        """Integrate one gyro sample [rad/s] about ``up`` (unit, same frame) at ``t`` [s]."""
        w = np.asarray(gyro, dtype=float)
        if up is None or w.shape != (3,) or not np.isfinite(w).all():
            self._lose()
            return
        if self._t is None or not 0.0 <= t - self._t <= MAX_GAP_S:
            self._lose()
            self.psi = 0.0
        else:
            assert self.psi is not None
            self.psi += (t - self._t) * float(w @ np.asarray(up, dtype=float))
        self._t = t

    def _lose(self) -> None:
        """Forget the yaw and the reference; the command in hand stays latched."""
        self.psi = self.psi_ref = self._t = None

    def apply(self, command: GaitCommand, up_gait: Optional[Vector3]) -> GaitCommand:
        """Return ``command`` with its steer (``up_gait``: unit up in the gait frame)."""
        self.steer = 0.0
        straight = (command.mode in (Mode.FORWARD, Mode.BACKWARD) and command.rho_left > 0.0
                    and math.isclose(command.rho_left, command.rho_right, abs_tol=1e-12))
        forward = command.mode == Mode.FORWARD
        p = self.params
        gain = p.heading_hold_gain if forward else p.heading_hold_gain_backward
        if not straight or gain <= 0.0:
            self._latched = self.psi_ref = None
            return command
        new = self._latched != command.mode
        if self.psi is None or (new and up_gait is None):
            return command                    # no yaw, or no up to latch with: unsteered
        if new:                               # a new straight command: aim uphill
            assert up_gait is not None
            ferry = p.heading_ferry if forward else p.heading_ferry_backward
            self.psi_ref = self.psi + ferry * float(up_gait[1])
            self._latched = command.mode
        elif self.psi_ref is None:            # the yaw was lost under it: hold the heading now
            self.psi_ref = self.psi
        error = float(wrap_angle(self.psi - self.psi_ref))
        d = gain * error if forward else -gain * error
        d = max(-p.heading_max_steer, min(p.heading_max_steer, d))
        self.steer = d
        rho = command.rho_left
        left, right = rho * (1.0 + d), rho * (1.0 - d)
        over = max(left, right) - max(p.rho_max, rho)   # at rho_max: both lower, 2 d rho kept
        if over > 0.0:
            left, right = max(left - over, 0.0), max(right - over, 0.0)
        return GaitCommand(command.mode, left, right)
