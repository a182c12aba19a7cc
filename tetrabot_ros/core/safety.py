"""
Pressure command safety: validation, slew limiting, staleness and e-stop.

Pure (no rclpy); every method takes ``now`` (monotonic seconds) so tests drive
time. The :class:`Supervisor` turns commands into the setpoints to write:

* a command with the wrong length, a NaN or inf, or a value outside
  [min_pa, max_pa] is refused whole: counted, its reason kept, nothing changes;
* every output moves toward its goal by at most ``slew_pa_per_s * dt``;
* with no accepted command for ``command_timeout_s`` the goal becomes the safe
  pressure, reached through the slew limiter: the link is alive, so the muscles
  are brought back smoothly instead of dropping the robot;
* an e-stop, a backend loss and shutdown jump to the safe pressure at once,
  bypassing the slew limiter (the write may be the last one the regulators get,
  and a vent must be immediate); an e-stop latches until :meth:`Supervisor.reset`,
  after which only a command received after the reset moves the outputs.

:class:`TrackingMonitor` flags regulators that do not follow their setpoints,
:class:`DropCounter` counts commands that were sent but never arrived, and
:class:`SafetyClock` is the supervisor's ``now`` on simulated time: the node's clock
(the twin's ``/clock``) while it runs, the wall clock once it stalls.
"""

from __future__ import annotations

from dataclasses import dataclass
import enum
import math
from typing import Callable, Optional

import numpy as np
import numpy.typing as npt

from ..model.pressure import bar_text
from ..model.topology import channel_name, CHANNELS

#: Pressures [Pa], one per channel.
Pressures = npt.NDArray[np.float64]
#: One flag per channel.
Mask = npt.NDArray[np.bool_]


class State(enum.Enum):
    """What the supervisor is doing with the outputs."""

    WAITING = 'waiting'  # no command since start or reset: holding the safe pressure
    ACTIVE = 'active'    # following fresh commands
    STALE = 'stale'      # commands timed out: going to the safe pressure
    ESTOP = 'estop'      # e-stop latched: safe pressure until reset
    FAULT = 'fault'      # backend lost: safe pressure for good


class Refused(ValueError):
    """A command that is not applied; ``kind`` names the rule, the message says why."""

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


@dataclass(frozen=True)
class Limits:
    """Pressure limits and timing, in Pa and s."""

    min_pa: float = 0.0
    max_pa: float = 3e5
    slew_pa_per_s: float = 10e5
    command_timeout_s: float = 0.5
    safe_pa: float = 0.5e5

    def __post_init__(self) -> None:
        """Raise ValueError unless the limits are consistent."""
        values = (self.min_pa, self.max_pa, self.slew_pa_per_s, self.command_timeout_s,
                  self.safe_pa)
        if not all(math.isfinite(v) for v in values):
            raise ValueError('pressure limits must be finite')
        if not 0 <= self.min_pa < self.max_pa:
            raise ValueError('need 0 <= min pressure < max pressure')
        if not self.min_pa <= self.safe_pa <= self.max_pa:
            raise ValueError('the safe pressure must lie within [min, max]')
        if self.slew_pa_per_s <= 0 or self.command_timeout_s <= 0:
            raise ValueError('slew rate and command timeout must be > 0')


def validate(values: npt.ArrayLike, limits: Limits, channels: int = CHANNELS) -> Pressures:
    """Return ``values`` as a float array, or raise Refused saying what is wrong."""
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise Refused('type', 'values are not numbers') from None
    if arr.shape != (channels,):
        raise Refused('length', f'wrong length: {arr.size} values, expected {channels}')
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise Refused('finite',
                      f'non-finite value at {channel_name(int(bad[0]))} ({arr[bad[0]]})')
    out = np.flatnonzero((arr < limits.min_pa) | (arr > limits.max_pa))
    if out.size:
        i = int(out[0])
        raise Refused('range', f'{channel_name(i)} = {bar_text(arr[i])} bar outside '
                      f'[{bar_text(limits.min_pa)}, {bar_text(limits.max_pa)}] bar')
    return arr


class SlewLimiter:
    """Per-channel rate limit: each output moves by at most ``rate * dt`` per step."""

    def __init__(self, rate_per_s: float, initial: npt.ArrayLike) -> None:
        self.rate = rate_per_s
        self.value: Pressures = np.array(initial, dtype=float)

    def step(self, goal: Pressures, dt: float) -> tuple[Pressures, Mask]:
        """Move toward ``goal``; return (new value, mask of channels that were limited)."""
        reach = self.rate * max(dt, 0.0)
        new = np.clip(goal, self.value - reach, self.value + reach)
        limited: Mask = new != goal
        self.value = new
        return new.copy(), limited

    def jump(self, value: npt.ArrayLike) -> None:
        """Set the value at once (safe state)."""
        self.value = np.array(value, dtype=float)


class Supervisor:
    """The safety state machine between pressure commands and the backend."""

    def __init__(self, limits: Limits, now: float, channels: int = CHANNELS) -> None:
        self.limits = limits
        self.channels = channels
        self.safe = np.full(channels, limits.safe_pa)
        self.state = State.WAITING
        self.target: Optional[Pressures] = None
        self.last_command: Optional[float] = None   # receive time of the last accepted one
        self.accepted = 0
        self.refused = 0
        self.last_refusal: Optional[Refused] = None   # the last Refused error
        self.ignored = 0           # valid commands that arrived while latched
        self.saturations: npt.NDArray[np.int_] = np.zeros(channels, dtype=int)
        self._slew = SlewLimiter(limits.slew_pa_per_s, self.safe)
        self._last_output = now

    @property
    def output(self) -> Pressures:
        """Return the setpoints last produced."""
        return self._slew.value.copy()

    @property
    def latched(self) -> bool:
        """Return whether the outputs are held at the safe pressure until reset (or for good)."""
        return self.state in (State.ESTOP, State.FAULT)

    def command(self, values: npt.ArrayLike, now: float) -> bool:
        """
        Take a command received at ``now``; return whether it was accepted.

        A refused command raises nothing: it is counted and ``last_refusal`` says why.
        """
        try:
            arr = validate(values, self.limits, self.channels)
        except Refused as err:
            self.refuse(err)
            return False
        if self.latched:
            self.ignored += 1
            return False
        self.target = arr
        self.last_command = now
        self.accepted += 1
        self.state = State.ACTIVE
        return True

    def refuse(self, err: Refused) -> None:
        """Count a refused command (a Refused error) and keep its reason."""
        self.refused += 1
        self.last_refusal = err

    def command_age(self, now: float) -> float:
        """Return seconds since the last accepted command (inf if none)."""
        return math.inf if self.last_command is None else now - self.last_command

    def step(self, now: float) -> Pressures:
        """Return the setpoints to write at ``now``."""
        if self.state is State.ACTIVE and self.command_age(now) > self.limits.command_timeout_s:
            self.state = State.STALE
        if not self.latched:
            goal = self.safe if self.state is not State.ACTIVE or self.target is None \
                else self.target
            _, limited = self._slew.step(goal, now - self._last_output)
            self.saturations += limited
        self._last_output = now
        return self.output

    def estop(self) -> Pressures:
        """Latch the safe pressure until :meth:`reset`; return the setpoints to write."""
        if self.state is not State.FAULT:
            self.state = State.ESTOP
        return self.go_safe()

    def reset(self) -> bool:
        """Clear an e-stop; the outputs stay safe until a fresh command. Return success."""
        if self.state is not State.ESTOP:
            return self.state is not State.FAULT
        self.state = State.WAITING
        self.target = None
        self.last_command = None
        return True

    def fault(self) -> Pressures:
        """Latch the safe pressure for good (backend lost); return the setpoints."""
        self.state = State.FAULT
        return self.go_safe()

    def go_safe(self) -> Pressures:
        """Jump to the safe pressure at once and return it."""
        self._slew.jump(self.safe)
        return self.output


class TrackingMonitor:
    """
    Flag channels whose measurement stays off the setpoint for too long (a stuck regulator).

    A measurement that is not finite counts as off: it cannot show the regulator following.
    """

    def __init__(self, tolerance_pa: float, timeout_s: float, channels: int = CHANNELS) -> None:
        if not (0 <= tolerance_pa < math.inf and 0 <= timeout_s < math.inf):
            raise ValueError('tracking tolerance and timeout must be finite and >= 0')
        self.tolerance_pa = tolerance_pa
        self.timeout_s = timeout_s
        self._since: Pressures = np.full(channels, np.nan)

    def update(self, setpoint: npt.ArrayLike, measured: npt.ArrayLike, now: float) -> Mask:
        """Return the mask of channels off by more than the tolerance for over the timeout."""
        off: Mask = ~(np.abs(np.asarray(measured) - np.asarray(setpoint)) <= self.tolerance_pa)
        self._since = np.where(off, np.where(np.isnan(self._since), now, self._since), np.nan)
        stuck: Mask = off & (now - self._since > self.timeout_s)
        return stuck


class DropCounter:
    """
    Count the messages a publisher sent that never arrived, from its sequence numbers.

    Give :meth:`update` the publication sequence number of each message received
    (a DDS writer numbers its samples 1, 2, 3, ...): a jump from n to m > n + 1 is
    m - n - 1 messages lost on the way, e.g. pushed out of a full reliable
    keep-last queue. A number not above the last one starts a new count (another
    or a restarted publisher). The numbers of several publishers interleave, so a
    jump seen while ``publishers()`` (asked only then) is above 1 is not counted
    but tallied in ``uncounted``. None (a middleware that does not number) is ignored.
    """

    def __init__(self) -> None:
        self.dropped = 0
        self.uncounted = 0
        self._last: Optional[int] = None

    def update(self, seq: Optional[int], publishers: Callable[[], int] = lambda: 1) -> None:
        """Take the sequence number of the message just received."""
        if seq is None:
            return
        if self._last is not None and seq > self._last + 1:
            if publishers() > 1:
                self.uncounted += 1
            else:
                self.dropped += seq - self._last - 1
        self._last = seq


class SafetyClock:
    """
    The supervisor's time: the node's clock while it moves, the wall clock once it stalls.

    On simulated time (``use_sim_time``, the twin's ``/clock``) the command timeout and
    the slew limit follow the simulated time, as the twin's physics does: a twin slower
    than real time does not make the gait's commands stale. A clock that stops moving
    for more than ``stall_s`` of wall time (the twin hung, or its ``/clock`` no longer
    arrives) must not hold the last command for ever, the driver still writing it to
    the twin's regulators: from then on this time advances with the wall clock, so the
    command timeout expires and the slew limiter ramps to the safe pressure as on wall
    time. It follows the clock again as soon as that moves. It never goes back: a clock
    that jumps back (a restarted twin) moves it on from there. With ``clock_s`` the wall
    clock itself (no simulated time) it is the wall clock.
    """

    def __init__(self, stall_s: float) -> None:
        if not (0 < stall_s < math.inf):
            raise ValueError('the clock timeout must be finite and > 0')
        self.stall_s = stall_s
        self.t: Optional[float] = None
        self.started = False     # whether the clock moved since the first reading
        self._clock = self._wall = self._moved = 0.0

    def now(self, clock_s: float, wall_s: float) -> float:
        """Return the time [s] at clock time ``clock_s`` and wall (monotonic) time ``wall_s``."""
        if self.t is None:
            self.t, self._clock, self._wall, self._moved = clock_s, clock_s, wall_s, wall_s
            return self.t
        if clock_s != self._clock:
            self.t += max(clock_s - self._clock, 0.0)
            self._clock, self._moved, self.started = clock_s, wall_s, True
        else:
            counts_from = max(self._wall, self._moved + self.stall_s)
            self.t += max(wall_s - counts_from, 0.0)
        self._wall = max(self._wall, wall_s)
        return self.t

    def stalled(self, wall_s: float) -> bool:
        """Return whether the clock has stood still for more than ``stall_s`` at ``wall_s``."""
        return self.t is not None and wall_s - self._moved > self.stall_s

    def still_for(self, wall_s: float) -> float:
        """Return the wall seconds since the clock last moved (0 before the first reading)."""
        return 0.0 if self.t is None else max(wall_s - self._moved, 0.0)
