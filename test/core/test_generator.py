"""The gait generator core (tetrabot_ros.core.generator), as the node and offline drive it."""

import json

import numpy as np
import pytest

from tetrabot_ros.core.commands import ESTOP, MalformedInput, STOP, TeleopCommand
from tetrabot_ros.core.generator import Generator, GeneratorConfig, Offer
from tetrabot_ros.interfaces import COMMAND_NAMES, LIMB_STATE_NAMES, MODES, STATE_NAMES
from tetrabot_ros.model.gait import GaitCommand, Mode
from tetrabot_ros.model.kinematics import limb_axes, orientation_for
from tetrabot_ros.model.params import load_params
from tetrabot_ros.model.pressure import PA_PER_BAR
from tetrabot_ros.ros.parameters import EXECUTOR, GAIT_GENERATOR

P = load_params()
DEFAULTS = {row.name: row.default for row in GAIT_GENERATOR}
FWD = TeleopCommand(GaitCommand(Mode.FORWARD, 0.1, 0.1))


def generator(**changes):
    """Return a Generator of the node's default parameters with ``changes`` and its notices."""
    notices = []
    config = GeneratorConfig.from_parameters(dict(DEFAULTS, **changes))
    return Generator(P, config, info=notices.append), notices


def state(out):
    return dict(zip(STATE_NAMES, out.state))


def test_the_config_has_every_parameter_of_the_node_and_nothing_else():
    """Every node parameter but the executor's (how the node spins, not what it does)."""
    assert set(GeneratorConfig.__dataclass_fields__) == set(DEFAULTS) - {EXECUTOR.name}


@pytest.mark.parametrize('changes, why', [
    ({'top_limb': 2, 'front_limb': 2}, 'front_limb must differ'),
    ({'self_correct_direction': 'sideways'}, 'left or right'),
])
def test_an_unusable_configuration_is_refused(changes, why):
    with pytest.raises(ValueError, match=why):
        generator(**changes)
    g, _ = generator()
    with pytest.raises(ValueError, match=why):
        g.configure(changes)


def test_a_step_publishes_the_gait_in_the_interface_layouts():
    g, _ = generator()
    out = g.step(10.0)
    assert out.pressures_pa.shape == (12,) and len(out.limb_positions) == len(LIMB_STATE_NAMES)
    assert np.array_equal(out.pressures_pa, out.gait.pressures * PA_PER_BAR)
    assert len(out.state) == len(STATE_NAMES) and state(out)['mode'] == MODES.index(Mode.STOP)
    assert json.loads(out.orientation)['index'] == 0          # first step: published
    assert g.step(10.01).orientation is None                  # unchanged: not again


def test_a_changed_command_steps_now_or_soon_and_the_same_one_waits_for_the_timer():
    g, _ = generator(rate_hz=100.0)
    assert g.min_gap == pytest.approx(0.001)
    assert g.offer(FWD, 'joy', 1.0, stamp=0.5) is Offer.STEP_NOW
    g.step(1.0)
    assert g.offer(FWD, 'joy', 1.0005) is Offer.ACCEPTED
    assert g.offer(STOP, 'joy', 1.0005) is Offer.STEP_SOON    # within min_gap of the step
    assert g.offer(FWD, 'joy', 1.002) is Offer.STEP_NOW
    assert state(g.step(1.002))['command_stamp'] == 0.0       # the last offer had none


def test_an_estop_latches_against_other_sources_until_its_source_releases():
    g, _ = generator()
    assert g.offer(ESTOP, 'joy', 0.0) is Offer.STEP_NOW
    assert g.on_twist(0.05, 0.0, 0.1) is Offer.REFUSED and g.estop_source == 'joy'
    assert state(g.step(0.1))['estop'] == 1.0
    g.offer(STOP, 'joy', 0.2)
    assert g.on_twist(0.05, 0.0, 0.3) is not Offer.REFUSED
    out = g.step(0.3)
    assert state(out)['estop'] == 0.0 and g.selector.fresh(0.3)[1] == 'cmd_vel'


def test_a_stale_command_brings_the_gait_to_stop():
    g, _ = generator(command_timeout=0.5)
    g.offer(FWD, 'joy', 0.0)
    assert g.selector.select(0.4)[0] == FWD
    assert g.selector.select(0.6) == (STOP, 'timeout')


def test_malformed_commands_are_refused():
    g, _ = generator()
    with pytest.raises(MalformedInput, match='beyond rho_max'):
        g.on_command(COMMAND_NAMES[:3], [1.0, 5.0, 0.1], 0.0)
    with pytest.raises(MalformedInput, match='non-finite'):
        g.on_twist(float('nan'), 0.0, 0.0)
    with pytest.raises(MalformedInput):
        g.on_imu([0.0, 0.0, 0.0], 0.0)


def test_a_remap_ramps_through_neutral_then_switches_and_is_published():
    g, notices = generator()
    g.step(0.0)
    assert g.request(g.next_orientation())
    assert not g.request(g.requested)                          # the same: no remap
    o = g.requested
    assert (g.config.top_limb, g.config.front_limb) == (o.top_limb, o.front_limb)
    out = g.step(0.01)
    assert state(out)['orientation'] == 1.0 and out.orientation is not None
    assert any('remap to orientation 1' in n for n in notices)
    g.configure({'top_limb': 4, 'front_limb': 2})
    assert g.requested == orientation_for(4, 2)
    assert g.keeping_front(2) == orientation_for(2)            # front became top


def test_the_imu_asks_for_a_remap_only_with_auto_orientation():
    axes = limb_axes()
    for auto in (False, True):
        g, _ = generator(auto_orientation=auto, imu_hold=0.2, imu_filter_time=0.0)
        found = []
        for i in range(50):
            o = g.on_imu(9.81 * axes[2], 0.01 * i)
            if o is not None:                 # the node requests it through its parameters
                found.append(o)
                g.configure({'top_limb': o.top_limb, 'front_limb': o.front_limb})
        assert found == ([orientation_for(3, 2)] if auto else [])


def test_self_correction_turns_without_imu_and_a_moving_command_cancels_it():
    g, notices = generator(self_correct_method='turn', self_correct_direction='left',
                           self_correct_duration=2.0)
    assert g.self_correct(0.0) == (True, 'self-correction: turn_left for 2 s (no IMU)')
    assert g.selector.select(0.5)[1] == 'self_correct'
    assert state(g.step(0.5))['self_correcting'] == 1.0
    g.offer(FWD, 'joy', 0.6)
    assert not g.correction.active and 'self-correction ended: cancelled by joy' in notices


def test_a_step_into_the_message_storage_is_the_step_into_new_arrays():
    """The node's allocation-free step writes the very values a plain step returns."""
    plain, _ = generator()
    node, _ = generator()
    into = (np.zeros(12), np.zeros(len(LIMB_STATE_NAMES)), np.zeros(len(STATE_NAMES)))
    script = {0: FWD, 150: TeleopCommand(GaitCommand(Mode.TURN_LEFT, 0.05, 0.08)),
              300: ESTOP, 320: STOP}
    for k in range(400):
        t = 10.0 + 0.01 * k
        if k in script:
            for g in (plain, node):
                g.offer(script[k], 'joy', t, stamp=t - 0.002)
        a, b = plain.step(t), node.step(t, into)
        assert all(x is y for x, y in zip((b.pressures_pa, b.limb_positions, b.state), into))
        for x, y in zip((a.pressures_pa, a.limb_positions, a.state), into):
            assert x.tobytes() == y.tobytes(), k   # bit for bit
        assert a.orientation == b.orientation


@pytest.mark.parametrize('t, stamp', [(1.5, (1, 500_000_000)), (0.0, (0, 0)),
                                      (2.9999999999999996, (3, 0)),
                                      (sum([0.01] * 300), (3, 0))])
def test_seconds_stamp_rounds_the_whole_time_and_inverts_stamp_seconds(t, stamp):
    """The stamps of the generator's and the twin's steps: never a second early."""
    from tetrabot_ros.interfaces import seconds_stamp, stamp_seconds

    assert seconds_stamp(t) == stamp
    assert abs(stamp_seconds(*seconds_stamp(t)) - t) <= 5e-10 * max(1.0, t / 1e6)


def test_the_shaped_profile_keeps_pressures_continuous_through_commands_and_a_remap():
    model = P.replace(gait_profile='shaped', shaped_tau_backward_ticks=160.0,
                      shaped_tau_turn_ticks=70.0, shaped_beta=1.0, shaped_press=0.4,
                      shaped_duty=0.6, shaped_lean_backward_rho=0.04, shaped_stiffness_bar=0.5,
                      shaped_lead_s=0.1, shaped_lag_s=0.1)
    g = Generator(model, GeneratorConfig.from_parameters(DEFAULTS))
    commands = [GaitCommand(Mode.FORWARD, 0.12, 0.06), GaitCommand(Mode.TURN_RIGHT, 0.1, 0.1),
                GaitCommand(Mode.BACKWARD, 0.12, 0.12), GaitCommand(Mode.TURN_LEFT, 0.05, 0.05),
                GaitCommand()]
    last, t = None, 0.0
    for i, command in enumerate(commands):
        g.offer(TeleopCommand(command), 'joy', t)
        if i == 2:
            assert g.request(g.next_orientation())
        for _ in range(150):
            p = g.step(t).pressures_pa / PA_PER_BAR
            assert np.all((p >= model.pressure_min_bar) & (p <= model.pressure_max_bar))
            if last is not None:
                assert np.abs(p - last).max() <= model.max_step_bar + 1e-12
            last, t = p, t + model.tick


@pytest.mark.parametrize('gyro', [True, False])
def test_the_imu_gyro_feeds_the_heading_hold_of_a_straight_crawl(gyro):
    """Turned 0.1 rad left going forward, the hold steers right: left limb +20 %, right -20 %."""
    config = GeneratorConfig.from_parameters(DEFAULTS)
    g = Generator(P.replace(heading_hold_gain=2.0), config)
    up = 9.81 * np.array([0.0, 0.0, 1.0])
    g.on_imu(up, 0.0, (0.0, 0.0, 0.0) if gyro else None)
    g.offer(FWD, 'joy', 0.0)
    g.step(0.0)                                         # latched: heading 0
    for k in range(1, 201):                             # 2 s at 0.05 rad/s about up
        t = 0.01 * k
        g.on_imu(up, t, (0.0, 0.0, 0.05) if gyro else None)
        g.offer(FWD, 'joy', t)
        out = state(g.step(t))
    if gyro:
        assert g.hold.steer == pytest.approx(0.2, abs=1e-9)
        assert out['rho_left'] == pytest.approx(0.12, abs=1e-9)
        assert out['rho_right'] == pytest.approx(0.08, abs=1e-9)
    else:                                               # no rates: no hold
        assert g.hold.steer == 0.0
        assert out['rho_left'] == out['rho_right'] == pytest.approx(0.1, abs=1e-12)


def test_the_heading_hold_integrates_over_the_imu_stamps_not_the_delivery_times():
    """Twenty samples 10 ms apart delivered at one instant turn 0.2 s x 0.5 rad/s."""
    g = Generator(P.replace(heading_hold_gain=2.0), GeneratorConfig.from_parameters(DEFAULTS))
    up = 9.81 * np.array([0.0, 0.0, 1.0])
    for k in range(21):
        g.on_imu(up, 5.0, (0.0, 0.0, 0.5), stamp=100.0 + 0.01 * k)
    assert g.hold.psi == pytest.approx(0.1, abs=1e-9)
