"""
The joystick mapper: Joy axes and buttons (or a velocity) to gait commands and actions.

* :class:`JoyMap` says which Joy axes and buttons do what (the node's parameters).
* :class:`JoyMapper` turns Joy messages into commands and button actions: a deadman
  (enable) button, an e-stop latch, remap and self-correct buttons, and one stop when
  the joystick goes stale or the deadman is released.
* :func:`sigma_from_twist` maps a cmd_vel onto the stick (the gait generator's input).

Times ``t`` are in seconds on any one clock (the node's ROS clock).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from functools import cached_property
from typing import Any, Mapping, Optional, Sequence, TYPE_CHECKING, Union

from .commands import command_from_sigmas, ESTOP, MalformedInput, STOP, TeleopCommand
from ..model.gait import Mode
from ..model.joystick import sigma_from_axis

if TYPE_CHECKING:
    from ..model.params import ModelParams

#: How often [s] a driver checks the joystick for staleness (:meth:`JoyMapper.check_stale`).
STALE_CHECK_PERIOD = 0.05

#: A button action: ``'estop'``, ``'remap_next'``, ``'self_correct'`` or ``('top_limb', k)``.
Action = Union[str, tuple[str, int]]


def sigma_from_twist(linear_x: float, angular_z: float, max_linear: float, max_angular: float,
                     sigma_max: float) -> tuple[float, float]:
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


@dataclass(frozen=True)
class JoyMap:
    """
    Which Joy axes and buttons do what (button -1 = none), as teleop_twist_joy names them.

    ``sign_sigma_*`` is +1 or -1: sensor_msgs/Joy gives +1 for stick left and up,
    sigma_x is negative for left, so the x sign is -1 by default. Defaults and meanings
    are the node's parameter table (``JOYSTICK_MAPPER``, tetrabot_ros/ros/parameters.py).
    """

    axis_sigma_x: int
    axis_sigma_y: int
    sign_sigma_x: float
    sign_sigma_y: float
    require_enable_button: bool
    enable_button: int
    estop_button: int
    remap_next_button: int
    self_correct_button: int
    top_limb_buttons: tuple[int, ...]

    def __post_init__(self) -> None:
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

    @classmethod
    def from_parameters(cls, values: Mapping[str, Any]) -> JoyMap:
        """Return the JoyMap of the mapper's parameter ``values`` (other names ignored)."""
        return cls(**{k: values[k] for k in JOYMAP_FIELDS})

    def buttons(self) -> dict[str, int]:
        """Return {parameter name: button index} of every assignable button."""
        out = {'enable_button': self.enable_button if self.require_enable_button else -1,
               'estop_button': self.estop_button,
               'remap_next_button': self.remap_next_button,
               'self_correct_button': self.self_correct_button}
        for k, b in enumerate(self.top_limb_buttons, start=1):
            out[f'top_limb_buttons[{k - 1}] (limb {k})'] = b
        return out

    def sigmas(self, axes: Sequence[float], sigma_max: float) -> tuple[float, float]:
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

    @cached_property
    def buttons_needed(self) -> int:
        """Return how many buttons a Joy message needs: the highest assigned index + 1."""
        return max(self.buttons().values()) + 1

    def check_buttons(self, buttons: Sequence[int]) -> None:
        """Raise MalformedInput if ``buttons`` lacks an assigned button."""
        need = self.buttons_needed
        if len(buttons) < need:
            raise MalformedInput(f'Joy has {len(buttons)} buttons, the mapping needs {need}')


#: Parameters of the mapper that make up its JoyMap.
JOYMAP_FIELDS = tuple(f.name for f in fields(JoyMap))


@dataclass(frozen=True)
class JoyResult:
    """
    What one Joy message asks for: a command to publish (or None) and button actions.

    Actions are ``'estop'``, ``'remap_next'``, ``'self_correct'`` and ``('top_limb', k)``.
    """

    command: Optional[TeleopCommand] = None
    actions: tuple[Action, ...] = ()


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

    A driver calls :meth:`on_joy` for each Joy message and :meth:`check_stale` every
    :data:`STALE_CHECK_PERIOD` (the node) or before every input and tick (offline).
    """

    def __init__(self, joymap: JoyMap, params: ModelParams, joy_timeout: float) -> None:
        """Use ``joymap``, the model ``params`` (deadzone, rho_max, sigma_max), a timeout [s]."""
        self.joymap = joymap
        self.params = params
        self.joy_timeout = joy_timeout
        self.last_joy: Optional[float] = None
        self.estopped = False
        self._enabled = False
        self._stale_sent = True
        self._previous: list[bool] = []

    @classmethod
    def from_parameters(cls, values: Mapping[str, Any], params: ModelParams) -> JoyMapper:
        """Return the mapper of parameter ``values`` (JoyMap fields, joy_timeout)."""
        return cls(JoyMap.from_parameters(values), params, values['joy_timeout'])

    def reconfigure(self, values: Mapping[str, Any]) -> None:
        """Apply changed parameter ``values``; raise ValueError if they do not fit."""
        merged = {**vars(self.joymap), 'joy_timeout': self.joy_timeout, **values}
        self.joymap = JoyMap.from_parameters(merged)
        self.joy_timeout = merged['joy_timeout']

    def on_joy(self, axes: Sequence[float], buttons: Sequence[int], t: float) -> JoyResult:
        """
        Return the :class:`JoyResult` of one Joy message; raise MalformedInput if unusable.

        A refused message changes no state (it does not count as a fresh joystick).
        """
        jm = self.joymap
        sigma_x, sigma_y = jm.sigmas(axes, self.params.sigma_max)
        jm.check_buttons(buttons)
        held = [bool(b) for b in buttons]
        previous, self._previous = self._previous, held
        self.last_joy, self._stale_sent = t, False

        def pressed(b: int) -> bool:
            return b >= 0 and held[b]

        def rising(b: int) -> bool:
            return pressed(b) and not (b < len(previous) and previous[b])

        command = command_from_sigmas(sigma_x, sigma_y, self.params)
        actions: list[Action] = []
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

    def stale(self, t: float) -> bool:
        """Return whether no valid Joy arrived for longer than ``joy_timeout``."""
        return self.last_joy is None or t - self.last_joy > self.joy_timeout

    def check_stale(self, t: float) -> Optional[TeleopCommand]:
        """Return one stop command when the joystick has just gone stale, else None."""
        if self._stale_sent or not self.stale(t):
            return None
        self._stale_sent = True
        self._enabled = False
        return ESTOP if self.estopped else STOP
