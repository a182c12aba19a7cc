"""The heading hold of straight crawls (model/heading.py): yaw, latch, ferry, steer."""

import math

import pytest
from tetrabot_ros.model.gait import GaitCommand, Mode
from tetrabot_ros.model.heading import HeadingHold, MAX_GAP_S
from tetrabot_ros.model.params import load_params

UP = (0.0, 0.0, 1.0)
FORWARD = GaitCommand(Mode.FORWARD, 0.08, 0.08)
BACKWARD = GaitCommand(Mode.BACKWARD, 0.08, 0.08)


def held(**gains):
    return HeadingHold(load_params(**gains))


def spin(hold, rate, seconds, t0=0.0, up=UP, dt=0.01):
    """Feed ``rate`` [rad/s] about z for ``seconds``; return the time reached."""
    n = int(round(seconds / dt))
    for k in range(n + 1):
        hold.update((0.0, 0.0, rate), up, t0 + k * dt)
    return t0 + n * dt


def test_off_by_default_the_command_passes_unchanged():
    hold = HeadingHold(load_params())
    spin(hold, 0.3, 1.0)
    assert not hold.enabled
    assert hold.apply(FORWARD, UP) == FORWARD and hold.steer == 0.0


def test_yaw_is_the_gyro_about_up_integrated():
    hold = held(heading_hold_gain=1.0)
    spin(hold, 0.25, 2.0)
    assert hold.psi == pytest.approx(0.5, abs=1e-12)
    # a rate about an axis normal to up turns nothing: only its projection counts
    tilted = held(heading_hold_gain=1.0)
    up = (0.0, math.sin(0.3), math.cos(0.3))
    for k in range(101):
        tilted.update((0.0, 0.0, 1.0), up, 0.01 * k)
    assert tilted.psi == pytest.approx(math.cos(0.3), abs=1e-12)


def test_forward_steers_back_to_the_start_heading_by_slowing_one_side():
    hold = held(heading_hold_gain=2.0)
    t = spin(hold, 0.0, 0.1)
    assert hold.apply(FORWARD, UP) == FORWARD          # latched at the start: no error
    spin(hold, 0.1, 1.0, t)                           # turned 0.1 rad left
    out = hold.apply(FORWARD, UP)
    assert hold.steer == pytest.approx(0.2, abs=1e-9)
    # a faster left limb and a slower right one: a curve to the right (the operator's lever)
    assert out.rho_left == pytest.approx(1.2 * FORWARD.rho_left, abs=1e-12)
    assert out.rho_right == pytest.approx(0.8 * FORWARD.rho_right, abs=1e-12)


def test_backward_steers_with_the_other_side():
    hold = held(heading_hold_gain_backward=2.0)
    t = spin(hold, 0.0, 0.1)
    hold.apply(BACKWARD, UP)
    spin(hold, 0.1, 1.0, t)
    out = hold.apply(BACKWARD, UP)
    assert hold.steer == pytest.approx(-0.2, abs=1e-9)
    assert out.rho_right == pytest.approx(1.2 * BACKWARD.rho_right, abs=1e-12)
    assert out.rho_left == pytest.approx(0.8 * BACKWARD.rho_left, abs=1e-12)
    # the forward gain does not act backward
    other = held(heading_hold_gain=2.0)
    spin(other, 0.1, 1.0)
    assert other.apply(BACKWARD, UP) == BACKWARD


def test_the_ferry_aims_uphill_by_the_side_slope_and_the_steer_is_bounded():
    hold = held(heading_hold_gain=2.0, heading_ferry=5.0, heading_max_steer=0.5)
    spin(hold, 0.0, 0.1)
    side = math.sin(math.radians(1.0))                # falls to the right: uphill left
    out = hold.apply(FORWARD, (0.0, side, math.cos(math.radians(1.0))))
    assert hold.psi_ref == pytest.approx(5.0 * side, abs=1e-12)
    assert hold.steer == pytest.approx(-2.0 * 5.0 * side, abs=1e-9)   # turn left
    assert out.rho_left == pytest.approx((1.0 - 10.0 * side) * 0.08, abs=1e-12)
    assert out.rho_right == pytest.approx((1.0 + 10.0 * side) * 0.08, abs=1e-12)
    steep = held(heading_hold_gain=2.0, heading_ferry=20.0, heading_max_steer=0.5)
    spin(steep, 0.0, 0.1)
    out = steep.apply(GaitCommand(Mode.FORWARD, 0.1, 0.1), (0.0, 0.1, 0.99))
    assert steep.steer == -0.5
    # the right limb at rho_max, the left lower by the whole difference 2 d rho
    assert out.rho_right == pytest.approx(0.12, abs=1e-12)
    assert out.rho_left == pytest.approx(0.02, abs=1e-12)


def test_the_latch_lasts_while_the_straight_mode_does():
    hold = held(heading_hold_gain=2.0)
    t = spin(hold, 0.0, 0.1)
    hold.apply(FORWARD, UP)
    t = spin(hold, 0.1, 1.0, t)
    faster = GaitCommand(Mode.FORWARD, 0.12, 0.12)     # a new radius keeps the reference
    out = hold.apply(faster, UP)                        # steer 0.2 at rho_max: 0.12, 0.072
    assert (out.rho_left, out.rho_right) == pytest.approx((0.12, 0.12 - 0.4 * 0.12), abs=1e-12)
    for other in (GaitCommand(Mode.FORWARD, 0.04, 0.08), GaitCommand(Mode.TURN_LEFT, 0.08, 0.08),
                  GaitCommand(), GaitCommand(Mode.FORWARD, 0.0, 0.0)):
        assert hold.apply(other, UP) == other         # curves, turns and rest: untouched
    assert hold.psi_ref is None
    assert hold.apply(FORWARD, UP) == FORWARD          # a new start: the heading now
    assert hold.psi_ref == pytest.approx(0.1, abs=1e-9)


@pytest.mark.parametrize('lose', ['gap', 'nan', 'no up'])
def test_a_lost_gyro_or_up_passes_the_command_and_latches_anew(lose):
    hold = held(heading_hold_gain=2.0)
    t = spin(hold, 0.0, 0.1)
    hold.apply(FORWARD, UP)
    t = spin(hold, 0.1, 1.0, t)
    if lose == 'gap':
        hold.update((0.0, 0.0, 0.1), UP, t + 1.01 * MAX_GAP_S)
        assert hold.psi == 0.0 and hold.apply(FORWARD, UP) == FORWARD
    else:
        hold.update((math.nan, 0.0, 0.0) if lose == 'nan' else (0.0, 0.0, 0.1),
                    UP if lose == 'nan' else None, t + 0.01)
        assert hold.psi is None and hold.apply(FORWARD, UP) == FORWARD
    assert hold.apply(FORWARD, None) == FORWARD


def test_after_a_lost_yaw_the_same_command_holds_its_heading_then_without_the_ferry():
    side = (0.0, math.sin(math.radians(2.0)), math.cos(math.radians(2.0)))
    hold = held(heading_hold_gain=1.0, heading_ferry=5.0)
    t = spin(hold, 0.0, 0.1, up=side)
    hold.apply(FORWARD, side)
    assert hold.psi_ref == pytest.approx(5.0 * side[1], abs=1e-12)
    t = spin(hold, 0.0, 0.2, t + 2 * MAX_GAP_S, up=side)     # a gap: the yaw restarts at 0
    assert hold.psi_ref is None
    assert hold.apply(FORWARD, side) == FORWARD and hold.psi_ref == 0.0   # no second ferry
    spin(hold, 0.1, 1.0, t, up=side)
    hold.apply(FORWARD, side)
    assert hold.steer == pytest.approx(0.1 * side[2], abs=1e-9)   # the rate about up


def test_a_stale_up_keeps_the_latched_reference_and_the_steer():
    hold = held(heading_hold_gain=2.0)
    t = spin(hold, 0.0, 0.1)
    hold.apply(FORWARD, UP)
    spin(hold, 0.1, 1.0, t)
    out = hold.apply(FORWARD, None)
    assert hold.steer == pytest.approx(0.2, abs=1e-9)
    assert out.rho_right == pytest.approx(0.8 * FORWARD.rho_right, abs=1e-12)
    # a new straight command cannot latch without up: unsteered until up comes
    assert hold.apply(BACKWARD, None) == BACKWARD and hold.steer == 0.0
