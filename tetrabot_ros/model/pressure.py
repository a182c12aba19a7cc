"""
Muscle length change to pressure: P = 80 l + 0.5 bar, limited to 0..3 bar (Sec. III-A).

Gain, offset and limits are parameters (config/tetrabot.yaml); bar here, pascals on
topics (1 bar = 1e5 Pa).
"""

from __future__ import annotations

from typing import cast, TYPE_CHECKING

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from .kinematics import FloatArray, Floats
    from .params import ModelParams

PA_PER_BAR = 1.0e5


def bar_text(pa: float) -> str:
    """Return pascals ``pa`` as bar for messages, six digits: 300001 Pa is ``3.00001``."""
    return f'{pa / PA_PER_BAR:.6g}'


def unlimited_pressure(l: npt.ArrayLike,  # noqa: E741 (the paper's symbol)
                       gain: float = 80.0, offset: float = 0.5) -> Floats:
    """Return P = gain l + offset [bar] for length changes ``l`` [m], before the limits."""
    raw: Floats = gain * np.asarray(l, dtype=float) + offset
    return raw


def limit_pressure(p: Floats, p_min: float = 0.0, p_max: float = 3.0) -> Floats:
    """Return pressures ``p`` [bar] held in [p_min, p_max] (the paper's 0..3 bar range)."""
    return np.minimum(np.maximum(p, p_min), p_max)


def pressure_from_lengths(l: npt.ArrayLike,  # noqa: E741 (the paper's symbol)
                          gain: float = 80.0, offset: float = 0.5, p_min: float = 0.0,
                          p_max: float = 3.0) -> Floats:
    """Return muscle pressures in bar for length changes ``l`` in metres (any shape)."""
    return limit_pressure(unlimited_pressure(l, gain, offset), p_min, p_max)


def lengths_from_pressure(p: npt.ArrayLike, gain: float = 80.0,
                          offset: float = 0.5) -> Floats:
    """Return the length changes that the (unsaturated) pressures ``p`` in bar command."""
    lengths: Floats = (np.asarray(p, dtype=float) - offset) / gain
    return lengths


class PressureMap:
    """
    The pressure map of a :class:`~tetrabot_ros.model.params.ModelParams`, with a saturation count.

    ``saturations`` counts muscles cut off by the limits since construction.
    """

    def __init__(self, params: ModelParams) -> None:
        """Take gain, offset and limits from ``params``."""
        self.gain = params.pressure_gain_bar_per_m
        self.offset = params.pressure_offset_bar
        self.p_min = params.pressure_min_bar
        self.p_max = params.pressure_max_bar
        self.saturations = 0
        self.last_saturated = 0

    def __call__(self, l: npt.ArrayLike) -> FloatArray:  # noqa: E741
        """Return pressures in bar for ``l`` and count the saturated muscles."""
        raw = unlimited_pressure(l, self.gain, self.offset)
        p = limit_pressure(raw, self.p_min, self.p_max)
        self.last_saturated = int(np.count_nonzero(p != raw))
        self.saturations += self.last_saturated
        return cast('FloatArray', p)   # an array for the arrays the gait passes
