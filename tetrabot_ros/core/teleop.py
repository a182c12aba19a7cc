"""
Teleop core: joystick and cmd_vel to gait commands, IMU orientation, self-correction.

Plain Python (no rclpy); the nodes ``joystick_mapper`` and ``gait_generator`` are thin
adapters around it. Times ``t`` are in seconds on any one clock (the node's ROS clock).

* :class:`TeleopCommand` is the gait command on ``gait/command`` (named values, see
  :data:`COMMAND_NAMES`), built from sigma with the model's joystick map (eqs 13-15).
* :class:`JoyMapper` turns Joy axes and buttons into commands and actions: axis
  indices and signs, a deadman (enable) button, e-stop latch, remap and self-correct
  buttons, and one stop when the joystick goes stale or the deadman is released.
* :class:`CommandSelector` picks what the gait follows: a self-correction turn, else
  the newest fresh command (joystick or cmd_vel), else stop.
* :class:`UpTracker` chooses the top limb from an IMU with filtering and hysteresis.
* :class:`SelfCorrection` is the paper's Sec. V-F orientation correction as a command.
"""

from dataclasses import dataclass, field
import json
import math

import numpy as np

from ..model.gait import GaitCommand, Mode
from ..model.joystick import command_from_sigma, sigma_from_axis
from ..model.kinematics import orientation_for, orientations, ROLES, top_limb_from_up

#: Modes in the order their index travels on ``gait/command`` and ``gait/state``.
MODES = tuple(Mode)

#: Named values of a ``gait/command`` message (sensor_msgs/JointState ``name``).
COMMAND_NAMES = ('mode', 'rho_left', 'rho_right', 'sigma_x', 'sigma_y', 'estop')

#: Named values of ``gait/state`` (see :func:`state_values`).
STATE_NAMES = ('mode', 'orientation', 'requested_orientation', 'remapping',
               'self_correcting', 'estop') + tuple('rho_' + r for r in ROLES) + (
               'saturated', 'limited', 'command_stamp')

#: Joint names of ``limb_states`` (see :func:`limb_positions`).
LIMB_STATE_NAMES = tuple(f'limb{k}_{q}' for k in (1, 2, 3, 4) for q in ('theta', 'phi'))

#: Meaning of every model parameter (config/tetrabot.yaml), for parameter descriptors.
MODEL_PARAM_DESCRIPTIONS = {
    'limb_length': 'L, effective limb length [m]',
    'muscle_radius': 'r, limb centre line to muscle anchor [m]',
    'gait_period_ticks': 'tau, gait period in control ticks',
    'tick': 'control tick [s]; the gait period is tau * tick',
    'rho_max': 'largest gait circle radius [m]',
    'sigma_max': 'joystick full deflection in sigma units [m]',
    'deadzone': 'D_dz, joystick deadzone in sigma units [m]',
    'rho_rate': "slew rate of each limb's gait radius [m/s]",
    'pressure_gain_bar_per_m': 'pressure map gain: P = gain * l + offset [bar/m]',
    'pressure_offset_bar': 'pre-pressure of a straight limb [bar]',
    'pressure_min_bar': 'lowest commanded pressure [bar]',
    'pressure_max_bar': 'highest commanded pressure [bar]',
    'max_step_bar': 'largest pressure change of any muscle per tick [bar]',
    'cog_shift_threshold': 'crawl radius above which the body limb leans forward [m]',
    'cog_shift_rho': 'how far the body limb leans toward the travel direction [m]',
}


class MalformedInput(ValueError):
    """An input message that cannot be used; the message says why."""


# --- the gait command ---------------------------------------------------------------
@dataclass(frozen=True)
class TeleopCommand:
    """A gait command with the sigma it came from and the e-stop flag."""

    gait: GaitCommand = field(default_factory=GaitCommand)
    sigma_x: float = 0.0
    sigma_y: float = 0.0
    estop: bool = False

    @property
    def mode(self):
        """Return the gait mode."""
        return self.gait.mode

    def values(self):
        """Return the values in :data:`COMMAND_NAMES` order (mode as its index in MODES)."""
        g = self.gait
        return [float(MODES.index(g.mode)), g.rho_left, g.rho_right,
                float(self.sigma_x), float(self.sigma_y), 1.0 if self.estop else 0.0]

    @classmethod
    def from_values(cls, names, values, rho_max=math.inf):
        """
        Return the command of named values; raise MalformedInput if they do not fit.

        Every name of :data:`COMMAND_NAMES` except ``sigma_x``, ``sigma_y`` and ``estop``
        (default 0) is required; unknown names are refused, and so are radii that are
        negative or above ``rho_max`` [m] (the model's cap, within the IK's reach).
        """
        names, values = list(names), list(values)
        if len(names) != len(values):
            raise MalformedInput(f'{len(names)} names but {len(values)} values')
        unknown = sorted(set(names) - set(COMMAND_NAMES))
        if unknown:
            raise MalformedInput(f'unknown name(s) {unknown}; expected {list(COMMAND_NAMES)}')
        if len(set(names)) != len(names):
            raise MalformedInput('repeated names')
        got = dict(zip(names, (float(v) for v in values)))
        missing = [n for n in COMMAND_NAMES[:3] if n not in got]
        if missing:
            raise MalformedInput(f'missing {missing}')
        bad = [n for n, v in got.items() if not math.isfinite(v)]
        if bad:
            raise MalformedInput(f'non-finite {bad}')
        index = got['mode']
        if index != int(index) or not 0 <= index < len(MODES):
            raise MalformedInput(f'mode must be an index 0..{len(MODES) - 1}, got {index}')
        try:
            gait = GaitCommand(MODES[int(index)], got['rho_left'], got['rho_right'])
        except ValueError as err:
            raise MalformedInput(str(err)) from err
        far = [f'{n} {got[n]:g} m' for n in ('rho_left', 'rho_right') if got[n] > rho_max]
        if far:
            raise MalformedInput(f'{", ".join(far)} beyond rho_max {rho_max:g} m '
                                 '(the largest gait radius, config/tetrabot.yaml)')
        return cls(gait, got.get('sigma_x', 0.0), got.get('sigma_y', 0.0),
                   got.get('estop', 0.0) != 0.0)


STOP = TeleopCommand()
ESTOP = TeleopCommand(estop=True)


def command_from_sigmas(sigma_x, sigma_y, params):
    """Return the :class:`TeleopCommand` of one stick position with the model's map."""
    gait = command_from_sigma(sigma_x, sigma_y, params.deadzone, params.rho_max)
    return TeleopCommand(gait, float(sigma_x), float(sigma_y))


def sigma_from_twist(linear_x, angular_z, max_linear, max_angular, sigma_max):
    """
    Return (sigma_x, sigma_y) for a velocity command (REP-103: +x forward, +yaw left).

    ``max_linear`` [m/s] and ``max_angular`` [rad/s] map onto full deflection; yaw to
    the left is negative sigma_x, as a stick pushed left.
    """
    lx, az = float(linear_x), float(angular_z)
    try:
        return (float(sigma_from_axis(-az / max_angular, sigma_max)),
                float(sigma_from_axis(lx / max_linear, sigma_max)))
    except ValueError:
        raise MalformedInput(f'non-finite velocity (linear.x {lx}, angular.z {az}, '
                             f'per full deflection {lx / max_linear}, '
                             f'{-az / max_angular})') from None


# --- the joystick --------------------------------------------------------------------
@dataclass(frozen=True)
class JoyMap:
    """
    Which Joy axes and buttons do what (button -1 = none), as teleop_twist_joy names them.

    ``sign_sigma_*`` is +1 or -1: sensor_msgs/Joy gives +1 for stick left and up,
    sigma_x is negative for left, so the x sign is -1 by default.
    """

    axis_sigma_x: int = 0
    axis_sigma_y: int = 1
    sign_sigma_x: float = -1.0
    sign_sigma_y: float = 1.0
    require_enable_button: bool = True
    enable_button: int = 0
    estop_button: int = -1
    remap_next_button: int = -1
    self_correct_button: int = -1
    top_limb_buttons: tuple = (-1, -1, -1, -1)

    def __post_init__(self):
        """Check indices, signs and that no button does two things."""
        object.__setattr__(self, 'top_limb_buttons', tuple(int(b) for b in self.top_limb_buttons))
        for name in ('axis_sigma_x', 'axis_sigma_y'):
            if getattr(self, name) < 0:
                raise ValueError(f'{name} must be >= 0, got {getattr(self, name)}')
        if self.axis_sigma_x == self.axis_sigma_y:
            raise ValueError(f'axis_sigma_x and axis_sigma_y are both {self.axis_sigma_x}')
        for name in ('sign_sigma_x', 'sign_sigma_y'):
            if getattr(self, name) not in (-1.0, 1.0):
                raise ValueError(f'{name} must be 1.0 or -1.0, got {getattr(self, name)}')
        if len(self.top_limb_buttons) != 4:
            raise ValueError('top_limb_buttons needs 4 entries (limbs 1..4), got '
                             f'{len(self.top_limb_buttons)}')
        buttons = self.buttons()
        for name, b in buttons.items():
            if b < -1:
                raise ValueError(f'{name} must be a button index or -1, got {b}')
        used = [b for b in buttons.values() if b >= 0]
        if len(used) != len(set(used)):
            raise ValueError(f'a button is assigned twice: {buttons}')
        if self.require_enable_button and self.enable_button < 0:
            raise ValueError('require_enable_button is set but enable_button is -1')

    def buttons(self):
        """Return {parameter name: button index} of every assignable button."""
        out = {'enable_button': self.enable_button if self.require_enable_button else -1,
               'estop_button': self.estop_button,
               'remap_next_button': self.remap_next_button,
               'self_correct_button': self.self_correct_button}
        for k, b in enumerate(self.top_limb_buttons, start=1):
            out[f'top_limb_buttons[{k - 1}] (limb {k})'] = b
        return out

    def sigmas(self, axes, sigma_max):
        """Return (sigma_x, sigma_y) of a Joy ``axes`` array; raise MalformedInput if unusable."""
        need = max(self.axis_sigma_x, self.axis_sigma_y) + 1
        if len(axes) < need:
            raise MalformedInput(f'Joy has {len(axes)} axes, the mapping needs {need}')
        ax, ay = float(axes[self.axis_sigma_x]), float(axes[self.axis_sigma_y])
        try:
            return (float(sigma_from_axis(self.sign_sigma_x * ax, sigma_max)),
                    float(sigma_from_axis(self.sign_sigma_y * ay, sigma_max)))
        except ValueError:
            raise MalformedInput(f'non-finite axis value ({ax}, {ay})') from None

    def check_buttons(self, buttons):
        """Raise MalformedInput if ``buttons`` lacks an assigned button."""
        need = max(self.buttons().values()) + 1
        if len(buttons) < need:
            raise MalformedInput(f'Joy has {len(buttons)} buttons, the mapping needs {need}')


@dataclass(frozen=True)
class JoyResult:
    """
    What one Joy message asks for: a command to publish (or None) and button actions.

    Actions are ``'estop'``, ``'remap_next'``, ``'self_correct'`` and ``('top_limb', k)``.
    """

    command: TeleopCommand = None
    actions: tuple = ()


class JoyMapper:
    """
    Joy messages to gait commands, with deadman, e-stop latch and staleness.

    * Enabled (deadman held, or not required): every message gives a command; rising
      edges of the remap and self-correct buttons give actions.
    * Deadman released: one stop command, then nothing (other sources may drive).
    * E-stop pressed: stop commands flagged ``estop`` on every message, latched until
      the e-stop button is up and the stick is centred; the release sends one plain stop.
    * No valid message for ``joy_timeout``: :meth:`check_stale` gives one stop (flagged
      ``estop`` while latched, so a dead joystick does not release it).
    """

    def __init__(self, joymap, params, joy_timeout=0.5):
        """Use ``joymap`` and the model ``params`` (deadzone, rho_max, sigma_max)."""
        self.joymap = joymap
        self.params = params
        self.joy_timeout = joy_timeout
        self.last_joy = None
        self.estopped = False
        self._enabled = False
        self._stale_sent = True
        self._previous = ()

    def on_joy(self, axes, buttons, t):
        """
        Return the :class:`JoyResult` of one Joy message; raise MalformedInput if unusable.

        A refused message changes no state (it does not count as a fresh joystick).
        """
        jm = self.joymap
        sigma_x, sigma_y = jm.sigmas(axes, self.params.sigma_max)
        jm.check_buttons(buttons)
        buttons = [bool(b) for b in buttons]
        previous, self._previous = self._previous, buttons
        self.last_joy, self._stale_sent = t, False

        def pressed(b):
            return b >= 0 and buttons[b]

        def rising(b):
            return pressed(b) and not (b < len(previous) and previous[b])

        command = command_from_sigmas(sigma_x, sigma_y, self.params)
        actions = []
        released = False
        if pressed(jm.estop_button):
            if not self.estopped:
                actions.append('estop')
            self.estopped = True
        elif self.estopped and command.mode is Mode.STOP:
            self.estopped, released = False, True
        if self.estopped:
            self._enabled = False
            return JoyResult(ESTOP, tuple(actions))
        enabled = not jm.require_enable_button or pressed(jm.enable_button)
        if not enabled:
            was, self._enabled = self._enabled, False
            return JoyResult(STOP if was or released else None)
        self._enabled = True
        if rising(jm.remap_next_button):
            actions.append('remap_next')
        if rising(jm.self_correct_button):
            actions.append('self_correct')
        for limb, b in enumerate(jm.top_limb_buttons, start=1):
            if rising(b):
                actions.append(('top_limb', limb))
        return JoyResult(command, tuple(actions))

    def stale(self, t):
        """Return whether no valid Joy arrived for longer than ``joy_timeout``."""
        return self.last_joy is None or t - self.last_joy > self.joy_timeout

    def check_stale(self, t):
        """Return one stop command when the joystick has just gone stale, else None."""
        if self._stale_sent or not self.stale(t):
            return None
        self._stale_sent = True
        self._enabled = False
        return ESTOP if self.estopped else STOP


# --- what the gait follows ------------------------------------------------------------
class CommandSelector:
    """
    Pick the gait's command: self-correction, else the newest fresh command, else stop.

    Commands come from named sources (``'joy'``, ``'cmd_vel'``); the newest one wins
    while it is younger than ``command_timeout``. An e-stop command latches: until
    its source sends a command without the flag, every other source is refused.
    A moving command (not stop) or an e-stop cancels a self-correction.
    """

    def __init__(self, command_timeout=0.5):
        """Start with no command (stop)."""
        self.command_timeout = command_timeout
        self.correction = None
        self.estop_source = None
        self._latest = None       # (command, source, t)

    def offer(self, command, source, t):
        """Take ``command`` from ``source`` at ``t``; return whether it was accepted."""
        if self.estop_source is not None and source != self.estop_source:
            return False
        if command.estop:
            self.estop_source = source
        elif source == self.estop_source:
            self.estop_source = None
        if self.correction is not None and (command.estop or command.mode is not Mode.STOP):
            self.correction.cancel('cancelled by ' + ('e-stop' if command.estop else source))
        self._latest = (command, source, t)
        return True

    def fresh(self, t):
        """Return the newest command and its source if younger than the timeout, else None."""
        if self._latest is None:
            return None
        command, source, t_in = self._latest
        if t - t_in > self.command_timeout:
            return None
        return command, source

    def select(self, t, up=None):
        """Return (command, source) for the gait at ``t``; ``up`` as for SelfCorrection."""
        if self.correction is not None and self.correction.active:
            gait = self.correction.update(t, up)
            if gait is not None:
                return TeleopCommand(gait), 'self_correct'
        latest = self.fresh(t)
        return (STOP, 'timeout') if latest is None else latest


class SelfCorrection:
    """
    Orientation correction (Sec. V-F): turn in place until the body limb is up.

    ``up`` is the upward unit vector in the gait frame (the active orientation's
    rotation applied to the IMU's up), or None without a fresh IMU. The turn goes
    right when the robot lies toppled to its left (up has y < 0), left otherwise;
    it ends when up is within ``tolerance`` rad of the body limb (+Z) or after
    ``timeout`` s. Without an IMU it turns ``default_turn`` for ``duration`` s.
    """

    def __init__(self, rho, duration, timeout, tolerance, default_turn=Mode.TURN_RIGHT):
        """Set the turn radius [m] and the time limits [s]."""
        self.rho = rho
        self.duration = duration
        self.timeout = timeout
        self.tolerance = tolerance
        self.default_turn = default_turn
        self.active = False
        self.turn = None
        self.result = ''
        self._t_end = None
        self._imu = False

    def upright(self, up):
        """Return whether ``up`` (gait frame) is within the tolerance of +Z."""
        return up is not None and up[2] >= math.cos(self.tolerance)

    def start(self, t, up=None):
        """Start (or restart) the turn at ``t``; return (started, message)."""
        if self.upright(up):
            self.active = False
            self.result = 'already upright'
            return False, self.result
        self._imu = up is not None
        if self._imu:
            self.turn = Mode.TURN_RIGHT if up[1] < 0.0 else Mode.TURN_LEFT
            self._t_end = t + self.timeout
            how = f'until upright (tilt {math.degrees(_tilt(up)):.0f} deg), at most '
            how += f'{self.timeout:g} s'
        else:
            self.turn = self.default_turn
            self._t_end = t + self.duration
            how = f'for {self.duration:g} s (no IMU)'
        self.active = True
        self.result = ''
        return True, f'self-correction: {self.turn.value} {how}'

    def cancel(self, why='cancelled'):
        """Stop the correction."""
        if self.active:
            self.active = False
            self.result = why

    def update(self, t, up=None):
        """Return the GaitCommand of the turn at ``t``, or None once it has ended."""
        if not self.active:
            return None
        if self._imu and self.upright(up):
            self.active, self.result = False, 'upright'
        elif t >= self._t_end:
            self.active = False
            self.result = 'timed out' if self._imu else 'done'
        if not self.active:
            return None
        return GaitCommand(self.turn, self.rho, self.rho)


def _tilt(up):
    """Return the angle [rad] between ``up`` and +Z."""
    return math.acos(max(-1.0, min(1.0, float(up[2]) / float(np.linalg.norm(up)))))


# --- orientation --------------------------------------------------------------------
class UpTracker:
    """
    Filtered "up" from an accelerometer and the top limb it indicates, with hysteresis.

    The IMU is taken as mounted in the robot's physical frame (limb 1 along +Z); at rest
    its linear acceleration points up. ``filter_time`` [s] low-passes it; another limb
    replaces the current top limb only when its axis is nearer up by more than
    ``hysteresis`` (in cosine) for ``hold`` s without a break.
    """

    def __init__(self, hysteresis=0.3, hold=0.5, filter_time=0.2):
        """Set the hysteresis (cosine margin), the hold time [s] and the filter time [s]."""
        self.hysteresis = hysteresis
        self.hold = hold
        self.filter_time = filter_time
        self.up = None
        self.t_last = None
        self._candidate = None
        self._since = None

    def update(self, accel, t):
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

    def fresh_up(self, t, timeout):
        """Return the unit up vector if a sample arrived within ``timeout`` s, else None."""
        if self.up is None or t - self.t_last > timeout:
            return None
        norm = float(np.linalg.norm(self.up))
        return self.up / norm if norm > 0.0 else None

    def switch_to(self, current_top, t):
        """Return the limb (1..4) to put on top at ``t``, or None to keep ``current_top``."""
        if self.up is None or not np.linalg.norm(self.up) > 0.0:
            return None
        best, cos = top_limb_from_up(self.up)
        if best == current_top or cos[best - 1] - cos[current_top - 1] <= self.hysteresis:
            self._candidate = self._since = None
            return None
        if best != self._candidate:
            self._candidate, self._since = best, t
        if t - self._since >= self.hold:
            self._candidate = self._since = None
            return best
        return None


def orientation_keeping_front(top_limb, front_limb=None):
    """
    Return the orientation with ``top_limb`` on top, keeping ``front_limb`` in front if it can.

    A front limb that is the new top limb (or None) gives the model's default heading.
    """
    if front_limb is not None and front_limb != top_limb:
        return orientation_for(top_limb, front_limb)
    return orientation_for(top_limb)


def next_orientation(orientation):
    """Return the orientation after ``orientation`` of the 12 (``remap_next``), wrapping."""
    every = orientations()
    return every[(orientation.index + 1) % len(every)]


def limb_positions(out):
    """Return the ``limb_states`` positions of a GaitOutput, in LIMB_STATE_NAMES order."""
    return np.column_stack((out.theta, out.phi)).ravel().tolist()


def state_values(out, gait, requested, self_correcting, estop, command_stamp):
    """
    Return the ``gait/state`` values of one step, in :data:`STATE_NAMES` order.

    ``out`` is the step's GaitOutput, ``gait`` the Gait, ``requested`` the requested
    Orientation, ``estop`` whether an e-stop is latched, ``command_stamp`` [s] the
    header stamp of the command followed (0 if none).
    """
    return [float(MODES.index(out.mode)), float(gait.orientation.index),
            float(requested.index), float(gait.remapping), float(self_correcting),
            float(estop), *(float(r) for r in out.rho), float(out.saturated),
            float(out.limited), float(command_stamp)]


def orientation_json(orientation):
    """Return the ``orientation`` topic's JSON text for an Orientation."""
    return json.dumps({'index': orientation.index, 'top_limb': orientation.top_limb,
                       'front_limb': orientation.front_limb,
                       'limb_of_role': list(orientation.limb_of_role)})


def up_in_gait_frame(orientation, up):
    """Return the physical-frame ``up`` in ``orientation``'s gait frame (None stays None)."""
    if up is None:
        return None
    return np.asarray(orientation.rotation) @ np.asarray(up, dtype=float)
