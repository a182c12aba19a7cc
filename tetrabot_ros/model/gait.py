"""
Gaits: one circular trajectory form for every gait, smooth transitions, CoG shift.

Each role j's tip follows, in its limb base frame, eq (12) with a direction of rotation
(:func:`circular_trajectory`; README, "Where we differ from the paper")::

    x_j = -s_j rho_j cos(spin_j 2 pi t / tau + beta_j)
    y_j =      rho_j sin(spin_j 2 pi t / tau + beta_j)

with ``s`` the direction of rotation, ``beta`` the phase offset and ``spin`` 1 for
a moving limb, 0 for the body limb's static CoG lean. The tip target goes through
the IK (eq 8), muscle lengths (eq 1) and the pressure map (Sec. III-A) to 12 pressures.

Transitions: each role's radius rho slews at ``rho_rate``; a role whose pattern
(s, beta, spin) must change first brings rho to 0 (a straight limb, every muscle at
the pre-pressure), switches there and grows again; a remap to another orientation
does the same for all roles. So commanded pressures stay continuous; a final limit
of ``max_step_bar`` per tick per muscle guarantees it and counts any intervention.

The tumble (``Mode.TUMBLE``, :func:`tumble_targets`) is a static pose of the roles that
tips the robot over the edge of the left and right limbs; it runs closed on the IMU in
tetrabot_ros.core.tumble, never from the teleop command.

Profiles (``gait_profile``): ``paper`` is the above, eq (12) with one tau. ``shaped``
keeps the modes, radii and transitions and opens the gait's design space
(:func:`shaped_path`, :func:`shaped_targets`): a period per mode, the phase a role
starts at (its phase restarts while it rests, so a command starts at the same point of
the path whenever it comes), the right limb's and the turning limbs' phase offsets
beta, a closed path in the limb frame (x toward the floor: stance down, swing lifted;
y the stroke) with a duty warp, the CoG lean per direction, common-mode pressure
(stiffness) per phase, the front limb steering while turning on the move, and
feed-forward of the regulator lag. Every shaped term scales
with rho, so at rho = 0 the pose is the straight limb whatever the phase, and the
transitions stay continuous as in ``paper``.
"""

from __future__ import annotations

from dataclasses import dataclass
import enum
import math
from typing import cast, Dict, List, NamedTuple, Optional, Sequence, Tuple, TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from .kinematics import (bending_direction, FloatArray, lengths_from_config, Orientation,
                         orientations, phi_from_radius, wrap_angle)
from .pressure import PressureMap

if TYPE_CHECKING:
    from .params import ModelParams

#: A gait pattern. ``paper``: (s, beta, spin): direction of rotation, phase offset [rad],
#: 1 or 0. ``shaped``: (m, d, beta, spin, period): stroke sign, time direction, phase [rad],
#: 1 or 0, period [s] (:func:`shaped_targets`).
Pattern = Tuple[float, ...]


class Mode(enum.Enum):
    """Gait modes."""

    STOP = 'stop'
    FORWARD = 'forward'
    BACKWARD = 'backward'
    TURN_LEFT = 'turn_left'
    TURN_RIGHT = 'turn_right'
    TUMBLE = 'tumble'


@dataclass(frozen=True)
class GaitCommand:
    """
    What the joystick asks for: a mode and the left/right crawl radii rho3, rho4 [m].

    In-place turns use the mean of the two radii on the front, left and right limbs.
    """

    mode: Mode = Mode.STOP
    rho_left: float = 0.0
    rho_right: float = 0.0

    def __post_init__(self) -> None:
        """Check that the radii are finite and non-negative."""
        for name in ('rho_left', 'rho_right'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f'GaitCommand.{name} must be finite and >= 0, got {v!r}')


#: (s, beta, spin) of each pattern; see the module docstring. Limbs 3 and 4 are
#: mirror images (about the XZ plane), so they turn in opposite senses about their
#: own +Z (the paper's text, Sec. IV-B: limb 3 anti-clockwise, limb 4 clockwise to go
#: forward) and touch the ground together with both tips sweeping backward. With
#: s = +1 on both their strokes would cancel along X (README, "Where we differ from
#: the paper"; test_gait.py::test_crawl_strokes_push_the_robot).
FORWARD_LEFT: Pattern = (-1.0, 0.0, 1.0)
FORWARD_RIGHT: Pattern = (1.0, math.pi, 1.0)
BACKWARD_LEFT: Pattern = (1.0, math.pi, 1.0)
BACKWARD_RIGHT: Pattern = (-1.0, 0.0, 1.0)
TURN_LEFT: Pattern = (1.0, math.pi, 1.0)     # Sec. IV-C: x = rho cos(wt), y = rho sin(wt + pi)
TURN_RIGHT: Pattern = (-1.0, math.pi, 1.0)   # x flipped
LEAN_FORWARD: Pattern = (1.0, math.pi, 0.0)  # x = +rho: body tip toward +X
LEAN_BACKWARD: Pattern = (1.0, 0.0, 0.0)     # x = -rho

#: A role's target: its radius rho [m] and pattern (None: at rest in any pattern).
Target = Tuple[float, Optional[Pattern]]


def circular_trajectory(rho: npt.ArrayLike, t: float, period: float, s: npt.ArrayLike = 1.0,
                        beta: npt.ArrayLike = 0.0,
                        spin: npt.ArrayLike = 1.0) -> Tuple[FloatArray, FloatArray]:
    """
    Return the tip target (x, y) [m] on the circular limb trajectory at time ``t``, eq (12).

    x = -s rho cos(spin 2 pi t / tau + beta), y = rho sin(spin 2 pi t / tau + beta),
    ``period`` = tau in the unit of ``t``. The paper's eq (12) is ``s = 1``, ``spin = 1``;
    ``s = -1`` turns the other way about the limb's +Z (its "-rho changed to +rho") and
    ``spin = 0`` holds the tip still at phase ``beta`` (the CoG lean, Sec. IV-D).
    Broadcasts over arrays of ``rho``, ``s``, ``beta`` and ``spin``.
    """
    angle = np.multiply(spin, 2.0 * math.pi / period * t) + beta
    x: FloatArray = np.multiply(np.negative(s), rho) * np.cos(angle)
    y: FloatArray = np.multiply(rho, np.sin(angle))
    return x, y


def duty_warp(duty: float) -> float:
    """
    Return the warp a of u = psi + a sin(psi) that spends ``duty`` of a period in stance.

    Stance is the half ``|u| < pi/2`` of the path; u = pi/2 at psi = duty pi, so
    a = (pi/2 - duty pi) / sin(duty pi) (0 at duty 0.5; ``|a| < 1`` keeps u monotonic).
    """
    return (0.5 * math.pi - duty * math.pi) / math.sin(duty * math.pi)


def shaped_path(rho: npt.ArrayLike, psi: npt.ArrayLike, press: float = 0.0, lift: float = 1.0,
                stroke: float = 1.0, warp: float = 0.0) -> Tuple[FloatArray, FloatArray]:
    """
    Return the tip target (x, y) [m] of the shaped profile at phase ``psi`` [rad].

    u = psi + warp sin(psi), x = rho (press + lift cos u), y = rho stroke sin u: with
    press 0, lift 1, stroke 1 and warp 0 the circle of eq (12) (x = rho cos psi, y = rho
    sin psi). In a ground limb's frame x points toward the floor (stance at u = 0) and y
    is the stroke. Symmetric in y under psi -> -psi, so a mirror image is the path run
    backward.
    """
    u = np.add(psi, np.multiply(warp, np.sin(psi)))
    x: FloatArray = np.multiply(rho, np.add(press, np.multiply(lift, np.cos(u))))
    y: FloatArray = np.multiply(np.multiply(rho, stroke), np.sin(u))
    return x, y


def shaped_targets(command: GaitCommand,
                   params: ModelParams) -> Tuple[Target, Target, Target, Target]:
    """
    Return each role's (rho, pattern) of the ``shaped`` profile; the modes as :func:`targets`.

    A pattern (m, d, beta, spin, period) puts role j's tip at x = rho X(psi), y = m rho
    Y(psi) of :func:`shaped_path`, psi = d (2 pi t' / period + beta), t' the time since it
    last rested (plus ``shaped_lead_s``). The right limb mirrors the left (m = -1);
    backward is forward with the stroke reversed (d = -1) and turn_right is turn_left
    mirrored, from the first tick: a mirror image runs the path backward from the mirrored
    start. The lean (spin 0) holds the body tip at (rho cos beta, rho sin beta). Turning
    while moving, the front limb steers on the turn's path (:func:`_steer`).
    """
    p = params
    rest: Target = (0.0, None)
    mode = command.mode
    rho3, rho4 = min(command.rho_left, p.rho_max), min(command.rho_right, p.rho_max)
    if mode in (Mode.FORWARD, Mode.BACKWARD):
        forward = mode is Mode.FORWARD
        d = 1.0 if forward else -1.0
        period = (p.shaped_tau_forward_ticks if forward else p.shaped_tau_backward_ticks) * p.tick
        lean_rho = p.shaped_lean_forward_rho if forward else p.shaped_lean_backward_rho
        lean = rest
        if lean_rho != 0.0 and max(rho3, rho4) > 0.0:
            toward_x = (lean_rho > 0.0) == forward
            lean = (abs(lean_rho), (1.0, 1.0, 0.0 if toward_x else math.pi, 0.0, 1.0))
        return (lean, _steer(rho4 - rho3, forward, p),
                (rho3, (1.0, d, p.shaped_beta, 1.0, period)),
                (rho4, (-1.0, d, p.shaped_beta + p.shaped_beta_right, 1.0, period)))
    if mode in (Mode.TURN_LEFT, Mode.TURN_RIGHT):
        rho = 0.5 * (rho3 + rho4)
        period = p.shaped_tau_turn_ticks * p.tick
        left = mode is Mode.TURN_LEFT
        d = -1.0 if left else 1.0
        beta, step = p.shaped_beta_turn, p.shaped_beta_turn_step
        # front, then the limb on the turn's side, then the other (mirrors of each other)
        inner, outer = (beta + step, beta + 2.0 * step)
        side = (inner, outer) if left else (outer, inner)
        return (rest, (rho, (1.0, d, beta, 1.0, period)), (rho, (1.0, d, side[0], 1.0, period)),
                (rho, (1.0, d, side[1], 1.0, period)))
    return (rest, rest, rest, rest)


def _steer(difference: float, forward: bool, p: ModelParams) -> Target:
    """
    Return the front role's target while crawling: the in-place turn's path, or rest.

    Turning while moving (``difference`` = rho4 - rho3 != 0) runs the front limb on the
    turn's path (:func:`shaped_targets`, d -1 left) at ``shaped_curve_steer`` times
    |difference| (at most rho_max), toward the slower limb's side going forward and the
    other way going backward, as a differential drive reversing.
    """
    rho = min(p.shaped_curve_steer * abs(difference), p.rho_max)
    if rho == 0.0:
        return (0.0, None)
    left = (difference > 0.0) == forward
    return (rho, (1.0, -1.0 if left else 1.0, p.shaped_beta_turn, 1.0,
                  p.shaped_tau_turn_ticks * p.tick))


def tumble_targets(params: ModelParams) -> Tuple[Target, Target, Target, Target]:
    """
    Return the roles' targets of the tumble: the front limb comes up, over the rear edge.

    The front limb bends its tip into the floor (x = +rho in its frame, lifting its side)
    and the two limbs of the rear edge bend their tips toward it (y = -rho left, +rho
    right, the crawl's forward stroke direction), which draws the support edge in under
    the centre of mass; the body limb rests. rho = ``tumble_rho``, static (spin 0), in
    either profile's pattern form. The robot rolls over the edge of the left and right
    limbs' tips, the front limb becomes the top limb and the top limb lands behind
    (docs/tumble.md; the closed loop around it is tetrabot_ros.core.tumble).
    """
    rho, half = params.tumble_rho, 0.5 * math.pi
    patterns: List[Pattern]
    if params.gait_profile == 'shaped':     # x = rho cos beta, y = rho sin beta
        patterns = [(1.0, 1.0, b, 0.0, 1.0) for b in (0.0, -half, half)]
    else:                                   # x = -s rho cos beta, y = rho sin beta
        patterns = [(1.0, b, 0.0) for b in (math.pi, -half, half)]
    front, left, right = patterns
    return ((0.0, None), (rho, front), (rho, left), (rho, right))


def targets(command: GaitCommand, params: ModelParams) -> Tuple[Target, Target, Target, Target]:
    """
    Return the target (rho, pattern) of each role (body, front, left, right).

    ``pattern`` None means the role rests (rho 0) in whatever pattern it has. The
    ``shaped`` profile's are :func:`shaped_targets`; the tumble's :func:`tumble_targets`
    (the command's radii do not matter).
    """
    if command.mode is Mode.TUMBLE:
        return tumble_targets(params)
    if params.gait_profile == 'shaped':
        return shaped_targets(command, params)
    rest: Target = (0.0, None)
    lean: Target
    mode, rho3, rho4 = command.mode, command.rho_left, command.rho_right
    rho3, rho4 = min(rho3, params.rho_max), min(rho4, params.rho_max)
    if mode in (Mode.FORWARD, Mode.BACKWARD):
        forward = mode is Mode.FORWARD
        lean = rest
        if max(rho3, rho4) > params.cog_shift_threshold and params.cog_shift_rho > 0.0:
            lean = (params.cog_shift_rho, LEAN_FORWARD if forward else LEAN_BACKWARD)
        return (lean, rest,
                (rho3, FORWARD_LEFT if forward else BACKWARD_LEFT),
                (rho4, FORWARD_RIGHT if forward else BACKWARD_RIGHT))
    if mode in (Mode.TURN_LEFT, Mode.TURN_RIGHT):
        rho = 0.5 * (rho3 + rho4)
        pattern = TURN_LEFT if mode is Mode.TURN_LEFT else TURN_RIGHT
        return (rest, (rho, pattern), (rho, pattern), (rho, pattern))
    return (rest, rest, rest, rest)


class GaitOutput(NamedTuple):
    """One tick of the gait, in physical limb order (limbs 1..4, muscles 1..3)."""

    pressures: FloatArray   # (12,) bar
    theta: FloatArray       # (4,) rad, each limb in its own base frame
    phi: FloatArray         # (4,) rad
    lengths: FloatArray     # (4, 3) m
    mode: Mode              # the mode whose patterns are engaged
    rho: FloatArray         # (4,) m, per role (body, front, left, right)
    saturated: int          # muscles cut off by the pressure limits this tick
    limited: int            # muscles held back by max_step_bar this tick


#: Gait._constants: s, beta, spin, psi (per role) and the role of each limb.
_Constants = Tuple[FloatArray, FloatArray, FloatArray, FloatArray, npt.NDArray[np.intp]]


class Gait:
    """
    The gait for one robot: :meth:`evaluate` is steady state, :meth:`step` transitions.

    ``params`` is a :class:`~tetrabot_ros.model.params.ModelParams`; time ``t`` is in seconds,
    the phase 2 pi t / (tau * tick) comes from it (so jitter does not drift the gait).
    """

    def __init__(self, params: ModelParams, orientation: Optional[Orientation] = None) -> None:
        """Start at rest, in ``orientation`` (default: the canonical one)."""
        self.params = params
        self.pressure_map = PressureMap(params)
        self.orientation = orientation or orientations()[0]
        self.command = GaitCommand()
        self.mode = Mode.STOP
        self.limited_total = 0
        self._pending: Optional[Orientation] = None
        self._rho = np.zeros(4)
        self._patterns: List[Optional[Pattern]] = [None] * 4
        self._phi_cache: Tuple[Optional[bytes], FloatArray] = (None, np.zeros(4))
        self._const_cache: Dict[Tuple[Tuple[Optional[Pattern], ...], int], _Constants] = {}
        self._last: Optional[FloatArray] = None
        self._t_last: Optional[float] = None
        self._t0 = np.zeros(4)   # shaped: each role's phase origin, its last tick at rest
        self._warp = duty_warp(params.shaped_duty)

    # --- commands ---------------------------------------------------------------
    def set_orientation(self, orientation: Orientation) -> None:
        """Remap to ``orientation``: :meth:`step` ramps through neutral, then switches."""
        self._pending = None if orientation == self.orientation else orientation

    @property
    def remapping(self) -> bool:
        """Whether a remap is under way (ramping to neutral)."""
        return self._pending is not None

    # --- evaluation ---------------------------------------------------------------
    def evaluate(self, command: GaitCommand, t: float,
                 orientation: Optional[Orientation] = None) -> GaitOutput:
        """Return the steady-state :class:`GaitOutput` of ``command`` at time ``t``."""
        goal = targets(command, self.params)
        rho = np.array([r for r, _ in goal])
        patterns = [p for _, p in goal]
        return self._pose(rho, patterns, t, orientation or self.orientation, command.mode,
                          limit=False)

    def step(self, t: float, command: Optional[GaitCommand] = None) -> GaitOutput:
        """Advance one tick toward ``command`` (default: the last one given) at time ``t``."""
        if command is not None:
            self.command = command
        goal = targets(self.command, self.params)
        # rho slews by rho_rate * dt, dt the time since the last step (one tick at first,
        # at most two ticks, so a stalled caller cannot make rho jump)
        dt = self.params.tick if self._t_last is None else t - self._t_last
        self._t_last = t
        drho = self.params.rho_rate * min(max(dt, 0.0), 2.0 * self.params.tick)
        engaged = True
        for j, (rho_goal, pattern) in enumerate(goal):
            switching = pattern is not None and pattern != self._patterns[j]
            if self._pending is not None or switching:
                rho_goal = 0.0
            engaged &= not switching
            self._rho[j] = _toward(self._rho[j], rho_goal, drho)
            if self._rho[j] == 0.0:
                self._t0[j] = t
                if pattern is not None and self._pending is None:
                    self._patterns[j] = pattern
        if self._pending is not None and not self._rho.any():
            self.orientation, self._pending = self._pending, None
        if engaged and self._pending is None:
            self.mode = self.command.mode
        return self._pose(self._rho, self._patterns, t, self.orientation, self.mode, limit=True,
                          t0=self._t0)

    # --- internals ------------------------------------------------------------------
    def _phi(self, rho: FloatArray) -> FloatArray:
        """Return phi for each role's radius (eq 8b), cached while rho does not change."""
        key, phi = self._phi_cache
        if key != rho.tobytes():
            phi = np.asarray(phi_from_radius(rho, self.params.limb_length))
            self._phi_cache = (rho.tobytes(), phi)
        return phi

    def _constants(self, patterns: Sequence[Optional[Pattern]],
                   orientation: Orientation) -> _Constants:
        """Return (s, beta, spin, psi, order) arrays, cached per patterns and orientation."""
        key = (tuple(patterns), orientation.index)
        cached = self._const_cache.get(key)
        if cached is None:
            s, beta, spin = np.array([pat or (1.0, 0.0, 0.0) for pat in patterns]).T
            order = np.asarray(orientation.role_of_limb, dtype=np.intp)
            cached = (s, beta, spin, np.asarray(orientation.psi)[order], order)
            self._const_cache[key] = cached
        return cached

    def _shaped(self, rho: FloatArray, patterns: Sequence[Optional[Pattern]], t: FloatArray,
                orientation: Orientation) -> Tuple[FloatArray, FloatArray, FloatArray,
                                                   FloatArray]:
        """Return theta, phi, lengths (physical order) and each limb's common mode, shaped."""
        p = self.params
        m, d, beta, spin, period = np.array([pat or (1.0, 1.0, 0.0, 0.0, 1.0)
                                             for pat in patterns]).T
        order = np.asarray(orientation.role_of_limb, dtype=np.intp)
        psi_role = d * (spin * (2.0 * math.pi / period) * t + beta)
        x, y = shaped_path(rho, psi_role, p.shaped_press, p.shaped_lift, p.shaped_stroke,
                           self._warp)
        # the lean (spin 0) is a plain direction, not a path
        x = np.where(spin > 0.0, x, rho * np.cos(beta))
        y = np.where(spin > 0.0, m * y, rho * np.sin(beta))
        radius = np.hypot(x, y)
        theta_role = np.where(radius > 0.0, bending_direction(x, y), 0.0)      # eq (8a)
        phi_role = np.asarray(phi_from_radius(radius, p.limb_length, clamp=True))  # eq (8b)
        u = psi_role + self._warp * np.sin(psi_role)
        common = np.where(spin > 0.0, rho / p.rho_max * (
            p.shaped_stiffness_bar + p.shaped_stiffness_stance_bar * np.cos(u)), 0.0)
        psi = np.asarray(orientation.psi)[order]
        theta = cast(FloatArray, wrap_angle(theta_role[order] - psi))
        phi = phi_role[order]
        return theta, phi, lengths_from_config(theta, phi, p.muscle_radius), common[order]

    def _pose(self, rho: FloatArray, patterns: Sequence[Optional[Pattern]], t: float,
              orientation: Orientation, mode: Mode, limit: bool,
              t0: Optional[FloatArray] = None) -> GaitOutput:
        """Return the output for radii ``rho`` in ``patterns`` at ``t`` (eqs 12, 8, 1)."""
        p = self.params
        if p.gait_profile == 'shaped':
            since = t + p.shaped_lead_s - (np.zeros(4) if t0 is None else t0)
            theta, phi, lengths, common = self._shaped(rho, patterns, since, orientation)
            pressures = self.pressure_map(lengths.reshape(12), common)
            saturated = self.pressure_map.last_saturated
            if p.shaped_lag_s > 0.0:   # P + T dP/dt, dP/dt over one tick along the path
                _, _, lengths_ahead, common_ahead = self._shaped(rho, patterns, since + p.tick,
                                                                 orientation)
                ahead = self.pressure_map(lengths_ahead.reshape(12), common_ahead)
                pressures = np.clip(pressures + p.shaped_lag_s / p.tick * (ahead - pressures),
                                    p.pressure_min_bar, p.pressure_max_bar)
            self.pressure_map.last_saturated = saturated
        else:
            s, beta, spin, psi, order = self._constants(patterns, orientation)
            x, y = circular_trajectory(rho, t, p.period, s, beta, spin)   # eq (12)
            theta_role = np.where(rho > 0.0, bending_direction(x, y), 0.0)  # eq (8a)
            phi_role = self._phi(rho)                                     # eq (8b)
            # role j's target is theta - psi_j for the physical limb playing it (Orientation)
            theta = cast(FloatArray, wrap_angle(theta_role[order] - psi))
            phi = phi_role[order]
            lengths = lengths_from_config(theta, phi, p.muscle_radius)  # eq (1)
            pressures = self.pressure_map(lengths.reshape(12))
        limited = 0
        if limit and self._last is not None:
            step = pressures - self._last
            over = np.abs(step) > p.max_step_bar
            limited = int(np.count_nonzero(over))
            if limited:
                pressures = self._last + np.minimum(np.maximum(step, -p.max_step_bar),
                                                    p.max_step_bar)
                self.limited_total += limited
        if limit:
            self._last = pressures
        return GaitOutput(pressures, theta, phi, lengths, mode, rho.copy(),
                          self.pressure_map.last_saturated, limited)


def _toward(value: float, goal: float, max_step: float) -> float:
    """Move ``value`` toward ``goal`` by at most ``max_step``."""
    if abs(goal - value) <= max_step:
        return goal
    return value + math.copysign(max_step, goal - value)
