"""
Channel map and scaling: physical (limb, muscle) to backend channel, Pa to volts.

Physical order is ``3 * (limb - 1) + (muscle - 1)``. Each channel names the
backend channel that drives it and its regulator's scaling: ``full_scale_pa`` at
``input_max_v`` (SMC ITV3050-3x: 0.9 MPa at 10 V) and the monitor output range
(1..5 V over 0..full scale) that backends with read-back convert to pressure.
"""

from dataclasses import dataclass, fields, replace

import numpy as np
import yaml

from ..model.topology import channel_index, channel_name, CHANNELS, LIMBS, MUSCLES


class ChannelConfigError(ValueError):
    """A channel map file or entry that cannot be used; the message says what to fix."""


@dataclass(frozen=True)
class Scaling:
    """One regulator's command and monitor scaling."""

    full_scale_pa: float = 0.9e6
    input_min_v: float = 0.0
    input_max_v: float = 10.0
    monitor_min_v: float = 1.0
    monitor_max_v: float = 5.0

    def check(self, where):
        """Raise ChannelConfigError unless the ranges are usable."""
        for field in fields(self):
            value = getattr(self, field.name)
            if not np.isfinite(value):
                raise ChannelConfigError(
                    f'{where}: {field.name} must be a finite number, not {value}')
        if not self.full_scale_pa > 0:
            raise ChannelConfigError(f'{where}: full_scale_pa must be > 0')
        if not self.input_max_v > self.input_min_v:
            raise ChannelConfigError(f'{where}: input_max_v must exceed input_min_v')
        if not self.monitor_max_v > self.monitor_min_v:
            raise ChannelConfigError(f'{where}: monitor_max_v must exceed monitor_min_v')


_SCALING_KEYS = {f.name for f in fields(Scaling)}


@dataclass(frozen=True)
class ChannelMap:
    """Backend channel and scaling of each physical channel, in physical order."""

    backend_channel: tuple
    scaling: tuple

    @classmethod
    def default(cls):
        """Return the identity map with ITV3050 scaling on every channel."""
        return cls(tuple(range(CHANNELS)), (Scaling(),) * CHANNELS)

    def __post_init__(self):
        """Check the map covers 12 channels on distinct, non-negative backend channels."""
        if len(self.backend_channel) != CHANNELS or len(self.scaling) != CHANNELS:
            raise ChannelConfigError(f'a channel map needs {CHANNELS} channels')
        if len(set(self.backend_channel)) != CHANNELS or min(self.backend_channel) < 0:
            raise ChannelConfigError(
                f'backend channels must be distinct and >= 0, got {list(self.backend_channel)}')
        for index, scaling in enumerate(self.scaling):
            scaling.check(channel_name(index))
        arr = {name: np.array([getattr(s, name) for s in self.scaling], dtype=float)
               for name in _SCALING_KEYS}
        object.__setattr__(self, '_arr', arr)

    @property
    def size(self):
        """Return the number of backend channels addressed (highest channel + 1)."""
        return max(self.backend_channel) + 1

    def input_fraction(self, pressures_pa):
        """
        Return the fraction of each regulator's full scale asked for, held in 0..1.

        A NaN or inf setpoint raises ValueError: no range check can hold it.
        """
        pressures = np.asarray(pressures_pa, dtype=float)
        bad = np.flatnonzero(~np.isfinite(pressures))
        if bad.size:
            raise ValueError(f'non-finite setpoint for {channel_name(bad[0])}: '
                             f'{pressures[bad[0]]} Pa')
        return np.clip(pressures / self._arr['full_scale_pa'], 0, 1)

    def from_fraction(self, fractions):
        """Return the pressures at ``fractions`` of each regulator's full scale."""
        return np.asarray(fractions, dtype=float) * self._arr['full_scale_pa']

    def to_volts(self, pressures_pa):
        """Return command volts per physical channel, held inside each input range."""
        return self._span('input', self.input_fraction(pressures_pa))

    def from_volts(self, volts):
        """Return the pressure per physical channel that command ``volts`` ask for."""
        return self.from_fraction(self._fraction('input', volts))

    def to_monitor_volts(self, pressures_pa):
        """Return the monitor output volts a regulator shows at ``pressures_pa``."""
        return self._span('monitor', np.asarray(pressures_pa) / self._arr['full_scale_pa'])

    def from_monitor_volts(self, volts):
        """Return pressures per physical channel from monitor output ``volts``."""
        return self.from_fraction(self._fraction('monitor', volts))

    def _span(self, kind, fraction):
        lo, hi = self._arr[f'{kind}_min_v'], self._arr[f'{kind}_max_v']
        return lo + fraction * (hi - lo)

    def _fraction(self, kind, volts):
        lo, hi = self._arr[f'{kind}_min_v'], self._arr[f'{kind}_max_v']
        return (np.asarray(volts, dtype=float) - lo) / (hi - lo)

    def from_backend(self, by_channel):
        """Return values given by backend channel in physical order."""
        return np.asarray(by_channel, dtype=float)[list(self.backend_channel)]


def channel_map_from_dict(doc, where='channel map'):
    """Return the ChannelMap described by ``doc`` (the parsed channels.yaml)."""
    if not isinstance(doc, dict) or not isinstance(doc.get('channels'), list):
        raise ChannelConfigError(f'{where}: expected a mapping with a "channels" list')
    defaults = _scaling(Scaling(), doc.get('defaults') or {}, f'{where}: defaults')
    backend = [None] * CHANNELS
    scaling = [None] * CHANNELS
    for n, entry in enumerate(doc['channels']):
        here = f'{where}: channels[{n}]'
        if not isinstance(entry, dict):
            raise ChannelConfigError(f'{here}: expected a mapping')
        try:
            limb, muscle, channel = (int(entry[k]) for k in ('limb', 'muscle', 'channel'))
        except (KeyError, TypeError, ValueError):
            raise ChannelConfigError(f'{here}: needs integer limb, muscle and channel') from None
        if not (1 <= limb <= LIMBS and 1 <= muscle <= MUSCLES):
            raise ChannelConfigError(f'{here}: limb must be 1..4 and muscle 1..3')
        index = channel_index(limb, muscle)
        if backend[index] is not None:
            raise ChannelConfigError(f'{here}: {channel_name(index)} is mapped twice')
        backend[index] = channel
        rest = {k: v for k, v in entry.items() if k not in ('limb', 'muscle', 'channel')}
        scaling[index] = _scaling(defaults, rest, here)
    missing = [channel_name(i) for i, b in enumerate(backend) if b is None]
    if missing:
        raise ChannelConfigError(f'{where}: no entry for {", ".join(missing)}')
    return ChannelMap(tuple(backend), tuple(scaling))


def channel_map_dict(channel_map):
    """Return ``channel_map`` as channels.yaml has it: defaults, then what differs per channel."""
    defaults = Scaling()
    doc = {'defaults': {f.name: getattr(defaults, f.name) for f in fields(Scaling)},
           'channels': []}
    for index, (channel, scaling) in enumerate(zip(channel_map.backend_channel,
                                                   channel_map.scaling)):
        limb, muscle = divmod(index, MUSCLES)
        entry = {'limb': limb + 1, 'muscle': muscle + 1, 'channel': int(channel)}
        entry.update({f.name: float(getattr(scaling, f.name)) for f in fields(Scaling)
                      if getattr(scaling, f.name) != getattr(defaults, f.name)})
        doc['channels'].append(entry)
    return doc


def load_channel_map(path):
    """Return the ChannelMap in the YAML file at ``path``."""
    try:
        with open(path, encoding='utf-8') as stream:
            doc = yaml.safe_load(stream)
    except OSError as err:
        raise ChannelConfigError(f'cannot read channel map {path}: {err.strerror}') from None
    except yaml.YAMLError as err:
        raise ChannelConfigError(f'channel map {path} is not valid YAML: {err}') from None
    return channel_map_from_dict(doc, str(path))


def _scaling(base, overrides, where):
    unknown = set(overrides) - _SCALING_KEYS
    if unknown:
        raise ChannelConfigError(f'{where}: unknown key(s) {", ".join(sorted(unknown))}')
    try:
        return replace(base, **{k: float(v) for k, v in overrides.items()})
    except (TypeError, ValueError):
        raise ChannelConfigError(f'{where}: scaling values must be numbers') from None
