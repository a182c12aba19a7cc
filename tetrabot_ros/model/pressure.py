"""
Muscle length change to pressure: P = 80 l + 0.5 bar, limited to 0..3 bar (Sec. II).

Gain, offset and limits are parameters (config/tetrabot.yaml); bar here, pascals on
topics (1 bar = 1e5 Pa).
"""

import numpy as np

PA_PER_BAR = 1.0e5


def bar_text(pa):
    """Return pascals ``pa`` as bar for messages, six digits: 300001 Pa is ``3.00001``."""
    return f'{pa / PA_PER_BAR:.6g}'


def pressure_from_lengths(l, gain=80.0, offset=0.5, p_min=0.0, p_max=3.0):  # noqa: E741
    """Return muscle pressures in bar for length changes ``l`` in metres (any shape)."""
    return np.clip(gain * np.asarray(l, dtype=float) + offset, p_min, p_max)


def saturated(l, gain=80.0, offset=0.5, p_min=0.0, p_max=3.0):  # noqa: E741
    """Return a boolean mask of the muscles whose pressure the limits cut off."""
    p = gain * np.asarray(l, dtype=float) + offset
    return (p < p_min) | (p > p_max)


def lengths_from_pressure(p, gain=80.0, offset=0.5):
    """Return the length changes that the (unsaturated) pressures ``p`` in bar command."""
    return (np.asarray(p, dtype=float) - offset) / gain


class PressureMap:
    """
    The pressure map of a :class:`~tetrabot_ros.model.params.ModelParams`, with a saturation count.

    ``saturations`` counts muscles cut off by the limits since construction.
    """

    def __init__(self, params):
        """Take gain, offset and limits from ``params``."""
        self.gain = params.pressure_gain_bar_per_m
        self.offset = params.pressure_offset_bar
        self.p_min = params.pressure_min_bar
        self.p_max = params.pressure_max_bar
        self.saturations = 0
        self.last_saturated = 0

    def __call__(self, l):  # noqa: E741
        """Return pressures in bar for ``l`` and count the saturated muscles."""
        raw = self.gain * np.asarray(l, dtype=float) + self.offset
        p = np.minimum(np.maximum(raw, self.p_min), self.p_max)
        self.last_saturated = int(np.count_nonzero(p != raw))
        self.saturations += self.last_saturated
        return p
