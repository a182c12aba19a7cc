"""Teleop core without ROS: Joy and cmd_vel to commands, selection, IMU, self-correction."""

import json
import math

import numpy as np
import pytest

from tetrabot_ros.core import teleop
from tetrabot_ros.model.gait import GaitCommand, Mode
from tetrabot_ros.model.joystick import command_from_params
from tetrabot_ros.model.kinematics import limb_axes, orientation_for, orientations, rot_x
from tetrabot_ros.model.params import load_params

P = load_params()
PAD = teleop.JoyMap(enable_button=4, estop_button=5, remap_next_button=7,
                    self_correct_button=6, top_limb_buttons=(0, 1, 2, 3))


def joy(x=0.0, y=0.0, *pressed, n_buttons=11):
    """Return (axes, buttons) of a pad: stick (x, y) in Joy convention, buttons held."""
    buttons = [0] * n_buttons
    for b in pressed:
        buttons[b] = 1
    return [x, y, 0.0, 0.0], buttons


# --- the gait command message -------------------------------------------------------------
def test_command_values_round_trip():
    cmd = teleop.TeleopCommand(GaitCommand(Mode.TURN_LEFT, 0.03, 0.05), -0.04, 0.0, True)
    values = cmd.values()
    assert len(values) == len(teleop.COMMAND_NAMES)
    assert values[0] == teleop.MODES.index(Mode.TURN_LEFT)
    assert teleop.TeleopCommand.from_values(teleop.COMMAND_NAMES, values) == cmd
    # order does not matter, optional names default
    back = teleop.TeleopCommand.from_values(['rho_right', 'mode', 'rho_left'], [0.05, 1.0, 0.02])
    assert back == teleop.TeleopCommand(GaitCommand(Mode.FORWARD, 0.02, 0.05))


@pytest.mark.parametrize('names, values, why', [
    (['mode', 'rho_left'], [1.0, 0.1], 'missing'),
    (['mode', 'rho_left', 'rho_right', 'speed'], [1.0, 0.1, 0.1, 3.0], 'unknown'),
    (['mode', 'rho_left', 'rho_right'], [1.0, float('nan'), 0.1], 'non-finite'),
    (['mode', 'rho_left', 'rho_right'], [7.0, 0.1, 0.1], 'mode'),
    (['mode', 'rho_left', 'rho_right'], [1.5, 0.1, 0.1], 'mode'),
    (['mode', 'rho_left', 'rho_right'], [1.0, -0.1, 0.1], '>= 0'),
    (['mode', 'rho_left', 'rho_right'], [1.0, 0.1], 'values'),
    (['mode', 'mode', 'rho_left', 'rho_right'], [1.0, 1.0, 0.1, 0.1], 'repeated'),
])
def test_malformed_command_is_refused(names, values, why):
    with pytest.raises(teleop.MalformedInput, match=why):
        teleop.TeleopCommand.from_values(names, values)


@pytest.mark.parametrize('rho_left, rho_right', [(5.0, 0.1), (0.1, P.rho_max + 1e-9)])
def test_a_radius_beyond_rho_max_is_refused_like_a_negative_one(rho_left, rho_right):
    """A rho of 5.0 was limited to rho_max in silence while -0.1 was refused."""
    names = ['mode', 'rho_left', 'rho_right']
    with pytest.raises(teleop.MalformedInput, match='beyond rho_max 0.12 m'):
        teleop.TeleopCommand.from_values(names, [1.0, rho_left, rho_right], P.rho_max)
    edge = teleop.TeleopCommand.from_values(names, [1.0, P.rho_max, 0.0], P.rho_max)
    assert edge.gait == GaitCommand(Mode.FORWARD, P.rho_max, 0.0)


# --- Joy mapping ---------------------------------------------------------------------------
def test_stick_directions_follow_the_joy_convention():
    """Joy: +1 is left and up; the model: sigma_x < 0 is left, sigma_y > 0 forward."""
    m = teleop.JoyMapper(PAD, P)
    cases = {(0.0, 1.0): Mode.FORWARD, (0.0, -1.0): Mode.BACKWARD,
             (1.0, 0.0): Mode.TURN_LEFT, (-1.0, 0.0): Mode.TURN_RIGHT, (0.0, 0.05): Mode.STOP}
    for (x, y), mode in cases.items():
        cmd = m.on_joy(*joy(x, y, 4), t=0.0).command
        assert cmd.mode is mode, (x, y)
        assert cmd.gait == command_from_params(-x * P.sigma_max, y * P.sigma_max, P)
    # stick forward and to the left: the left side slows
    cmd = m.on_joy(*joy(0.5, 1.0, 4), t=0.0).command
    assert cmd.mode is Mode.FORWARD and cmd.gait.rho_left < cmd.gait.rho_right
    assert cmd.sigma_x == pytest.approx(-0.5 * P.sigma_max)


def test_axis_indices_and_signs_are_parameters():
    jm = teleop.JoyMap(axis_sigma_x=3, axis_sigma_y=2, sign_sigma_x=1.0, sign_sigma_y=-1.0,
                       require_enable_button=False)
    m = teleop.JoyMapper(jm, P)
    cmd = m.on_joy([0.0, 0.0, 0.8, 0.4], [], t=0.0).command
    assert cmd.sigma_x == pytest.approx(0.4 * P.sigma_max)
    assert cmd.sigma_y == pytest.approx(-0.8 * P.sigma_max)
    assert cmd.mode is Mode.BACKWARD


def test_deadman_release_commands_stop_once():
    m = teleop.JoyMapper(PAD, P)
    assert m.on_joy(*joy(0.0, 1.0), t=0.0).command is None       # never enabled: silent
    assert m.on_joy(*joy(0.0, 1.0, 4), t=0.1).command.mode is Mode.FORWARD
    released = [m.on_joy(*joy(0.0, 1.0), t=0.2 + 0.05 * i).command for i in range(5)]
    assert released[0] == teleop.STOP
    assert released[1:] == [None] * 4
    assert m.on_joy(*joy(0.0, 1.0, 4), t=0.5).command.mode is Mode.FORWARD


def test_enable_not_required_drives_directly():
    m = teleop.JoyMapper(teleop.JoyMap(require_enable_button=False), P)
    assert m.on_joy(*joy(0.0, 1.0, n_buttons=0), t=0.0).command.mode is Mode.FORWARD


def test_stale_joystick_stops_once():
    m = teleop.JoyMapper(PAD, P, joy_timeout=0.5)
    assert m.check_stale(0.0) is None                 # nothing heard yet: nothing to stop
    m.on_joy(*joy(0.0, 1.0, 4), t=1.0)
    assert m.check_stale(1.4) is None
    assert m.check_stale(1.6) == teleop.STOP
    assert m.check_stale(1.7) is None and m.check_stale(5.0) is None
    # malformed input does not count as a live joystick
    m.on_joy(*joy(0.0, 1.0, 4), t=6.0)
    with pytest.raises(teleop.MalformedInput):
        m.on_joy([0.3], [0] * 11, t=6.4)
    assert m.check_stale(6.6) == teleop.STOP


@pytest.mark.parametrize('axes, buttons, why', [
    ([0.5], [0] * 11, 'axes'),
    ([float('nan'), 1.0], [0] * 11, 'non-finite'),
    ([0.0, float('inf')], [0] * 11, 'non-finite'),
    ([0.0, 1.0], [0] * 5, 'buttons'),
])
def test_malformed_joy_is_refused_without_changing_state(axes, buttons, why):
    m = teleop.JoyMapper(PAD, P)
    m.on_joy(*joy(0.0, 1.0, 4), t=0.0)
    with pytest.raises(teleop.MalformedInput, match=why):
        m.on_joy(axes, buttons, t=0.1)
    assert m.last_joy == 0.0
    assert m.on_joy(*joy(0.0, 1.0, 4), t=0.2).command.mode is Mode.FORWARD


def test_buttons_act_on_the_rising_edge_and_need_the_deadman():
    m = teleop.JoyMapper(PAD, P)
    assert m.on_joy(*joy(0.0, 0.0, 7), t=0.0).actions == ()          # no deadman
    assert m.on_joy(*joy(0.0, 0.0, 4), t=0.1).actions == ()
    assert m.on_joy(*joy(0.0, 0.0, 4, 7), t=0.2).actions == ('remap_next',)
    assert m.on_joy(*joy(0.0, 0.0, 4, 7), t=0.3).actions == ()       # held: once
    assert m.on_joy(*joy(0.0, 0.0, 4, 2), t=0.4).actions == (('top_limb', 3),)
    assert m.on_joy(*joy(0.0, 0.0, 4, 6), t=0.5).actions == ('self_correct',)


def test_estop_latches_until_released_with_the_stick_centred():
    m = teleop.JoyMapper(PAD, P)
    m.on_joy(*joy(0.0, 1.0, 4), t=0.0)
    r = m.on_joy(*joy(0.0, 1.0, 4, 5), t=0.1)
    assert r.actions == ('estop',) and r.command.estop and r.command.mode is Mode.STOP
    held = m.on_joy(*joy(0.0, 1.0, 4, 5), t=0.2)
    assert held.actions == () and held.command.estop
    # released but the stick still pushed: still stopped
    assert m.on_joy(*joy(0.0, 1.0, 4), t=0.3).command.estop
    # the estop does not need the deadman
    assert m.on_joy(*joy(0.0, 1.0), t=0.4).command.estop
    # a dead joystick does not release it
    assert m.check_stale(1.0) == teleop.ESTOP
    # centred: latch cleared with one plain stop even without the deadman
    assert m.on_joy(*joy(0.0, 0.0), t=1.1).command == teleop.STOP
    assert m.on_joy(*joy(0.0, 0.0), t=1.2).command is None
    assert m.on_joy(*joy(0.0, 1.0, 4), t=1.3).command.mode is Mode.FORWARD


@pytest.mark.parametrize('changes, why', [
    ({'axis_sigma_x': 1}, 'both'),
    ({'sign_sigma_x': 0.5}, 'sign_sigma_x'),
    ({'estop_button': 4}, 'twice'),
    ({'top_limb_buttons': (0, 1, 2)}, '4 entries'),
    ({'enable_button': -1}, 'require_enable_button'),
    ({'remap_next_button': -3}, 'remap_next_button'),
    ({'axis_sigma_y': -1}, 'axis_sigma_y'),
])
def test_bad_joymap_is_refused(changes, why):
    base = {'enable_button': 4, 'estop_button': 5}
    base.update(changes)
    with pytest.raises(ValueError, match=why):
        teleop.JoyMap(**base)


# --- cmd_vel --------------------------------------------------------------------------------
def test_twist_maps_onto_the_stick():
    def mode(lx, az):
        sx, sy = teleop.sigma_from_twist(lx, az, 0.05, 0.5, P.sigma_max)
        return teleop.command_from_sigmas(sx, sy, P)
    assert mode(0.05, 0.0).mode is Mode.FORWARD
    assert mode(0.05, 0.0).gait.rho_left == pytest.approx(P.sigma_max - P.deadzone)
    assert mode(-0.03, 0.0).mode is Mode.BACKWARD
    assert mode(0.0, 0.3).mode is Mode.TURN_LEFT        # +yaw is left (REP-103)
    assert mode(0.0, -0.3).mode is Mode.TURN_RIGHT
    left = mode(0.04, 0.2).gait
    assert left.rho_left < left.rho_right               # moving and turning left
    assert mode(1.0, 0.0).sigma_y == pytest.approx(P.sigma_max)   # limited
    with pytest.raises(teleop.MalformedInput):
        teleop.sigma_from_twist(float('nan'), 0.0, 0.05, 0.5, P.sigma_max)


@pytest.mark.parametrize('lx, az', [(math.inf, 0.0), (0.0, -math.inf), (1e308, 0.0),
                                    (0.0, -1e308), (0.0, math.nan)])
def test_twist_that_is_or_scales_to_inf_is_refused_not_full_deflection(lx, az):
    """1e308 / max_linear overflows to inf, which np.clip made full deflection."""
    with pytest.raises(teleop.MalformedInput, match='non-finite velocity'):
        teleop.sigma_from_twist(lx, az, 0.05, 0.5, P.sigma_max)


# --- what the gait follows -------------------------------------------------------------------
FWD = teleop.TeleopCommand(GaitCommand(Mode.FORWARD, 0.1, 0.1))
BACK = teleop.TeleopCommand(GaitCommand(Mode.BACKWARD, 0.1, 0.1))


def test_newest_fresh_command_wins_and_a_stale_one_stops():
    s = teleop.CommandSelector(command_timeout=0.5)
    assert s.select(0.0) == (teleop.STOP, 'timeout')
    assert s.offer(FWD, 'joy', 1.0)
    assert s.select(1.4) == (FWD, 'joy')
    assert s.offer(BACK, 'cmd_vel', 1.45)
    assert s.select(1.5) == (BACK, 'cmd_vel')
    assert s.select(1.96) == (teleop.STOP, 'timeout')


def test_estop_blocks_other_sources_until_its_source_releases():
    s = teleop.CommandSelector(command_timeout=0.5)
    stop = teleop.TeleopCommand(estop=True)
    assert s.offer(stop, 'joy', 0.0)
    assert not s.offer(FWD, 'cmd_vel', 0.1)
    assert s.select(0.2)[0] == stop
    assert s.offer(teleop.STOP, 'joy', 0.3)            # released by the mapper
    assert s.offer(FWD, 'cmd_vel', 0.4)
    assert s.select(0.5) == (FWD, 'cmd_vel')


def test_self_correction_overrides_until_cancelled_by_a_moving_command():
    s = teleop.CommandSelector(command_timeout=0.5)
    c = teleop.SelfCorrection(rho=0.08, duration=2.0, timeout=10.0, tolerance=0.3)
    s.correction = c
    assert c.start(0.0, None)[0]
    s.offer(teleop.STOP, 'joy', 0.1)                    # an idle joystick does not cancel
    cmd, source = s.select(0.2)
    assert source == 'self_correct' and cmd.mode is Mode.TURN_RIGHT
    s.offer(FWD, 'joy', 0.3)
    assert not c.active and 'joy' in c.result
    assert s.select(0.4) == (FWD, 'joy')


# --- self-correction -------------------------------------------------------------------------
def toppled(roll):
    """Up in the robot frame after rolling by ``roll`` about +X (roll < 0: left side down)."""
    return rot_x(roll).T @ np.array([0.0, 0.0, 1.0])


def test_self_correction_direction_comes_from_the_tilt():
    c = teleop.SelfCorrection(rho=0.08, duration=2.0, timeout=10.0, tolerance=0.3)
    left_down = toppled(-1.0)
    assert left_down[1] < 0.0
    started, message = c.start(0.0, left_down)
    assert started and c.turn is Mode.TURN_RIGHT and 'until upright' in message
    assert c.update(1.0, left_down) == GaitCommand(Mode.TURN_RIGHT, 0.08, 0.08)
    assert c.update(1.1, toppled(-0.2)) is None and c.result == 'upright'
    assert c.start(2.0, toppled(1.0))[0] and c.turn is Mode.TURN_LEFT
    assert c.update(12.5, toppled(1.0)) is None and c.result == 'timed out'


def test_self_correction_without_imu_runs_for_its_duration():
    c = teleop.SelfCorrection(rho=0.05, duration=2.0, timeout=10.0, tolerance=0.3,
                              default_turn=Mode.TURN_LEFT)
    assert c.start(5.0, None)[0]
    assert c.update(6.9).mode is Mode.TURN_LEFT
    assert c.update(7.0) is None and c.result == 'done'


def test_self_correction_when_upright_does_nothing():
    c = teleop.SelfCorrection(rho=0.05, duration=2.0, timeout=10.0, tolerance=0.3)
    assert c.start(0.0, np.array([0.0, 0.0, 1.0])) == (False, 'already upright')
    assert not c.active and c.update(0.1) is None


def test_up_in_gait_frame_points_along_the_body_limb():
    axes = limb_axes()
    for o in orientations():
        up = teleop.up_in_gait_frame(o, axes[o.top_limb - 1])
        assert np.allclose(up, [0.0, 0.0, 1.0])
    assert teleop.up_in_gait_frame(orientations()[3], None) is None


# --- orientation from the IMU ----------------------------------------------------------------
G = 9.81


def feed(tracker, ups, t0, rate=100.0, current=1):
    """Feed samples; return the list of (t, limb) switches, following them as the node does."""
    switches = []
    for i, up in enumerate(ups):
        t = t0 + i / rate
        tracker.update(G * np.asarray(up), t)
        top = tracker.switch_to(current, t)
        if top is not None:
            switches.append((t, top))
            current = top
    return switches, current


def test_a_lasting_topple_remaps_after_the_hold_time():
    axes = limb_axes()
    tr = teleop.UpTracker(hysteresis=0.3, hold=0.5, filter_time=0.1)
    switches, current = feed(tr, [axes[0]] * 50, 0.0)
    assert switches == [] and current == 1
    switches, current = feed(tr, [axes[2]] * 150, 0.5)
    assert [limb for _, limb in switches] == [3]
    assert switches[0][0] >= 0.5 + 0.5                   # held at least `hold`
    assert switches[0][0] < 0.5 + 1.0


def test_a_shaking_robot_does_not_flap():
    """Noisy samples around the edge between limbs 3 and 4 never remap back and forth."""
    axes = limb_axes()
    rng = np.random.default_rng(3)
    edge = axes[2] + axes[3]
    edge /= np.linalg.norm(edge)
    ups = [edge + 0.15 * (axes[2] - axes[3]) * math.sin(i * 0.9) + 0.2 * rng.normal(size=3)
           for i in range(400)]
    tr = teleop.UpTracker(hysteresis=0.3, hold=0.3, filter_time=0.2)
    switches, _ = feed(tr, ups, 0.0, current=3)
    assert switches == []
    # a brief jolt toward another limb is not enough either
    switches, _ = feed(tr, [axes[0]] * 20 + [axes[2]] * 100, 4.0, current=3)
    assert switches == []


def test_unusable_imu_sample_is_refused():
    tr = teleop.UpTracker()
    for bad in ([0.0, 0.0, 0.0], [float('nan'), 0.0, 9.8], [1.0, 2.0], [math.inf, 0.0, 9.8],
                [1e308, 1e308, 0.0]):
        with pytest.raises(teleop.MalformedInput):
            tr.update(bad, 0.0)
    assert tr.up is None and tr.fresh_up(0.0, 1.0) is None
    tr.update([0.0, 0.0, 9.8], 1.0)
    assert np.allclose(tr.fresh_up(1.2, 0.5), [0.0, 0.0, 1.0])
    assert tr.fresh_up(1.6, 0.5) is None                 # stale


# --- orientation helpers ------------------------------------------------------------------------
def test_orientation_keeping_front():
    assert teleop.orientation_keeping_front(4, 2) == orientation_for(4, 2)
    assert teleop.orientation_keeping_front(2, 2) == orientation_for(2)   # front became top
    assert teleop.orientation_keeping_front(3) == orientation_for(3)


def test_orientation_json_has_the_agreed_keys():
    for o in orientations():
        data = json.loads(teleop.orientation_json(o))
        assert data == {'index': o.index, 'top_limb': o.top_limb, 'front_limb': o.front_limb,
                        'limb_of_role': list(o.limb_of_role)}
