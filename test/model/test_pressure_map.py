"""The common-mode pressure map (the default) against the paper's linear map."""

import math

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest
from tetrabot_ros.model import kinematics as k
from tetrabot_ros.model.gait import Gait, GaitCommand, Mode
from tetrabot_ros.model.params import load_params, ParamError
from tetrabot_ros.model.pressure import (limit_pressure, pressure_from_lengths, PressureMap,
                                         shift_common_mode, unlimited_pressure)

P = load_params()
LINEAR = P.replace(pressure_map='linear')
lengths12 = st.lists(st.floats(-0.03, 0.03), min_size=12, max_size=12).map(np.array)


def test_common_mode_is_the_default():
    assert P.pressure_map == 'common_mode'


@settings(max_examples=300, deadline=None)
@given(lengths12)
def test_shift_keeps_each_limbs_differences_and_the_range(l):  # noqa: E741
    p = PressureMap(P)(l).reshape(4, 3)
    raw = unlimited_pressure(l).reshape(4, 3)
    fits = np.ptp(raw, axis=1) <= P.pressure_max_bar - P.pressure_min_bar
    assert np.all((p >= P.pressure_min_bar) & (p <= P.pressure_max_bar))
    # a limb that fits keeps its differences (the shape, eq 2) to rounding
    diff = (p - p[:, :1]) - (raw - raw[:, :1])
    assert np.abs(diff[fits]).max(initial=0.0) < 1e-12
    # so the differential lengths (P - mean P) / gain give the commanded tip (eqs 2, 4-6)
    shape = (p - p.mean(1, keepdims=True)) / P.pressure_gain_bar_per_m
    want = l.reshape(4, 3) - l.reshape(4, 3).mean(1, keepdims=True)
    assert np.allclose(tip(shape)[fits], tip(want)[fits], atol=1e-9)


def tip(lengths):
    """Return the limb tips (eqs 2, 4-6) of length changes (..., 3)."""
    return k.limb_point(*k.config_from_lengths(lengths, P.muscle_radius), P.limb_length)


@settings(max_examples=300, deadline=None)
@given(lengths12)
def test_the_shift_is_the_least_that_fits(l):  # noqa: E741
    raw = unlimited_pressure(l).reshape(4, 3)
    shifted = raw.copy()
    c = shift_common_mode(shifted)[:, 0]
    for limb, shift in zip(raw, c):
        if np.ptp(limb) > 3.0:
            continue
        # any smaller |shift| leaves a muscle out of range; zero if none is
        inside = np.all((limb >= 0.0) & (limb <= 3.0))
        assert (shift == 0.0) == inside
        if not inside:
            smaller = limb + shift * (1.0 - 1e-6)
            assert np.any((smaller < 0.0) | (smaller > 3.0))


def test_identity_when_no_muscle_clips():
    l = np.random.default_rng(1).uniform(-0.006, 0.03, 12)  # noqa: E741
    assert np.array_equal(PressureMap(P)(l), PressureMap(LINEAR)(l))
    assert np.array_equal(PressureMap(P)(l), unlimited_pressure(l))


def test_a_limb_that_clips_is_lifted_exactly_out_of_it():
    l = np.array([-0.01, 0.004, 0.006] * 4)  # noqa: E741  raw -0.3, 0.82, 0.98 bar
    pm = PressureMap(P)
    p = pm(l)
    assert np.allclose(p[:3], [0.0, 1.12, 1.28])
    assert pm.last_saturated == 0 and pm.saturations == 0
    high = PressureMap(P)(np.array([0.01, 0.02, 0.035]))  # raw 1.3, 2.1, 3.3: down by 0.3
    assert np.allclose(high, [1.0, 1.8, 3.0])


def test_linear_option_is_the_old_map_bit_for_bit():
    rng = np.random.default_rng(7)
    pm = PressureMap(LINEAR)
    count = 0
    for l in rng.uniform(-0.04, 0.04, (200, 12)):  # noqa: E741
        raw = P.pressure_gain_bar_per_m * np.asarray(l, dtype=float) + P.pressure_offset_bar
        old = np.minimum(np.maximum(raw, P.pressure_min_bar), P.pressure_max_bar)
        assert np.array_equal(pm(l), old)
        assert pm.last_saturated == np.count_nonzero(old != raw)
        count += pm.last_saturated
    assert pm.saturations == count > 0
    assert np.array_equal(pressure_from_lengths(l), limit_pressure(unlimited_pressure(l)))


def test_saturated_counts_only_the_muscles_no_shift_can_fit():
    # spread 0.05 m * 80 = 4 bar > 3 bar: no shift fits; the spread is centred, both ends cut
    l = np.array([-0.025, 0.0, 0.025, -0.01, 0.0, 0.01])  # noqa: E741
    pm = PressureMap(P)
    p = pm(l)
    assert np.allclose(p, [0.0, 1.5, 3.0, 0.0, 0.8, 1.6])   # limb 2 lifted by 0.3, unclipped
    assert pm.last_saturated == 2 and pm.saturations == 2
    assert np.array_equal(p, pressure_from_lengths(l.reshape(2, 3), pressure_map='common_mode')
                          .ravel())
    pm(np.zeros(3))
    assert pm.last_saturated == 0 and pm.saturations == 2


def test_the_shift_is_continuous_where_the_spread_stops_fitting():
    spreads = np.linspace(0.0375 - 1e-6, 0.0375 + 1e-6, 11)   # 3 bar / 80 bar/m
    p = np.array([PressureMap(P)(np.array([-s, 0.0, 0.0]) + 0.02) for s in spreads])
    assert np.abs(np.diff(p, axis=0)).max() < 1e-3


def test_the_default_gait_does_not_saturate_up_to_rho_max():
    """Forward rho 0.08 clips 726 muscle-ticks in 5 s on the linear map, none shifted."""
    for params, expected in ((LINEAR, 726), (P, 0)):
        gait = Gait(params)
        sat = sum(gait.step(i * P.tick, GaitCommand(Mode.FORWARD, 0.08, 0.08)).saturated
                  for i in range(500))
        assert sat == expected
    gait = Gait(P)
    for t in np.arange(2 * int(P.gait_period_ticks)) * P.tick:
        for mode in (Mode.FORWARD, Mode.TURN_LEFT):
            out = gait.evaluate(GaitCommand(mode, P.rho_max, P.rho_max), t)
            assert out.saturated == 0
            assert np.array_equal(out.pressures, pressure_from_lengths(
                out.lengths, pressure_map='common_mode').ravel())
            theta, phi = k.config_from_lengths(
                (out.pressures.reshape(4, 3) - out.pressures.reshape(4, 3).mean(1)[:, None]) /
                P.pressure_gain_bar_per_m, P.muscle_radius)
            assert np.allclose(phi, out.phi, atol=1e-9)


def test_shifted_pressures_move_up_to_sqrt3_times_faster():
    """
    The step bound of the shift: sqrt(3) gain r phi 2 pi / tau per tick at rho_max.

    The lowest muscle is held at p_min while theta turns, so the others move by the
    difference of two cosines 120 degrees apart; at rho_max and tau 100 that is 0.126
    bar per tick, above max_step_bar 0.1 (docs/model.md, "Where we differ from the paper").
    """
    phi = k.phi_from_radius(P.rho_max, P.limb_length)
    bound = (math.sqrt(3.0) * P.pressure_gain_bar_per_m * P.muscle_radius * phi * 2.0 *
             math.pi / P.gait_period_ticks)
    gait = Gait(P)
    out = np.array([gait.evaluate(GaitCommand(Mode.FORWARD, P.rho_max, P.rho_max), t).pressures
                    for t in np.arange(4 * int(P.gait_period_ticks) + 1) * P.tick / 4])
    step = 4 * np.abs(np.diff(out, axis=0)).max()
    assert step == pytest.approx(bound, rel=0.01)
    assert bound == pytest.approx(0.1255, abs=5e-4)


@pytest.mark.parametrize('value', ['Linear', 'shift', '', 3.0])
def test_a_bad_pressure_map_says_what_to_write(value):
    with pytest.raises(ParamError, match="'pressure_map' must be one of common_mode, linear"):
        load_params(pressure_map=value)


def test_a_limb_that_fits_is_not_counted_for_rounding():
    # (0.2 - m) + m is 0.2 - 1 ulp for this m: the shifted muscle is clipped, not saturated
    params = P.replace(pressure_min_bar=0.2)
    raw = np.array([-1.5263789868078006, 0.5, 1.0])
    assert (0.2 - raw[0]) + raw[0] < 0.2
    pm = PressureMap(params)
    p = pm((raw - P.pressure_offset_bar) / P.pressure_gain_bar_per_m)
    assert p.min() == 0.2 and pm.last_saturated == 0
