"""
The gait generator without rclpy: command sources, freshness, e-stop, remaps, stepping.

:class:`Generator` is the whole behaviour of the ``gait_generator`` node; the node
(tetrabot_ros/ros/gait_generator.py) and ``tetrabot offline`` (tetrabot_ros/tools/offline.py)
are thin drivers of it. A driver hands it inputs with their times (commands, cmd_vel,
IMU samples, remap and self-correction requests), calls :meth:`Generator.step` at the
times of its clock and publishes what the step returns. Times ``t`` are in seconds on
any one clock (the node's ROS clock); the gait phase comes from ``t`` (eq 12, in
tetrabot_ros.model.gait), so jitter in the step times does not drift it.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
import enum
from typing import Any, Callable, Mapping, NamedTuple, Optional, Sequence, TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from .commands import command_from_sigmas, CommandSelector, Manoeuvre, TeleopCommand
from .imu import UpTracker
from .mapper import sigma_from_twist
from .orientation import next_orientation, orientation_keeping_front, up_in_gait_frame
from .self_correction import SelfCorrection
from .tumble import Tumble
from ..interfaces import MODES, orientation_json, STATE_NAMES
from ..model.gait import Gait, GaitOutput, Mode
from ..model.heading import HeadingHold
from ..model.kinematics import FloatArray, Orientation, orientation_for
from ..model.pressure import PA_PER_BAR
from ..model.topology import ROLES

if TYPE_CHECKING:
    from ..model.params import ModelParams


@dataclass(frozen=True)
class GeneratorConfig:
    """
    The generator's settings: the node's parameters besides the model's.

    Names, defaults, units and meanings are the node's parameter table
    (``GAIT_GENERATOR`` in tetrabot_ros/ros/parameters.py, the README's table).
    """

    rate_hz: float
    command_timeout: float
    top_limb: int
    front_limb: int
    auto_orientation: bool
    imu_hysteresis: float
    imu_hold: float
    imu_filter_time: float
    imu_timeout: float
    self_correct_rho: float
    self_correct_duration: float
    self_correct_timeout: float
    self_correct_tolerance: float
    self_correct_direction: str
    self_correct_method: str
    self_correct_top_limb: int
    self_correct_attempts: int
    tumble_timeout: float
    cmd_vel_stamped: bool
    cmd_vel_max_linear: float
    cmd_vel_max_angular: float

    @classmethod
    def from_parameters(cls, values: Mapping[str, Any]) -> GeneratorConfig:
        """Return the configuration of parameter ``values`` (other names ignored; all needed)."""
        return cls(**{k: v for k, v in values.items() if k in GENERATOR_FIELDS})

    def problem(self) -> str:
        """Return what is wrong with this combination of values, or ''."""
        if self.top_limb == self.front_limb:
            return f'front_limb must differ from top_limb (both {self.top_limb})'
        if self.self_correct_direction not in ('left', 'right'):
            return ('self_correct_direction must be left or right, got '
                    f'{self.self_correct_direction!r}')
        if self.self_correct_method not in SELF_CORRECT_METHODS:
            return (f'self_correct_method must be one of {", ".join(SELF_CORRECT_METHODS)}, '
                    f'got {self.self_correct_method!r}')
        return ''


#: How ``self_correct`` rights the robot: a tumble onto the chosen top limb
#: (core/tumble.py), or the paper's turn in place (Sec. V-F, core/self_correction.py).
SELF_CORRECT_METHODS = ('tumble', 'turn')

#: The generator's parameter names (the fields of :class:`GeneratorConfig`).
GENERATOR_FIELDS = tuple(f.name for f in fields(GeneratorConfig))


class Offer(enum.Enum):
    """What became of an offered command, and when the driver should step."""

    REFUSED = 'refused'        # an e-stop of another source is latched
    ACCEPTED = 'accepted'      # the same gait command as before: the timer steps it
    STEP_NOW = 'step_now'      # a changed command: step now and restart the period
    STEP_SOON = 'step_soon'    # changed, but the last step was under min_gap ago


class GeneratorOutput(NamedTuple):
    """What one step publishes."""

    t: float                    # the step time [s] (the header stamps)
    pressures_pa: FloatArray    # (12,) pressure/command [Pa], physical order
    limb_positions: FloatArray  # (8,) limb_states positions, LIMB_STATE_NAMES order
    state: FloatArray           # gait/state values, STATE_NAMES order
    orientation: Optional[str]  # orientation JSON when the active one changed, else None
    gait: GaitOutput            # the gait's own output of the step


#: Where the roles' radii go among the ``gait/state`` values (STATE_NAMES order).
_RHO = slice(6, 6 + len(ROLES))


def limb_positions(out: GaitOutput, into: Optional[FloatArray] = None) -> FloatArray:
    """
    Return the ``limb_states`` positions of a GaitOutput, in LIMB_STATE_NAMES order.

    ``into``: an array of 8 float64 to write them in (a message's storage), else a new one.
    """
    positions = np.empty(2 * len(out.theta)) if into is None else into
    positions[0::2] = out.theta
    positions[1::2] = out.phi
    return positions


def state_values(out: GaitOutput, gait: Gait, requested: Orientation, self_correcting: bool,
                 estop: bool, command_stamp: float,
                 into: Optional[FloatArray] = None) -> FloatArray:
    """
    Return the ``gait/state`` values of one step, in STATE_NAMES order.

    ``out`` is the step's GaitOutput, ``gait`` the Gait, ``requested`` the requested
    Orientation, ``estop`` whether an e-stop is latched, ``command_stamp`` [s] the
    header stamp of the command followed (0 if none). ``into``: an array of
    len(STATE_NAMES) float64 to write them in, else a new one.
    """
    values = np.empty(len(STATE_NAMES)) if into is None else into
    values[:_RHO.start] = (MODES.index(out.mode), gait.orientation.index, requested.index,
                           gait.remapping, self_correcting, estop)
    values[_RHO] = out.rho
    values[_RHO.stop:] = (out.saturated, out.limited, command_stamp)
    return values


def _ignore(text: str) -> None:
    """Drop a notice."""


class Generator:
    """
    The gait, its command sources, the IMU, the self-correction and the remaps.

    * Commands come from ``'joy'`` (``gait/command``) and ``'cmd_vel'``; the newest fresh
      one is followed, an e-stop latches (:class:`~.commands.CommandSelector`).
    * Remaps: :meth:`request` an orientation (the node's top_limb/front_limb parameters,
      the ``remap_next`` service with :meth:`next_orientation`, the IMU's choice with
      ``auto_orientation``); the gait ramps to neutral and switches.
    * :meth:`self_correct` starts the Sec. V-F turn; :meth:`step` steps the gait.

    ``info`` receives notices for the log (self-correction ended, remaps, IMU).
    """

    def __init__(self, model: ModelParams, config: GeneratorConfig,
                 info: Callable[[str], None] = _ignore) -> None:
        """Start at rest in the configured orientation; ValueError if ``config`` is unusable."""
        problem = config.problem()
        if problem:
            raise ValueError(problem)
        self.model = model
        self.config = config
        self.info = info
        self.requested: Orientation = orientation_for(config.top_limb, config.front_limb)
        self.gait = Gait(model, self.requested)
        self.selector = CommandSelector(config.command_timeout)
        self.tracker = UpTracker()
        self.hold = HeadingHold(model)
        self.correction = SelfCorrection(0.0, 0.0, 0.0, 0.1)
        self.tumbler = Tumble(self.gait, remap=self.request)
        #: (what, result, ok) of each ended self-correction or tumble, for the driver to
        #: report (the node: /diagnostics) and clear
        self.outcomes: list[tuple[str, str, bool]] = []
        self.published: Optional[Orientation] = None
        self.t_last_step: Optional[float] = None
        self._stamps: dict[str, float] = {}
        self._apply()

    # --- configuration ------------------------------------------------------------------
    @property
    def period(self) -> float:
        """Return the step period of the driver's timer [s]."""
        return 1.0 / self.config.rate_hz

    @property
    def min_gap(self) -> float:
        """Return the shortest time [s] between a step and a changed command's step."""
        return 0.1 * self.period

    @property
    def estop_source(self) -> Optional[str]:
        """Return the source whose e-stop is latched, or None."""
        return self.selector.estop_source

    def configure(self, changes: Mapping[str, Any]) -> None:
        """Apply changed settings; a new top or front limb requests its orientation."""
        known = {k: v for k, v in changes.items() if k in GENERATOR_FIELDS}
        config = replace(self.config, **known)
        problem = config.problem()
        if problem:
            raise ValueError(problem)
        self.config = config
        self._apply()
        if 'top_limb' in known or 'front_limb' in known:
            self.request(orientation_for(config.top_limb, config.front_limb))

    def _apply(self) -> None:
        """Copy the settings into the parts."""
        cfg = self.config
        self.selector.command_timeout = cfg.command_timeout
        self.tracker.hysteresis = cfg.imu_hysteresis
        self.tracker.hold = cfg.imu_hold
        self.tracker.filter_time = cfg.imu_filter_time
        c = self.correction
        c.rho = cfg.self_correct_rho
        c.duration = cfg.self_correct_duration
        c.timeout = cfg.self_correct_timeout
        c.tolerance = cfg.self_correct_tolerance
        c.default_turn = Mode.TURN_LEFT if cfg.self_correct_direction == 'left' else \
            Mode.TURN_RIGHT
        self.tumbler.timeout = cfg.tumble_timeout
        self.tumbler.tolerance = cfg.self_correct_tolerance

    # --- remaps -------------------------------------------------------------------------
    def request(self, orientation: Orientation) -> bool:
        """Remap to ``orientation`` unless it is the requested one; return whether it is new."""
        if orientation.index == self.requested.index:
            return False
        self.requested = orientation
        self.config = replace(self.config, top_limb=orientation.top_limb,
                              front_limb=orientation.front_limb)
        self.gait.set_orientation(orientation)
        self.info(f'remap to orientation {orientation.index} (top limb '
                  f'{orientation.top_limb}, front limb {orientation.front_limb})')
        return True

    def next_orientation(self) -> Orientation:
        """Return the orientation after the requested one (``remap_next``)."""
        return next_orientation(self.requested)

    def keeping_front(self, top_limb: int) -> Orientation:
        """Return the orientation with ``top_limb`` on top, keeping the front limb if it can."""
        return orientation_keeping_front(top_limb, self.requested.front_limb)

    # --- inputs -------------------------------------------------------------------------
    def offer(self, command: TeleopCommand, source: str, t: float,
              stamp: float = 0.0) -> Offer:
        """Take ``command`` from ``source`` at ``t`` (header ``stamp`` [s], 0 if none)."""
        previous = self.selector.fresh(t)
        manoeuvre = self.manoeuvre
        if not self.selector.offer(command, source, t):
            return Offer.REFUSED
        self._ended(manoeuvre)
        self._stamps[source] = stamp
        if previous is not None and previous[0].gait == command.gait:
            return Offer.ACCEPTED
        if self.t_last_step is None or t - self.t_last_step >= self.min_gap:
            return Offer.STEP_NOW
        return Offer.STEP_SOON

    def on_command(self, names: Sequence[str], values: Sequence[float], t: float,
                   stamp: float = 0.0) -> Offer:
        """Offer a ``gait/command`` message's values; raise MalformedInput if unusable."""
        command = TeleopCommand.from_values(names, values, self.model.rho_max)
        return self.offer(command, 'joy', t, stamp)

    def on_twist(self, linear_x: float, angular_z: float, t: float,
                 stamp: float = 0.0) -> Offer:
        """Offer a ``cmd_vel`` velocity; raise MalformedInput if unusable."""
        cfg = self.config
        sx, sy = sigma_from_twist(linear_x, angular_z, cfg.cmd_vel_max_linear,
                                  cfg.cmd_vel_max_angular, self.model.sigma_max)
        return self.offer(command_from_sigmas(sx, sy, self.model), 'cmd_vel', t, stamp)

    def on_imu(self, accel: Sequence[float], t: float, gyro: Optional[Sequence[float]] = None,
               stamp: float = 0.0) -> Optional[Orientation]:
        """
        Take an acceleration sample [m/s^2]; return an orientation to request, or None.

        With ``auto_orientation`` and no self-correction under way, a limb that stays
        nearest up (with hysteresis) asks for the orientation with it on top. ``gyro``
        [rad/s] feeds the heading hold (model/heading.py), integrated over the samples'
        header ``stamp`` [s] (0: ``t``), so late or bunched deliveries do not bend it.
        Raises MalformedInput for an unusable sample.
        """
        self.tracker.update(accel, t)
        if gyro is not None and self.hold.enabled:
            self.hold.update(gyro, self.tracker.fresh_up(t, self.config.imu_timeout),
                             stamp or t)
        if not self.config.auto_orientation or self.manoeuvre is not None:
            return None
        top = self.tracker.switch_to(self.requested.top_limb, t)
        if top is None:
            return None
        self.info(f'IMU: limb {top} is up')
        return self.keeping_front(top)

    def up(self, t: float) -> Optional[npt.NDArray[np.float64]]:
        """Return the IMU's up in the active gait frame, or None without a fresh sample."""
        up = self.tracker.fresh_up(t, self.config.imu_timeout)
        return up_in_gait_frame(self.gait.orientation, up)

    @property
    def manoeuvre(self) -> Optional[Manoeuvre]:
        """Return the self-correction turn or the tumble under way, or None."""
        found = self.selector.correction
        return found if found is not None and found.active else None

    def _ended(self, manoeuvre: Optional[Manoeuvre]) -> None:
        """Say how ``manoeuvre`` (under way before) ended, if it has; remap after a tumble."""
        if manoeuvre is None or manoeuvre.active:
            return
        what = 'tumble' if manoeuvre is self.tumbler else 'self-correction'
        self.info(f'{what} ended: {manoeuvre.result}')
        self.outcomes.append((what, manoeuvre.result, not manoeuvre.result.startswith(
            ('failed', 'timed out', 'cancelled', 'replaced'))))
        if manoeuvre is self.tumbler and self.tumbler.landed is not None:
            self.request(self.tumbler.landed)

    def self_correct(self, t: float) -> tuple[bool, str]:
        """
        Start a self-correction at ``t``; return (success, message).

        ``self_correct_method`` tumble: tumble onto ``self_correct_top_limb``, up to
        ``self_correct_attempts`` tries (without a fresh IMU, which it needs, the timed
        turn instead); turn: the paper's turn in place (Sec. V-F).
        """
        cfg = self.config
        if cfg.self_correct_method == 'tumble' and \
                self.tracker.fresh_up(t, cfg.imu_timeout) is not None:
            started, message = self.tumble(t, cfg.self_correct_top_limb,
                                           cfg.self_correct_attempts)
            return started or 'already on top' in message, message
        # the turn (the method, or a tumble's fallback without an IMU: a timed turn)
        started, message = self.correction.start(t, self.up(t))
        if started:
            self.selector.correction = self.correction
        self.info(message)
        return started or message == 'already upright', message

    def tumble(self, t: float, target: int, attempts: int = 1) -> tuple[bool, str]:
        """Start a tumble at ``t`` that brings physical limb ``target`` up; (started, message)."""
        self.correction.cancel('replaced by a tumble')
        self.tumbler.cancel('replaced by another tumble')
        self.tumbler.attempts = attempts
        started, message = self.tumbler.start(
            t, self.tracker.fresh_up(t, self.config.imu_timeout), target)
        self.selector.correction = self.tumbler if started else None
        self.info(message)
        return started, message

    def tumble_role(self, t: float, role: str) -> tuple[bool, str]:
        """Start a tumble that brings the limb playing ``role`` (front, left, right) up."""
        if role not in ROLES[1:]:
            raise ValueError(f'role must be one of {", ".join(ROLES[1:])}, got {role!r}')
        return self.tumble(t, self.gait.orientation.limb_of_role[ROLES.index(role)])

    # --- output -------------------------------------------------------------------------
    def orientation_message(self) -> str:
        """Return the active orientation's JSON for the ``orientation`` topic (now published)."""
        o = self.gait.orientation
        if self.published is not None:
            self.info(f'orientation {o.index} active: limbs by role '
                      f'{dict(zip(ROLES, o.limb_of_role))}')
        self.published = o
        return orientation_json(o)

    def step(self, t: float,
             into: Optional[tuple[FloatArray, FloatArray, FloatArray]] = None
             ) -> GeneratorOutput:
        """
        Step the gait at ``t`` toward the selected command; return what to publish.

        ``into``: (pressures, limb positions, state) float64 arrays that the output's
        values are written in (the node's message storage), else new ones.
        """
        pressures, limbs, state = (None, None, None) if into is None else into
        manoeuvre = self.manoeuvre
        up = self.up(t)
        command, source = self.selector.select(t, up)
        self._ended(manoeuvre)
        out = self.gait.step(t, self.hold.apply(command.gait, up))
        self.t_last_step = t
        state = state_values(out, self.gait, self.requested, self.manoeuvre is not None,
                             self.selector.estop_source is not None,
                             self._stamps.get(source, 0.0), state)
        orientation = None if self.gait.orientation is self.published else \
            self.orientation_message()
        return GeneratorOutput(t, np.multiply(out.pressures, PA_PER_BAR, out=pressures),
                               limb_positions(out, limbs), state, orientation, out)
