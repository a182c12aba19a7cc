"""
Joystick to gait: sigma from the trimpots, and rho from sigma, eqs (13)-(15).

sigma_x, sigma_y are in [-sigma_max, sigma_max] (0.12); negative sigma_x is left,
positive sigma_y is forward. Eq (14) is used with rho3's factor f(-sigma_x, -D_dz),
the mirror of rho4's f(sigma_x, -D_dz) (as printed, rho3 is about 2v - D_dz straight
ahead), and limited to [0, rho_max] (README, "Where we differ from the paper").
Non-finite inputs are refused (ValueError), never limited into a deflection.
"""

from __future__ import annotations

import math
from typing import Tuple, TYPE_CHECKING, Union

import numpy as np
import numpy.typing as npt

from .gait import GaitCommand, Mode

if TYPE_CHECKING:
    from .kinematics import FloatArray, Floats
    from .params import ModelParams

#: Volts a trimpot may read beyond its span (centre +- span) before a sample is refused.
VOLTAGE_MARGIN_V = 0.25


def f(a: npt.ArrayLike, b: npt.ArrayLike) -> Floats:
    """Return the paper's smooth switch (tanh((a + b) 1e6) + 1) / 2 of eqs (14)-(15)."""
    switch: Floats = 0.5 * (np.tanh(np.add(a, b, dtype=float) * 1e6) + 1.0)
    return switch


def _finite(what: str, value: npt.ArrayLike) -> Union[float, FloatArray]:
    """
    Return ``value`` as a float array; raise ValueError if any element is NaN or inf.

    A Python float (one Joy axis, the hot path) is returned as it is: the same
    number without an array around it.
    """
    if type(value) is float:
        if math.isfinite(value):
            return value
        raise ValueError(f'non-finite {what} {value}')
    arr = np.asarray(value, dtype=float)
    if not np.isfinite(arr).all():
        raise ValueError(f'non-finite {what} {arr.tolist()}')
    return arr


def axis_from_voltage(volts: npt.ArrayLike, centre_v: float = 3.0, span_v: float = 2.0,
                      margin_v: float = VOLTAGE_MARGIN_V) -> Floats:
    """
    Return the axis value (v - centre_v) / span_v of a trimpot voltage, held in [-1, 1].

    Volts up to ``margin_v`` beyond the span are held at full deflection; a voltage
    farther out or not finite (a broken wire, a short) raises ValueError.
    """
    v = np.asarray(volts, dtype=float)
    low, high = centre_v - span_v - margin_v, centre_v + span_v + margin_v
    bad = ~((v >= low) & (v <= high))           # NaN compares False: refused
    if bad.any():
        raise ValueError(f'{float(v[bad].ravel()[0]):g} V is outside {low:g}..{high:g} V '
                         f'(centre {centre_v:g} V +- span {span_v:g} V + margin {margin_v:g} V)')
    axis: Floats = np.clip((v - centre_v) / span_v, -1.0, 1.0)
    return axis


def sigma_from_voltage(volts: npt.ArrayLike, v_min: float = 1.0, v_max: float = 5.0,
                       sigma_max: float = 0.12, margin_v: float = VOLTAGE_MARGIN_V) -> Floats:
    """
    Return sigma for a trimpot voltage: v_min..v_max maps linearly onto -sigma_max..sigma_max.

    Voltages as :func:`axis_from_voltage` takes them (refused beyond ``margin_v``).
    """
    centre, span = 0.5 * (v_min + v_max), 0.5 * (v_max - v_min)
    return sigma_from_axis(axis_from_voltage(volts, centre, span, margin_v), sigma_max)


def sigma_from_axis(axis: npt.ArrayLike, sigma_max: float = 0.12) -> Floats:
    """Return sigma for a normalised axis value, held in [-1, 1]; NaN or inf raise ValueError."""
    value = _finite('axis value', axis)
    if type(value) is float:     # np.clip's result for one number, without the array
        return min(max(value, -1.0), 1.0) * sigma_max
    sigma: Floats = np.clip(value, -1.0, 1.0) * sigma_max
    return sigma


def speed(sigma_x: npt.ArrayLike, sigma_y: npt.ArrayLike) -> Floats:
    """Return v = sqrt(sigma_x^2 + sigma_y^2), eq (13)."""
    v: Floats = np.hypot(sigma_x, sigma_y)
    return v


def rho_from_sigma(sigma_x: npt.ArrayLike, sigma_y: npt.ArrayLike, deadzone: float = 0.01,
                   rho_max: float = 0.12) -> Tuple[Floats, Floats]:
    """
    Return (rho3, rho4), the left and right crawl radii, from eqs (14)-(15) as corrected.

    Straight ahead both are v - D_dz; sigma_x < -D_dz reduces rho3 to v + sigma_x
    (turn left), sigma_x > D_dz reduces rho4 to v - sigma_x (turn right). Results are
    limited to [0, rho_max], so the deadzone gives 0 rather than a reversed gait;
    a non-finite sigma raises ValueError.
    """
    sx = _finite('sigma_x', sigma_x)
    v = speed(sx, _finite('sigma_y', sigma_y))
    D = deadzone
    rho3 = f(sx, v) * (sx + v) * f(-sx, -D) + (v - D) * f(sx, D)
    rho4 = f(-sx, v) * (-sx + v) * f(sx, -D) + (v - D) * f(-sx, D)
    return np.clip(rho3, 0.0, rho_max), np.clip(rho4, 0.0, rho_max)


def command_from_sigma(sigma_x: float, sigma_y: float, deadzone: float = 0.01,
                       rho_max: float = 0.12) -> GaitCommand:
    """
    Return the :class:`GaitCommand` for one joystick position.

    ``|sigma_y|`` beyond the deadzone crawls (forward for sigma_y > 0) with rho3, rho4
    from :func:`rho_from_sigma`; otherwise ``|sigma_x|`` beyond it turns in place
    (left for sigma_x < 0) with rho = v - D_dz; otherwise stop. A non-finite sigma
    raises ValueError.
    """
    sx, sy = float(_finite('sigma_x', sigma_x)), float(_finite('sigma_y', sigma_y))
    if abs(sy) > deadzone:
        rho3, rho4 = rho_from_sigma(sx, sy, deadzone, rho_max)
        mode = Mode.FORWARD if sy > 0.0 else Mode.BACKWARD
        return GaitCommand(mode, float(rho3), float(rho4))
    if abs(sx) > deadzone:
        rho = float(np.clip(speed(sx, sy) - deadzone, 0.0, rho_max))
        return GaitCommand(Mode.TURN_LEFT if sx < 0.0 else Mode.TURN_RIGHT, rho, rho)
    return GaitCommand(Mode.STOP)


def command_from_params(sigma_x: float, sigma_y: float, params: ModelParams) -> GaitCommand:
    """Return :func:`command_from_sigma` with deadzone and rho_max from ``params``."""
    return command_from_sigma(sigma_x, sigma_y, params.deadzone, params.rho_max)
