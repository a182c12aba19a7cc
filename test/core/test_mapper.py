"""Joy and cmd_vel to gait commands (tetrabot_ros.core.mapper)."""

import math

import pytest

from tetrabot_ros.core.commands import command_from_sigmas, ESTOP, MalformedInput, STOP
from tetrabot_ros.core.mapper import JoyMap, JoyMapper, sigma_from_twist
from tetrabot_ros.model.gait import Mode
from tetrabot_ros.model.joystick import command_from_params
from tetrabot_ros.model.params import load_params
from tetrabot_ros.ros.parameters import JOYSTICK_MAPPER

P = load_params()
DEFAULTS = {row.name: row.default for row in JOYSTICK_MAPPER}
JOY_TIMEOUT = DEFAULTS['joy_timeout']


def joymap(**changes):
    """Return the JoyMap of the node's default parameters with ``changes``."""
    return JoyMap.from_parameters(dict(DEFAULTS, **changes))


PAD = joymap(enable_button=4, estop_button=5, remap_next_button=7, self_correct_button=6,
             top_limb_buttons=(0, 1, 2, 3))


def joy(x=0.0, y=0.0, *pressed, n_buttons=11):
    """Return (axes, buttons) of a pad: stick (x, y) in Joy convention, buttons held."""
    buttons = [0] * n_buttons
    for b in pressed:
        buttons[b] = 1
    return [x, y, 0.0, 0.0], buttons


def test_stick_directions_follow_the_joy_convention():
    """Joy: +1 is left and up; the model: sigma_x < 0 is left, sigma_y > 0 forward."""
    m = JoyMapper(PAD, P, JOY_TIMEOUT)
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
    jm = joymap(axis_sigma_x=3, axis_sigma_y=2, sign_sigma_x=1.0, sign_sigma_y=-1.0,
                require_enable_button=False)
    m = JoyMapper(jm, P, JOY_TIMEOUT)
    cmd = m.on_joy([0.0, 0.0, 0.8, 0.4], [], t=0.0).command
    assert cmd.sigma_x == pytest.approx(0.4 * P.sigma_max)
    assert cmd.sigma_y == pytest.approx(-0.8 * P.sigma_max)
    assert cmd.mode is Mode.BACKWARD


def test_deadman_release_commands_stop_once():
    m = JoyMapper(PAD, P, JOY_TIMEOUT)
    assert m.on_joy(*joy(0.0, 1.0), t=0.0).command is None       # never enabled: silent
    assert m.on_joy(*joy(0.0, 1.0, 4), t=0.1).command.mode is Mode.FORWARD
    released = [m.on_joy(*joy(0.0, 1.0), t=0.2 + 0.05 * i).command for i in range(5)]
    assert released[0] == STOP
    assert released[1:] == [None] * 4
    assert m.on_joy(*joy(0.0, 1.0, 4), t=0.5).command.mode is Mode.FORWARD


def test_enable_not_required_drives_directly():
    m = JoyMapper(joymap(require_enable_button=False), P, JOY_TIMEOUT)
    assert m.on_joy(*joy(0.0, 1.0, n_buttons=0), t=0.0).command.mode is Mode.FORWARD


def test_stale_joystick_stops_once():
    m = JoyMapper(PAD, P, joy_timeout=0.5)
    assert m.check_stale(0.0) is None                 # nothing heard yet: nothing to stop
    m.on_joy(*joy(0.0, 1.0, 4), t=1.0)
    assert m.check_stale(1.4) is None
    assert m.check_stale(1.6) == STOP
    assert m.check_stale(1.7) is None and m.check_stale(5.0) is None
    # malformed input does not count as a live joystick
    m.on_joy(*joy(0.0, 1.0, 4), t=6.0)
    with pytest.raises(MalformedInput):
        m.on_joy([0.3], [0] * 11, t=6.4)
    assert m.check_stale(6.6) == STOP


@pytest.mark.parametrize('axes, buttons, why', [
    ([0.5], [0] * 11, 'axes'),
    ([float('nan'), 1.0], [0] * 11, 'non-finite'),
    ([0.0, float('inf')], [0] * 11, 'non-finite'),
    ([0.0, 1.0], [0] * 5, 'buttons'),
])
def test_malformed_joy_is_refused_without_changing_state(axes, buttons, why):
    m = JoyMapper(PAD, P, JOY_TIMEOUT)
    m.on_joy(*joy(0.0, 1.0, 4), t=0.0)
    with pytest.raises(MalformedInput, match=why):
        m.on_joy(axes, buttons, t=0.1)
    assert m.last_joy == 0.0
    assert m.on_joy(*joy(0.0, 1.0, 4), t=0.2).command.mode is Mode.FORWARD


def test_buttons_act_on_the_rising_edge_and_need_the_deadman():
    m = JoyMapper(PAD, P, JOY_TIMEOUT)
    assert m.on_joy(*joy(0.0, 0.0, 7), t=0.0).actions == ()          # no deadman
    assert m.on_joy(*joy(0.0, 0.0, 4), t=0.1).actions == ()
    assert m.on_joy(*joy(0.0, 0.0, 4, 7), t=0.2).actions == ('remap_next',)
    assert m.on_joy(*joy(0.0, 0.0, 4, 7), t=0.3).actions == ()       # held: once
    assert m.on_joy(*joy(0.0, 0.0, 4, 2), t=0.4).actions == (('top_limb', 3),)
    assert m.on_joy(*joy(0.0, 0.0, 4, 6), t=0.5).actions == ('self_correct',)


def test_estop_latches_until_released_with_the_stick_centred():
    m = JoyMapper(PAD, P, JOY_TIMEOUT)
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
    assert m.check_stale(1.0) == ESTOP
    # centred: latch cleared with one plain stop even without the deadman
    assert m.on_joy(*joy(0.0, 0.0), t=1.1).command == STOP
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
        joymap(**base)


# --- cmd_vel --------------------------------------------------------------------------------
def test_twist_maps_onto_the_stick():
    def mode(lx, az):
        sx, sy = sigma_from_twist(lx, az, 0.05, 0.5, P.sigma_max)
        return command_from_sigmas(sx, sy, P)
    assert mode(0.05, 0.0).mode is Mode.FORWARD
    assert mode(0.05, 0.0).gait.rho_left == pytest.approx(P.sigma_max - P.deadzone)
    assert mode(-0.03, 0.0).mode is Mode.BACKWARD
    assert mode(0.0, 0.3).mode is Mode.TURN_LEFT        # +yaw is left (REP-103)
    assert mode(0.0, -0.3).mode is Mode.TURN_RIGHT
    left = mode(0.04, 0.2).gait
    assert left.rho_left < left.rho_right               # moving and turning left
    assert mode(1.0, 0.0).sigma_y == pytest.approx(P.sigma_max)   # limited
    with pytest.raises(MalformedInput):
        sigma_from_twist(float('nan'), 0.0, 0.05, 0.5, P.sigma_max)


@pytest.mark.parametrize('lx, az', [(math.inf, 0.0), (0.0, -math.inf), (1e308, 0.0),
                                    (0.0, -1e308), (0.0, math.nan)])
def test_twist_that_is_or_scales_to_inf_is_refused_not_full_deflection(lx, az):
    """1e308 / max_linear overflows to inf, which np.clip made full deflection."""
    with pytest.raises(MalformedInput, match='non-finite velocity'):
        sigma_from_twist(lx, az, 0.05, 0.5, P.sigma_max)


def test_one_axis_maps_bit_for_bit_as_an_array_of_it():
    """The float fast path of sigma_from_axis gives np.clip's numbers and refusals."""
    import numpy as np

    from tetrabot_ros.model.joystick import command_from_sigma, sigma_from_axis

    rng = np.random.default_rng(14)
    axes = [0.0, -0.0, 1.0, -1.0, 1.5, -1.5, 1e-300, *rng.uniform(-1.3, 1.3, 500)]
    for a in axes:
        fast, array = sigma_from_axis(float(a), P.sigma_max), \
            sigma_from_axis(np.array(a), P.sigma_max)
        assert np.float64(fast).tobytes() == np.float64(array).tobytes(), a
    for sx, sy in rng.uniform(-P.sigma_max, P.sigma_max, (300, 2)):
        assert command_from_sigma(float(sx), float(sy), P.deadzone, P.rho_max) == \
            command_from_sigma(np.array(sx), np.array(sy), P.deadzone, P.rho_max)
    for bad in (math.nan, math.inf, -math.inf):
        with pytest.raises(ValueError, match='non-finite axis value'):
            sigma_from_axis(bad)
