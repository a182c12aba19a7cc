"""Joystick map, eqs (13)-(15) as corrected (docs/model.md, "Where we differ from the paper")."""

import math

from hypothesis import given, strategies as st
import numpy as np
import pytest

from tetrabot_ros.model.gait import Mode
from tetrabot_ros.model.joystick import (axis_from_voltage, command_from_sigma, f, rho_from_sigma,
                                         sigma_from_axis, sigma_from_voltage, speed)

D = 0.01
sigma = st.floats(-0.12, 0.12)


def test_voltage_and_axis_scaling():
    assert sigma_from_voltage(3.0) == 0.0
    assert sigma_from_voltage(5.0) == pytest.approx(0.12)
    assert sigma_from_voltage(1.0) == pytest.approx(-0.12)
    assert sigma_from_voltage(5.2) == pytest.approx(0.12)          # limited within the margin
    assert np.allclose(sigma_from_voltage([2.0, 4.0]), [-0.06, 0.06])
    assert sigma_from_axis(-2.0) == pytest.approx(-0.12)
    assert sigma_from_axis(0.5, sigma_max=0.1) == pytest.approx(0.05)


@pytest.mark.parametrize('volts', [math.nan, math.inf, 6.0, 0.5, [3.0, math.nan]])
def test_voltage_beyond_the_span_and_margin_or_nan_is_refused(volts):
    """A NaN voltage once became full deflection (max(-1, min(1, nan)) is 1)."""
    with pytest.raises(ValueError, match='outside 0.75..5.25 V'):
        sigma_from_voltage(volts)
    with pytest.raises(ValueError, match='outside 0.75..5.25 V'):
        axis_from_voltage(volts)
    assert axis_from_voltage(5.2) == 1.0 and axis_from_voltage(0.8) == -1.0
    assert axis_from_voltage(4.0, centre_v=2.5, span_v=1.0, margin_v=0.5) == 1.0


@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf])
def test_non_finite_axis_and_sigma_are_refused_not_limited(bad):
    """np.clip lets NaN through and turns inf into full deflection: both are refused."""
    with pytest.raises(ValueError, match='non-finite axis'):
        sigma_from_axis(bad)
    with pytest.raises(ValueError, match='non-finite axis'):
        sigma_from_axis([0.0, bad])
    for sx, sy in ((bad, 0.1), (0.1, bad), (bad, 0.0), (0.0, bad)):
        with pytest.raises(ValueError, match='non-finite sigma'):
            command_from_sigma(sx, sy, D)
        with pytest.raises(ValueError, match='non-finite sigma'):
            rho_from_sigma(sx, sy, D)


def test_switch_function():
    assert f(1.0, 0.0) == pytest.approx(1.0) and f(-1.0, 0.0) == pytest.approx(0.0)
    assert f(0.01, -0.01) == pytest.approx(0.5)


def test_straight_ahead_both_sides_equal():
    rho3, rho4 = rho_from_sigma(0.0, 0.1, D)
    assert rho3 == pytest.approx(0.09) and rho4 == pytest.approx(0.09)


def test_corrected_rho3_has_no_double_speed():
    """The printed eq (14) gives rho3 about 2v - D_dz here (design 2.2)."""
    rho3, rho4 = rho_from_sigma(0.0, 0.1, D)
    v = 0.1
    printed = f(0.0, v) * (0.0 + v) * f(-0.0, D) + (v - D) * f(0.0, D)
    assert printed == pytest.approx(0.19) and rho3 == pytest.approx(rho4)


def test_turning_reduces_one_side():
    rho3, rho4 = rho_from_sigma(-0.05, 0.1, D)                     # left
    v = speed(-0.05, 0.1)
    assert rho3 == pytest.approx(v - 0.05) and rho4 == pytest.approx(v - D)
    rho3, rho4 = rho_from_sigma(0.05, 0.1, D)                      # right
    assert rho4 == pytest.approx(v - 0.05) and rho3 == pytest.approx(v - D)


@given(sigma, sigma)
def test_rho_is_limited_and_never_negative(sx, sy):
    rho3, rho4 = rho_from_sigma(sx, sy, D, rho_max=0.12)
    assert 0.0 <= rho3 <= 0.12 and 0.0 <= rho4 <= 0.12


@given(st.floats(-0.12, 0.12), st.floats(0.02, 0.12))
def test_rho_is_continuous_across_the_x_deadzone_edges(sy, eps_scale):
    for edge in (-D, D):
        a = rho_from_sigma(edge - 1e-9, sy, D)
        b = rho_from_sigma(edge + 1e-9, sy, D)
        assert np.allclose(a, b, atol=1e-6)


def test_vectorised():
    sx = np.linspace(-0.12, 0.12, 7)
    rho3, rho4 = rho_from_sigma(sx, 0.05)
    assert rho3.shape == rho4.shape == (7,)
    assert np.allclose(rho3, rho4[::-1])                           # mirror symmetry


@pytest.mark.parametrize('sx, sy, mode', [
    (0.0, 0.0, Mode.STOP), (0.005, -0.009, Mode.STOP),
    (0.0, 0.1, Mode.FORWARD), (0.05, -0.1, Mode.BACKWARD),
    (-0.1, 0.005, Mode.TURN_LEFT), (0.1, 0.0, Mode.TURN_RIGHT),
])
def test_command_modes(sx, sy, mode):
    cmd = command_from_sigma(sx, sy, D)
    assert cmd.mode is mode
    if mode is Mode.STOP:
        assert cmd.rho_left == cmd.rho_right == 0.0
    if mode in (Mode.TURN_LEFT, Mode.TURN_RIGHT):
        assert cmd.rho_left == pytest.approx(speed(sx, sy) - D)


def test_full_deflection_is_capped_at_rho_max():
    cmd = command_from_sigma(0.12, 0.12, D, rho_max=0.12)
    assert cmd.rho_left == pytest.approx(0.12)                     # v - D = 0.16 > 0.12
    assert cmd.rho_right == pytest.approx(0.12 * np.sqrt(2) - 0.12)
