"""The gait command message and what the gait follows (tetrabot_ros.core.commands)."""

import pytest

from tetrabot_ros.core.commands import CommandSelector, MalformedInput, STOP, TeleopCommand
from tetrabot_ros.core.self_correction import SelfCorrection
from tetrabot_ros.interfaces import COMMAND_NAMES, MODES
from tetrabot_ros.model.gait import GaitCommand, Mode
from tetrabot_ros.model.params import load_params

P = load_params()


def test_command_values_round_trip():
    cmd = TeleopCommand(GaitCommand(Mode.TURN_LEFT, 0.03, 0.05), -0.04, 0.0, True)
    values = cmd.values()
    assert len(values) == len(COMMAND_NAMES)
    assert values[0] == MODES.index(Mode.TURN_LEFT)
    assert TeleopCommand.from_values(COMMAND_NAMES, values) == cmd
    # order does not matter, optional names default
    back = TeleopCommand.from_values(['rho_right', 'mode', 'rho_left'], [0.05, 1.0, 0.02])
    assert back == TeleopCommand(GaitCommand(Mode.FORWARD, 0.02, 0.05))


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
    with pytest.raises(MalformedInput, match=why):
        TeleopCommand.from_values(names, values)


@pytest.mark.parametrize('rho_left, rho_right', [(5.0, 0.1), (0.1, P.rho_max + 1e-9)])
def test_a_radius_beyond_rho_max_is_refused_like_a_negative_one(rho_left, rho_right):
    """A rho of 5.0 was limited to rho_max in silence while -0.1 was refused."""
    names = ['mode', 'rho_left', 'rho_right']
    with pytest.raises(MalformedInput, match='beyond rho_max 0.12 m'):
        TeleopCommand.from_values(names, [1.0, rho_left, rho_right], P.rho_max)
    edge = TeleopCommand.from_values(names, [1.0, P.rho_max, 0.0], P.rho_max)
    assert edge.gait == GaitCommand(Mode.FORWARD, P.rho_max, 0.0)


FWD = TeleopCommand(GaitCommand(Mode.FORWARD, 0.1, 0.1))
BACK = TeleopCommand(GaitCommand(Mode.BACKWARD, 0.1, 0.1))


def test_newest_fresh_command_wins_and_a_stale_one_stops():
    s = CommandSelector(command_timeout=0.5)
    assert s.select(0.0) == (STOP, 'timeout')
    assert s.offer(FWD, 'joy', 1.0)
    assert s.select(1.4) == (FWD, 'joy')
    assert s.offer(BACK, 'cmd_vel', 1.45)
    assert s.select(1.5) == (BACK, 'cmd_vel')
    assert s.select(1.96) == (STOP, 'timeout')


def test_estop_blocks_other_sources_until_its_source_releases():
    s = CommandSelector(command_timeout=0.5)
    stop = TeleopCommand(estop=True)
    assert s.offer(stop, 'joy', 0.0)
    assert not s.offer(FWD, 'cmd_vel', 0.1)
    assert s.select(0.2)[0] == stop
    assert s.offer(STOP, 'joy', 0.3)            # released by the mapper
    assert s.offer(FWD, 'cmd_vel', 0.4)
    assert s.select(0.5) == (FWD, 'cmd_vel')


def test_self_correction_overrides_until_cancelled_by_a_moving_command():
    s = CommandSelector(command_timeout=0.5)
    c = SelfCorrection(rho=0.08, duration=2.0, timeout=10.0, tolerance=0.3)
    s.correction = c
    assert c.start(0.0, None)[0]
    s.offer(STOP, 'joy', 0.1)                    # an idle joystick does not cancel
    cmd, source = s.select(0.2)
    assert source == 'self_correct' and cmd.mode is Mode.TURN_RIGHT
    s.offer(FWD, 'joy', 0.3)
    assert not c.active and 'joy' in c.result
    assert s.select(0.4) == (FWD, 'joy')
