"""Gaits: directions of motion from the kinematics, continuity, CoG shift, remaps."""

import math

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

from tetrabot_ros.model import kinematics as k
from tetrabot_ros.model.gait import (circular_trajectory, duty_warp, Gait, GaitCommand, Mode,
                                     shaped_path, targets)
from tetrabot_ros.model.joystick import command_from_params
from tetrabot_ros.model.params import load_params
from tetrabot_ros.model.pressure import pressure_from_lengths

P = load_params()
TICKS = int(P.gait_period_ticks)


def tips_in_gait_frame(out, orientation):
    """World (gait-frame) tip of each role, from the output's physical theta, phi."""
    phys = k.robot_centrelines(out.theta, out.phi, P.limb_length, n=2)[:, -1]
    world = phys @ orientation.rotation.T
    return world[[limb - 1 for limb in orientation.limb_of_role]]


def cycle(command, orientation=None, n=4 * TICKS):
    orientation = orientation or k.orientations()[0]
    gait = Gait(P, orientation)
    ts = np.arange(n) * P.tick / 4
    return ts, np.array([tips_in_gait_frame(gait.evaluate(command, t), orientation) for t in ts])


def contact_velocity(tips, role):
    """Tip velocity (robot frame, per unit time step) at the role's lowest point."""
    path = tips[:, role]
    i = int(np.argmin(path[:, 2]))
    return (path[(i + 1) % len(path)] - path[i - 1]) / 2


@pytest.mark.parametrize('mode, sign', [(Mode.FORWARD, -1), (Mode.BACKWARD, 1)])
def test_crawl_strokes_push_the_robot(mode, sign):
    """In ground contact both thruster tips sweep opposite to travel, mirrored in y."""
    _, tips = cycle(GaitCommand(mode, 0.08, 0.08))
    v_left, v_right = contact_velocity(tips, 2), contact_velocity(tips, 3)
    assert np.sign(v_left[0]) == np.sign(v_right[0]) == sign
    assert v_left[0] == pytest.approx(v_right[0]) and v_left[1] == pytest.approx(-v_right[1])
    # both touch down together (a pinniped stroke), the front limb and body stay straight
    assert np.argmin(tips[:, 2, 2]) == np.argmin(tips[:, 3, 2])
    assert np.ptp(tips[:, :2], axis=0).max() < 1e-12


@pytest.mark.parametrize('mode, turn', [(Mode.TURN_LEFT, 1), (Mode.TURN_RIGHT, -1)])
def test_in_place_turn_yaws_the_robot(mode, turn):
    """Limbs 2-4 sweep against the turn at contact: left turns counter-clockwise."""
    _, tips = cycle(GaitCommand(mode, 0.06, 0.06))
    for role in (1, 2, 3):
        v = contact_velocity(tips, role)
        radial = tips[0, role, :2] / np.linalg.norm(tips[0, role, :2])
        ccw = np.array([-radial[1], radial[0]])
        assert np.sign(v[:2] @ ccw) == -turn    # foot pushes back, the body turns
    assert np.ptp(tips[:, 0], axis=0).max() < 1e-12


def test_turning_while_moving_slows_one_side():
    cmd = command_from_params(-0.05, 0.10, P)     # stick forward and left
    assert cmd.mode is Mode.FORWARD and cmd.rho_left < cmd.rho_right
    _, tips = cycle(cmd)
    stroke = np.ptp(tips[:, 2:, 0], axis=0)       # fore-aft sweep of left and right tips
    assert stroke[0] < stroke[1]


def test_stop_is_neutral_and_pressures_follow_the_map():
    gait = Gait(P.replace(pressure_map='linear'))   # the shifted map: test_pressure_map.py
    out = gait.evaluate(GaitCommand(), 0.37)
    assert np.allclose(out.pressures, P.pressure_offset_bar) and not out.phi.any()
    out = gait.evaluate(GaitCommand(Mode.FORWARD, 0.12, 0.12), 0.37)
    expected = pressure_from_lengths(out.lengths.ravel(), P.pressure_gain_bar_per_m,
                                     P.pressure_offset_bar, P.pressure_min_bar, P.pressure_max_bar)
    assert np.array_equal(out.pressures, expected)
    assert out.saturated == np.count_nonzero(
        P.pressure_gain_bar_per_m * out.lengths + P.pressure_offset_bar < P.pressure_min_bar)


def test_cog_shift_above_threshold_leans_body_toward_travel():
    slow = targets(GaitCommand(Mode.FORWARD, 0.05, 0.05), P)[0]
    assert slow[0] == 0.0
    for mode, sign in ((Mode.FORWARD, 1), (Mode.BACKWARD, -1)):
        gait = Gait(P)
        out = gait.evaluate(GaitCommand(mode, 0.11, 0.11), 0.2)
        tip = k.robot_centrelines(out.theta, out.phi, P.limb_length, n=2)[0, -1]
        assert np.sign(tip[0]) == sign and abs(tip[1]) < 1e-12
        assert math.hypot(tip[0], tip[1]) == pytest.approx(P.cog_shift_rho)
    off = load_params(cog_shift_threshold=0.115)
    assert targets(GaitCommand(Mode.FORWARD, 0.11, 0.11), off)[0][0] == 0.0


def test_default_step_bound_admits_the_fastest_steady_gait():
    # a muscle's length swings with amplitude r phi; at 2 pi / tau per tick its pressure
    # moves at most gain r phi 2 pi / tau per tick: 0.072 bar at rho_max (docs/model.md) on the
    # paper's map; the common-mode shift (the default) moves up to sqrt(3) times faster,
    # 0.126 bar, above max_step_bar (test_pressure_map.py, docs/model.md)
    phi = k.phi_from_radius(P.rho_max, P.limb_length)
    bound = (P.pressure_gain_bar_per_m * P.muscle_radius * phi * 2.0 * math.pi /
             P.gait_period_ticks)
    assert bound == pytest.approx(0.072, abs=5e-4)
    assert bound < P.max_step_bar
    gait = Gait(P.replace(pressure_map='linear'))
    out = np.array([gait.evaluate(GaitCommand(Mode.FORWARD, P.rho_max, P.rho_max), t).pressures
                    for t in np.arange(TICKS + 1) * P.tick])
    assert np.abs(np.diff(out, axis=0)).max() <= bound + 1e-9


def test_circular_trajectory_is_eq_12():
    rho, tau = 0.1, 2.0
    x, y = circular_trajectory(rho, 0.0, tau)
    assert (x, y) == (-rho, 0.0)                      # x = -rho cos(0), y = rho sin(0)
    x, y = circular_trajectory(rho, tau / 4, tau, beta=math.pi / 2)
    assert (x, y) == pytest.approx((rho, 0.0), abs=1e-15)
    x, y = circular_trajectory(rho, tau / 4, tau, s=-1.0)
    assert (x, y) == pytest.approx((0.0, rho), abs=1e-15)
    x, y = circular_trajectory(rho, 0.3, tau, s=-1.0, beta=0.0)
    assert x == pytest.approx(rho * math.cos(2 * math.pi * 0.3 / tau))  # s = -1 flips x
    still = [circular_trajectory(rho, t, tau, beta=math.pi, spin=0.0) for t in (0.0, 0.7)]
    assert still[0] == still[1] == pytest.approx((rho, 0.0), abs=1e-15)
    xs, ys = circular_trajectory(np.array([0.0, rho]), 0.0, tau, np.array([1.0, -1.0]))
    assert np.array_equal(xs, [-0.0, rho]) and np.array_equal(ys, [0.0, 0.0])


def test_gait_targets_are_eq_12_through_the_ik():
    gait = Gait(P)
    command = GaitCommand(Mode.FORWARD, 0.08, 0.06)
    o = k.orientations()[0]
    for t in np.arange(0, TICKS, 7) * P.tick:
        out = gait.evaluate(command, t)
        for role, (rho, (s, beta, spin)) in enumerate(targets(command, P)[2:], start=2):
            x, y = circular_trajectory(rho, t, P.period, s, beta, spin)
            theta, phi = k.limb_ik(x, y, P.limb_length)
            limb = o.limb_of_role[role] - 1
            assert out.theta[limb] == pytest.approx(k.wrap_angle(theta - o.psi[role]),
                                                    abs=1e-12)
            assert out.phi[limb] == pytest.approx(phi, abs=1e-12)


sigma = st.floats(-0.12, 0.12)
joystick_sequences = st.lists(st.tuples(sigma, sigma, st.integers(1, 150)), min_size=1,
                              max_size=12)


def run_sequence(params, sequence, remaps):
    """Step a Gait of ``params`` through joystick ``sequence`` with ``remaps``; check each tick."""
    gait = Gait(params)
    last = None
    tick = 0
    remap_at = {i * 97 + 13: k.orientations()[r] for i, r in enumerate(remaps)}
    for sx, sy, hold in sequence:
        command = command_from_params(sx, sy, params)
        for _ in range(hold):
            if tick in remap_at:
                gait.set_orientation(remap_at[tick])
            out = gait.step(tick * params.tick, command)
            assert np.all(np.isfinite(out.pressures))
            assert np.all((out.pressures >= params.pressure_min_bar) &
                          (out.pressures <= params.pressure_max_bar))
            if last is not None:
                assert np.abs(out.pressures - last).max() <= params.max_step_bar + 1e-12
            last = out.pressures
            tick += 1
    return gait


@given(joystick_sequences, st.lists(st.integers(0, 11), max_size=3))
@settings(max_examples=60, deadline=None)
def test_pressures_stay_continuous_through_any_joystick_sequence(sequence, remaps):
    """
    No muscle steps more than max_step_bar per tick, on the default (common-mode) map.

    There the limiter may act: the shift moves a muscle up to sqrt(3) gain r phi 2 pi / tau
    per tick, above max_step_bar from rho ~0.1 m at tau 100, and a little lower while a
    stroke starts (found: rho 0.095 m, 2 muscle-ticks).
    """
    run_sequence(P, sequence, remaps)


@given(joystick_sequences, st.lists(st.integers(0, 11), max_size=3))
@settings(max_examples=60, deadline=None)
def test_on_the_linear_map_the_ramps_alone_keep_the_pressures_continuous(sequence, remaps):
    """The paper's map: no muscle steps more than max_step_bar, and the limiter never acts."""
    assert run_sequence(P.replace(pressure_map='linear'), sequence, remaps).limited_total == 0


def test_limiter_holds_back_a_step_that_the_ramps_would_not_prevent():
    fast = load_params(rho_rate=50.0, max_step_bar=0.05)
    gait = Gait(fast)
    last = gait.step(0.0, GaitCommand()).pressures
    limited = []
    for t in range(1, 6):
        out = gait.step(t * fast.tick, GaitCommand(Mode.FORWARD, 0.12, 0.12))
        assert np.abs(out.pressures - last).max() <= 0.05 + 1e-12
        limited.append(out.limited)
        last = out.pressures
    assert max(limited) > 0 and gait.limited_total == sum(limited)


def test_gait_switch_passes_through_neutral():
    gait = Gait(P)
    t = 0
    for _ in range(200):
        gait.step(t * P.tick, GaitCommand(Mode.FORWARD, 0.1, 0.1))
        t += 1
    seen_neutral = False
    modes = []
    for _ in range(300):
        out = gait.step(t * P.tick, GaitCommand(Mode.BACKWARD, 0.1, 0.1))
        modes.append(out.mode)
        seen_neutral |= not out.rho[2:].any()
        t += 1
    assert seen_neutral and modes[0] is Mode.FORWARD and modes[-1] is Mode.BACKWARD
    assert out.rho[2] == pytest.approx(0.1)


@pytest.mark.parametrize('index', range(12))
def test_remapped_gait_moves_the_robot_like_the_canonical_one(index):
    o = k.orientations()[index]
    for cmd in (GaitCommand(Mode.FORWARD, 0.1, 0.07), GaitCommand(Mode.TURN_RIGHT, 0.05, 0.05)):
        _, canonical = cycle(cmd, n=TICKS)
        _, remapped = cycle(cmd, o, n=TICKS)
        assert np.allclose(remapped, canonical, atol=1e-12)


def test_runtime_remap_ramps_to_neutral_then_runs_in_the_new_orientation():
    gait = Gait(P)
    cmd = GaitCommand(Mode.FORWARD, 0.1, 0.1)
    for t in range(150):
        gait.step(t * P.tick, cmd)
    target = k.orientation_for(3, 4)
    gait.set_orientation(target)
    assert gait.remapping
    neutral_at = None
    for t in range(150, 400):
        out = gait.step(t * P.tick, cmd)
        if neutral_at is None and gait.orientation is target:
            neutral_at = t
            assert np.allclose(out.pressures, P.pressure_offset_bar)
    assert neutral_at is not None and not gait.remapping
    assert np.allclose(tips_in_gait_frame(out, target),
                       tips_in_gait_frame(Gait(P).evaluate(cmd, 399 * P.tick),
                                          k.orientations()[0]), atol=1e-12)


def test_gait_command_refuses_bad_radii():
    with pytest.raises(ValueError):
        GaitCommand(Mode.FORWARD, float('nan'), 0.0)
    with pytest.raises(ValueError):
        GaitCommand(Mode.FORWARD, -0.1, 0.0)


# --- the shaped profile ---------------------------------------------------------------------
#: A shaped gait far from the paper's: every design parameter off its neutral value.
SHAPED = P.replace(gait_profile='shaped', shaped_tau_forward_ticks=80.0,
                   shaped_tau_backward_ticks=150.0, shaped_tau_turn_ticks=120.0,
                   shaped_beta=0.7, shaped_beta_right=0.4, shaped_beta_turn=-1.0,
                   shaped_beta_turn_step=2.0, shaped_press=0.3, shaped_lift=0.7,
                   shaped_stroke=1.3, shaped_duty=0.62, shaped_lean_forward_rho=0.03,
                   shaped_lean_backward_rho=-0.02, shaped_stiffness_bar=0.4,
                   shaped_stiffness_stance_bar=-0.3, shaped_curve_steer=0.8, shaped_lead_s=0.05,
                   shaped_lag_s=0.08)


def test_the_paper_profile_is_the_default_and_ignores_the_shaped_parameters():
    assert P.gait_profile == 'paper'
    other = SHAPED.replace(gait_profile='paper')
    for mode in Mode:
        command = GaitCommand(mode, 0.1, 0.06)
        for t in np.arange(0.0, 1.0, 0.07):
            assert np.array_equal(Gait(P).evaluate(command, t).pressures,
                                  Gait(other).evaluate(command, t).pressures)


@pytest.mark.parametrize('mode', [Mode.FORWARD, Mode.BACKWARD, Mode.TURN_LEFT, Mode.STOP])
def test_the_neutral_shaped_profile_is_the_papers_circle(mode):
    """With press 0, lift 1, stroke 1, duty 0.5, no lean, stiffness or lead: eq (12) itself."""
    shaped = P.replace(gait_profile='shaped', cog_shift_rho=0.0)
    paper = P.replace(cog_shift_rho=0.0)
    command = GaitCommand(mode, 0.08, 0.08)
    for t in np.arange(0.0, 1.0, 0.05):
        np.testing.assert_allclose(Gait(shaped).evaluate(command, t).pressures,
                                   Gait(paper).evaluate(command, t).pressures, atol=1e-12)


def test_shaped_path_duty_and_mirror():
    warp = duty_warp(0.62)
    psi = np.linspace(-math.pi, math.pi, 100001)
    x, y = shaped_path(1.0, psi, 0.2, 0.8, 1.3, warp)
    assert np.mean(x > 0.2) == pytest.approx(0.62, abs=1e-3)    # stance: the lower half
    x2, y2 = shaped_path(1.0, -psi, 0.2, 0.8, 1.3, warp)
    np.testing.assert_allclose((x2, y2), (x, -y), atol=1e-15)    # mirror = run backward
    assert duty_warp(0.5) == 0.0 and abs(duty_warp(0.3)) < 1.0


@pytest.mark.parametrize('mode, sign', [(Mode.FORWARD, -1), (Mode.BACKWARD, 1)])
def test_shaped_crawl_strokes_push_the_robot(mode, sign):
    gait = Gait(SHAPED.replace(shaped_beta_right=0.0))
    ts = np.arange(4 * 150) * P.tick / 4
    tips = np.array([tips_in_gait_frame(gait.evaluate(GaitCommand(mode, 0.08, 0.08), t),
                                        k.orientations()[0]) for t in ts])
    v_left, v_right = contact_velocity(tips, 2), contact_velocity(tips, 3)
    assert np.sign(v_left[0]) == np.sign(v_right[0]) == sign
    assert v_left[0] == pytest.approx(v_right[0]) and v_left[1] == pytest.approx(-v_right[1])


def test_shaped_mirrors_start_alike():
    """turn_right is turn_left mirrored from its first tick, forward and backward alike."""
    for a, b in ((Mode.TURN_LEFT, Mode.TURN_RIGHT), (Mode.FORWARD, Mode.BACKWARD)):
        params = SHAPED.replace(shaped_beta_right=0.0, shaped_tau_backward_ticks=80.0,
                                shaped_lean_backward_rho=0.03)
        gait_a, gait_b = Gait(params), Gait(params)
        for i in range(300):
            out_a = gait_a.step(3.37 + i * P.tick, GaitCommand(a, 0.08, 0.08))
            out_b = gait_b.step(3.37 + i * P.tick, GaitCommand(b, 0.08, 0.08))
            if a is Mode.TURN_LEFT:   # limbs 3, 4 swap; theta mirrored in their frames
                assert out_a.phi[[0, 1, 2, 3]] == pytest.approx(out_b.phi[[0, 1, 3, 2]])
            else:   # the stroke reversed: the same phi, theta mirrored in y
                assert out_a.phi == pytest.approx(out_b.phi)


def test_shaped_curves_steer_with_the_front_limb_on_the_turns_path():
    """Turning while moving, the front limb turns toward the slower side (reversed backward)."""
    turn_left = targets(GaitCommand(Mode.TURN_LEFT, 0.05, 0.05), SHAPED)[1][1]
    turn_right = targets(GaitCommand(Mode.TURN_RIGHT, 0.05, 0.05), SHAPED)[1][1]
    for mode, left_slower, pattern in ((Mode.FORWARD, True, turn_left),
                                       (Mode.FORWARD, False, turn_right),
                                       (Mode.BACKWARD, True, turn_right),
                                       (Mode.BACKWARD, False, turn_left)):
        rho3, rho4 = (0.04, 0.1) if left_slower else (0.1, 0.04)
        front = targets(GaitCommand(mode, rho3, rho4), SHAPED)[1]
        assert front == (pytest.approx(0.8 * 0.06), pattern)
    hard = SHAPED.replace(shaped_curve_steer=3.0)
    assert targets(GaitCommand(Mode.FORWARD, 0.0, 1.0), hard)[1][0] == SHAPED.rho_max
    assert targets(GaitCommand(Mode.FORWARD, 0.07, 0.07), SHAPED)[1] == (0.0, None)
    off = SHAPED.replace(shaped_curve_steer=0.0)
    assert targets(GaitCommand(Mode.FORWARD, 0.04, 0.1), off)[1] == (0.0, None)


def test_shaped_rest_is_the_straight_limb_at_any_phase():
    gait = Gait(SHAPED)
    rest = Gait(P).evaluate(GaitCommand(), 0.0).pressures
    for t in np.arange(0.0, 2.0, 0.13):
        assert np.array_equal(gait.step(t, GaitCommand()).pressures, rest)


@given(joystick_sequences, st.lists(st.integers(0, 11), max_size=3))
@settings(max_examples=40, deadline=None)
def test_shaped_pressures_stay_continuous_through_any_joystick_sequence(sequence, remaps):
    """The shaped profile keeps every muscle within max_step_bar per tick, in range."""
    run_sequence(SHAPED, sequence, remaps)


@given(joystick_sequences)
@settings(max_examples=30, deadline=None)
def test_shaped_ramps_alone_keep_mode_changes_continuous(sequence):
    """Without the lag compensation (a derivative) the limiter never acts on the linear map."""
    params = SHAPED.replace(pressure_map='linear', shaped_lag_s=0.0,
                            shaped_tau_forward_ticks=150.0,
                            shaped_tau_turn_ticks=150.0, shaped_stiffness_bar=0.0,
                            shaped_stiffness_stance_bar=0.0)
    assert run_sequence(params, sequence, []).limited_total == 0
