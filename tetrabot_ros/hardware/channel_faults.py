"""
Channel faults to inject into simulated regulators: the faults ``tetrabot commission`` names.

One :class:`ChannelFault` sits between a backend's setpoints and its regulator model
(:meth:`~ChannelFault.to_regulators`), at the regulators' outlets, which their monitors
read (:meth:`~ChannelFault.at_outlets`, :meth:`~ChannelFault.to_monitors`), and in the
tubes from the outlets to the muscles (:meth:`~ChannelFault.in_muscles`); the mock and
the twin use it alike:

- ``swapped_outputs``: the setpoints of ``channel`` and ``other`` reach each other's
  regulator; ``swapped_monitors``: their monitor wires are swapped; ``swapped_tubes``:
  their tubes are (each regulator inflates the other's muscle, the monitors read right);
- ``dead``: the regulator of ``channel`` gives no pressure (unpowered, tube off);
- ``stuck``: its regulator holds the first setpoint it was given (a stuck valve; the
  mock has its own ``stuck``, on ``stuck_channel`` after ``fault_after`` writes);
- ``slow``: its time constant is ``size`` times the others' (default 3);
- ``leak``: its muscle loses ``size`` bar/s (default 0.2) that the regulator does not
  make up while the setpoint is held; every new setpoint refills it;
- ``noisy``: its monitor reading carries Gaussian noise of ``size`` bar rms (default 0.05);
- ``monitor_gain``: its monitor reads ``size`` times the pressure (default 1.2), a monitor
  whose scaling is not the channel map's.
"""

import numpy as np

from ..model.pressure import PA_PER_BAR
from ..model.topology import CHANNELS

#: The faults of one channel (or a pair), and the default of each one's ``size``.
DEFAULT_SIZE = {'swapped_outputs': 0.0, 'swapped_monitors': 0.0, 'swapped_tubes': 0.0,
                'dead': 0.0, 'stuck': 0.0, 'slow': 3.0, 'leak': 0.2, 'noisy': 0.05,
                'monitor_gain': 1.2}
CHANNEL_FAULTS = tuple(DEFAULT_SIZE)


class ChannelFault:
    """One injected channel fault; ``size`` 0 takes the fault's default."""

    def __init__(self, kind, channel, other=None, size=0.0, seed=0):
        if kind not in CHANNEL_FAULTS:
            raise ValueError(f'a channel fault is one of {", ".join(CHANNEL_FAULTS)}, '
                             f'not {kind!r}')
        pair = kind.startswith('swapped')
        for value in (channel, other) if pair else (channel,):
            if not (isinstance(value, int) and 0 <= value < CHANNELS):
                raise ValueError(f'{kind}: channels are 0..{CHANNELS - 1}, got {value!r}')
        if pair and other == channel:
            raise ValueError(f'{kind}: two different channels are swapped, got {channel} twice')
        if not (np.isfinite(size) and size >= 0):
            raise ValueError(f'{kind}: the fault size must be a number >= 0, got {size}')
        if kind == 'slow' and 0 < size <= 1:
            raise ValueError(f'slow: the time-constant factor must exceed 1, got {size}')
        self.kind, self.channel, self.other = kind, channel, other
        self.size = size or DEFAULT_SIZE[kind]
        self._order = np.arange(CHANNELS)
        if pair:
            self._order[[channel, other]] = other, channel
        self._rng = np.random.default_rng(seed)
        self._stuck_at = None
        self._held_since = np.zeros(CHANNELS)
        self._last = np.zeros(CHANNELS)     # the regulators start vented

    def regulator_tau(self, tau_s):
        """Return the time constant of each regulator, the slow one ``size`` times slower."""
        taus = np.full(CHANNELS, float(tau_s))
        if self.kind == 'slow':
            taus[self.channel] *= self.size
        return taus

    def to_regulators(self, t, setpoints_pa, acts_after_s=0.0):
        """Return the setpoints the regulators get at ``t`` (they act ``acts_after_s`` later)."""
        target = np.asarray(setpoints_pa, dtype=float)
        if self.kind == 'swapped_outputs':
            target = target[self._order]
        elif self.kind in ('dead', 'stuck'):
            target = target.copy()
            if self._stuck_at is None:
                self._stuck_at = target[self.channel]
            target[self.channel] = 0.0 if self.kind == 'dead' else self._stuck_at
        self._held_since[target != self._last] = t + acts_after_s
        self._last = target
        return target

    def at_outlets(self, t, pressures_pa):
        """Return the outlet pressures at ``t`` of regulators at ``pressures_pa`` (a leak)."""
        out = np.array(pressures_pa, dtype=float)
        k = self.channel
        if self.kind == 'leak':
            out[k] = max(out[k] - self.size * PA_PER_BAR * max(t - self._held_since[k], 0.0),
                         0.0)
        return out

    def in_muscles(self, outlets_pa):
        """Return the pressure in each muscle, physical order, of the outlet pressures."""
        outlets = np.asarray(outlets_pa, dtype=float)
        return outlets[self._order] if self.kind == 'swapped_tubes' else outlets.copy()

    def to_monitors(self, pressures_pa):
        """Return what the monitor inputs read of the outlet pressures ``pressures_pa``."""
        seen = np.array(pressures_pa, dtype=float)
        k = self.channel
        if self.kind == 'noisy':
            seen[k] += self._rng.normal(0.0, self.size * PA_PER_BAR)
        elif self.kind == 'monitor_gain':
            seen[k] *= self.size
        elif self.kind == 'swapped_monitors':
            seen = seen[self._order]
        return seen
