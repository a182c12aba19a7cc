"""
The gait command and what the gait follows: :class:`TeleopCommand`, :class:`CommandSelector`.

A :class:`TeleopCommand` is the message on ``gait/command`` (named values, see
``interfaces.COMMAND_NAMES``), built from sigma with the model's joystick map (eqs 13-15).
The :class:`CommandSelector` picks what the gait follows: a self-correction turn, else
the newest fresh command (joystick or cmd_vel), else stop. Times ``t`` are in seconds
on any one clock (the node's ROS clock).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Iterable, Optional, Protocol, TYPE_CHECKING

from ..interfaces import COMMAND_NAMES, MODES
from ..model.gait import GaitCommand, Mode
from ..model.joystick import command_from_sigma

if TYPE_CHECKING:
    import numpy as np
    import numpy.typing as npt

    from ..model.params import ModelParams


class MalformedInput(ValueError):
    """An input message that cannot be used; the message says why."""


@dataclass(frozen=True)
class TeleopCommand:
    """A gait command with the sigma it came from and the e-stop flag."""

    gait: GaitCommand = field(default_factory=GaitCommand)
    sigma_x: float = 0.0
    sigma_y: float = 0.0
    estop: bool = False

    @property
    def mode(self) -> Mode:
        """Return the gait mode."""
        mode: Mode = self.gait.mode
        return mode

    def values(self) -> list[float]:
        """Return the values in ``COMMAND_NAMES`` order (mode as its index in MODES)."""
        g = self.gait
        return [float(MODES.index(g.mode)), g.rho_left, g.rho_right,
                float(self.sigma_x), float(self.sigma_y), 1.0 if self.estop else 0.0]

    @classmethod
    def from_values(cls, names: Iterable[str], values: Iterable[float],
                    rho_max: float = math.inf) -> TeleopCommand:
        """
        Return the command of named values; raise MalformedInput if they do not fit.

        Every name of ``COMMAND_NAMES`` except ``sigma_x``, ``sigma_y`` and ``estop``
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
        if MODES[int(index)] is Mode.TUMBLE:
            raise MalformedInput('mode tumble is not a teleop command: the gait generator '
                                 'tumbles on its tumble_* services, closed on the IMU')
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


def command_from_sigmas(sigma_x: float, sigma_y: float, params: ModelParams) -> TeleopCommand:
    """Return the :class:`TeleopCommand` of one stick position with the model's map."""
    gait = command_from_sigma(sigma_x, sigma_y, params.deadzone, params.rho_max)
    return TeleopCommand(gait, float(sigma_x), float(sigma_y))


class Manoeuvre(Protocol):
    """What the selector follows before any command: a self-correction turn or a tumble."""

    active: bool
    result: str

    def cancel(self, why: str = 'cancelled') -> None:
        """Stop it."""

    def update(self, t: float,
               up: Optional[npt.NDArray[np.float64]] = None) -> Optional[GaitCommand]:
        """Return the gait's command at ``t``, or None once it has ended."""


class CommandSelector:
    """
    Pick the gait's command: a manoeuvre, else the newest fresh command, else stop.

    Commands come from named sources (``'joy'``, ``'cmd_vel'``); the newest one wins
    while it is younger than ``command_timeout``. An e-stop command latches: until
    its source sends a command without the flag, every other source is refused.
    A moving command (not stop) or an e-stop cancels the manoeuvre under way (a
    self-correction turn or a tumble, :class:`Manoeuvre`).
    """

    def __init__(self, command_timeout: float = 0.5) -> None:
        """Start with no command (stop)."""
        self.command_timeout = command_timeout
        self.correction: Optional[Manoeuvre] = None
        self.estop_source: Optional[str] = None
        self._latest: Optional[tuple[TeleopCommand, str, float]] = None

    def offer(self, command: TeleopCommand, source: str, t: float) -> bool:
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

    def fresh(self, t: float) -> Optional[tuple[TeleopCommand, str]]:
        """Return the newest command and its source if younger than the timeout, else None."""
        if self._latest is None:
            return None
        command, source, t_in = self._latest
        if t - t_in > self.command_timeout:
            return None
        return command, source

    def select(self, t: float,
               up: Optional[npt.NDArray[np.float64]] = None) -> tuple[TeleopCommand, str]:
        """Return (command, source) for the gait at ``t``; ``up`` as for SelfCorrection."""
        if self.correction is not None and self.correction.active:
            gait = self.correction.update(t, up)
            if gait is not None:
                return TeleopCommand(gait), 'self_correct'
        latest = self.fresh(t)
        return (STOP, 'timeout') if latest is None else latest
