"""
Muscle length change to pressure: P = 80 l + 0.5 bar, held in 0..3 bar (Sec. III-A).

The paper maps each length change l of eq (1) to P = gain l + offset (the unnumbered
map after eqs (1)-(2)) and limits it to the regulators' 0..3 bar: the ``linear`` map,
whose clipping bends the limb other than commanded (P < 0 bar whenever l < -6.25 mm).
The backbone fixes the limb length (l_1 + l_2 + l_3 = 0), so one of a limb's three
actuated DoF is redundant, the one the paper says is "utilized to achieve independent
stiffness and shape control": the shape follows only the differences of the three
pressures. The ``common_mode`` map (the default) keeps them and shifts the limb's
common mode by the least amount c that brings all three into [p_min, p_max]:

    P_i = gain l_i + offset + c,   c = clip(0, p_min - min_i P, p_max - max_i P)

(zero when no muscle leaves the range: then it is the linear map). When the spread
max_i - min_i exceeds p_max - p_min no shift fits; c is then the middle of the two
bounds (the shift that centres the spread on the range, continuous with the fitting
case) and the pressures are clipped, as the linear map clips. Gain, offset, limits and
the map are parameters (config/tetrabot.yaml); bar here, pascals on topics
(1 bar = 1e5 Pa).
"""

from __future__ import annotations

from typing import cast, Optional, TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from .params import PRESSURE_MAPS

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


def shift_common_mode(p: FloatArray, p_min: float = 0.0, p_max: float = 3.0) -> FloatArray:
    """
    Shift each limb's pressures ``p`` [bar] (..., 3), in place, into [p_min, p_max].

    Adds to each limb the least c that puts its three pressures in range (c = 0 when they
    are), keeping their differences exactly; a limb whose spread exceeds p_max - p_min
    gets the c that centres it on the range (then some muscles stay outside). Returns c,
    shape (..., 1).
    """
    low = p.min(axis=-1, keepdims=True)
    high = p.max(axis=-1, keepdims=True)
    np.subtract(p_min, low, out=low)     # the shift that lifts the lowest to p_min ...
    np.subtract(p_max, high, out=high)   # ... and the one that brings the highest to p_max
    shift = np.maximum(low, 0.0)         # the least |c| in [low, high]: clip(0, low, high)
    np.minimum(shift, high, out=shift)
    if np.less(shift, low).any():        # low > high: no shift fits, take the middle
        bad = shift < low
        shift[bad] = 0.5 * (low[bad] + high[bad])
    p += shift
    return cast('FloatArray', shift)


def pressure_from_lengths(l: npt.ArrayLike,  # noqa: E741 (the paper's symbol)
                          gain: float = 80.0, offset: float = 0.5, p_min: float = 0.0,
                          p_max: float = 3.0, pressure_map: str = 'linear') -> Floats:
    """
    Return muscle pressures in bar for length changes ``l`` in metres.

    ``linear``: any shape; ``common_mode``: shape (..., 3), a limb's three muscles last.
    """
    p = unlimited_pressure(l, gain, offset)
    if pressure_map == 'common_mode':
        p = np.array(p, dtype=float)
        shift_common_mode(p, p_min, p_max)
    elif pressure_map != 'linear':
        raise ValueError(f'pressure_map must be one of {", ".join(PRESSURE_MAPS)}, '
                         f'got {pressure_map!r}')
    return limit_pressure(p, p_min, p_max)


def lengths_from_pressure(p: npt.ArrayLike, gain: float = 80.0,
                          offset: float = 0.5) -> Floats:
    """Return the length changes that the (unsaturated) pressures ``p`` in bar command."""
    lengths: Floats = (np.asarray(p, dtype=float) - offset) / gain
    return lengths


class PressureMap:
    """
    The pressure map of a :class:`~tetrabot_ros.model.params.ModelParams`, with a saturation count.

    ``pressure_map`` (``common_mode`` or ``linear``) picks the map; ``common_mode`` takes
    the lengths in physical order, a limb's three muscles in a row (12 for the robot).
    A muscle is saturated when the limits cut its pressure: under ``linear`` when
    gain l + offset is outside [p_min, p_max], under ``common_mode`` only when it is
    outside after the shift (in a limb whose spread exceeds p_max - p_min), so a
    shifted muscle is not saturated. ``last_saturated`` counts them in the last call,
    ``saturations`` since construction.
    """

    def __init__(self, params: ModelParams) -> None:
        """Take gain, offset, limits and the map from ``params``."""
        self.gain = params.pressure_gain_bar_per_m
        self.offset = params.pressure_offset_bar
        self.p_min = params.pressure_min_bar
        self.p_max = params.pressure_max_bar
        self.common_mode = params.pressure_map == 'common_mode'
        self.saturations = 0
        self.last_saturated = 0

    def __call__(self, l: npt.ArrayLike,  # noqa: E741
                 common: Optional[FloatArray] = None) -> FloatArray:
        """
        Return pressures in bar for ``l`` and count the saturated muscles.

        ``common`` [bar], one per limb, is added to the limb's three pressures before the
        limits (a stiffness change: the differences, so the shape, stay).
        """
        p = np.multiply(l, self.gain, dtype=float)
        p += self.offset
        if common is not None:
            p.reshape(-1, 3)[...] += np.reshape(common, (-1, 1))
        if self.common_mode:
            limbs = p.reshape(-1, 3)
            shift_common_mode(limbs, self.p_min, self.p_max)
        self.last_saturated = 0
        if p.min() < self.p_min or p.max() > self.p_max:
            cut = (p < self.p_min) | (p > self.p_max)
            if self.common_mode:   # a limb that fits is in range but for rounding
                cut.reshape(-1, 3)[np.ptp(limbs, axis=1) <= self.p_max - self.p_min] = False
            self.last_saturated = int(np.count_nonzero(cut))
            self.saturations += self.last_saturated
            np.clip(p, self.p_min, self.p_max, out=p)
        return cast('FloatArray', p)   # an array for the arrays the gait passes
