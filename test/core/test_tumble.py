"""The tumble (tetrabot_ros.core.tumble) through the generator core, on synthetic IMU samples."""

import math

import numpy as np
import pytest

from tetrabot_ros.core.commands import MalformedInput, TeleopCommand
from tetrabot_ros.core.generator import Generator, GeneratorConfig
from tetrabot_ros.core.tumble import _next_goal, RELEASE_DEG, RELEASE_HOLD_S, SETTLE_S
from tetrabot_ros.interfaces import COMMAND_NAMES, MODES, STATE_NAMES
from tetrabot_ros.model.gait import GaitCommand, Mode
from tetrabot_ros.model.kinematics import limb_axes, orientation_for
from tetrabot_ros.model.params import load_params
from tetrabot_ros.ros.parameters import GAIT_GENERATOR

P = load_params()
DEFAULTS = {row.name: row.default for row in GAIT_GENERATOR}
G = 9.81
AXES = limb_axes()
TICK = 0.01


def generator(**changes):
    notices = []
    config = GeneratorConfig.from_parameters(dict(DEFAULTS, **changes))
    return Generator(P, config, info=notices.append), notices


def tilted(limb, toward, degrees):
    """Return the up vector (robot frame) with ``limb`` ``degrees`` from up, toward ``toward``."""
    a, b = AXES[limb - 1], AXES[toward - 1]
    b = b - (b @ a) * a
    b /= np.linalg.norm(b)
    r = math.radians(degrees)
    return math.cos(r) * a + math.sin(r) * b


class Rig:
    """A generator stepped at the tick with the up vector the test sets (as the IMU gives it)."""

    def __init__(self, **changes):
        self.gen, self.notices = generator(**changes)
        self.t = 0.0
        self.up = AXES[0]
        self.modes = []

    def run(self, seconds, until=None):
        for _ in range(int(round(seconds / TICK))):
            self.gen.on_imu(G * self.up, self.t)
            out = self.gen.step(self.t)
            self.modes.append(MODES[int(dict(zip(STATE_NAMES, out.state))['mode'])])
            self.t += TICK
            if until is not None and until():
                return True
        return False


def test_a_tumble_remaps_pushes_until_the_old_top_limb_is_down_then_settles_and_remaps():
    rig = Rig()
    rig.run(0.5)
    started, message = rig.gen.tumble_role(rig.t, 'left')       # limb 3 plays left
    assert started and message == 'tumble: limb 3 up (limb 1 is up now)', message
    assert rig.gen.requested == orientation_for(1, 3)            # push with limb 3 in front
    assert rig.run(2.0, until=lambda: rig.modes[-1] is Mode.TUMBLE)
    rig.run(1.0)
    assert rig.modes[-1] is Mode.TUMBLE                          # limb 1 still up: pushes on
    rig.up = tilted(1, 3, RELEASE_DEG + 10.0)                    # it has come down ...
    t0 = rig.t
    assert rig.run(1.0, until=lambda: rig.modes[-1] is Mode.STOP)
    assert rig.t - t0 >= RELEASE_HOLD_S                          # ... and stayed down
    assert rig.gen.manoeuvre is rig.gen.tumbler                  # settling
    rig.up = tilted(3, 1, 5.0)                                   # landed: limb 3 up
    assert rig.run(SETTLE_S + 0.1, until=lambda: rig.gen.manoeuvre is None)
    assert rig.gen.tumbler.result == 'done: limb 3 up (tilt 5 deg) after 1 attempt(s)'
    assert rig.gen.requested == orientation_for(3, 1)            # the old top limb in front
    assert rig.gen.outcomes == [('tumble', rig.gen.tumbler.result, True)]
    assert 'tumble ended: done: limb 3 up (tilt 5 deg) after 1 attempt(s)' in rig.notices


def test_a_tumble_that_does_not_tip_fails_with_its_reason_after_its_attempts():
    rig = Rig(tumble_timeout=2.0)
    rig.run(0.2)
    assert rig.gen.tumble(rig.t, 2, attempts=2)[0]
    assert rig.run(30.0, until=lambda: rig.gen.manoeuvre is None)
    result = rig.gen.tumbler.result
    assert result == 'failed after 2 attempt(s): limb 1 did not come down in 2 s', result
    assert rig.gen.outcomes == [('tumble', result, False)]
    assert rig.modes[-1] is Mode.STOP


def test_a_moving_command_or_an_estop_cancels_a_tumble():
    rig = Rig()
    rig.run(0.2)
    rig.gen.tumble_role(rig.t, 'front')
    rig.run(0.5)
    rig.gen.offer(TeleopCommand(GaitCommand(Mode.FORWARD, 0.08, 0.08)), 'joy', rig.t)
    assert rig.gen.manoeuvre is None and rig.gen.tumbler.result == 'cancelled by joy'
    rig.run(0.1)
    assert rig.gen.outcomes == [('tumble', 'cancelled by joy', False)]


def test_a_tumble_needs_the_imu_and_a_limb_not_on_top():
    gen, _ = generator()
    assert gen.tumble(0.0, 2) == (False, 'no fresh IMU: the tumble needs to know which '
                                         'limb is up')
    rig = Rig()
    rig.run(0.2)
    assert rig.gen.tumble(rig.t, 1) == (False, 'limb 1 is already on top (tilt 0 deg)')
    with pytest.raises(ValueError, match='role must be one of front, left, right'):
        rig.gen.tumble_role(rig.t, 'body')


def test_self_correction_tumbles_onto_the_chosen_top_limb_by_default():
    rig = Rig()
    rig.up = tilted(3, 1, 2.0)                   # toppled: limb 3 up
    rig.run(1.0)
    ok, message = rig.gen.self_correct(rig.t)
    assert ok and message == 'tumble: limb 1 up (limb 3 is up now)', message
    assert rig.gen.requested == orientation_for(3, 1)
    rig.run(1.0)
    assert dict(zip(STATE_NAMES, rig.gen.step(rig.t).state))['self_correcting'] == 1.0


@pytest.mark.parametrize('top, came_from, goal, target, expected', [
    (3, 1, 2, 2, 4),    # the direct tumble 1 -> 2 failed, 3 came up: round by the other limb
    (4, 3, 4, 1, 1),    # reached the limb on the way: now the target
    (1, 3, 1, 1, 2),    # the target up but leaning: by a limb that is neither 1 nor 3
    (3, 2, 4, 1, 1),    # the tumble on the way failed: the direct one again
])
def test_a_failed_attempt_goes_round_by_another_limb(top, came_from, goal, target, expected):
    cos = np.array([0.1, 0.2, 0.9, 0.05])
    cos[top - 1] = 0.9
    if expected not in (target,):
        cos[expected - 1] = 0.3     # the other candidate lower
    assert _next_goal(top, came_from, goal, target, cos) == expected


def test_tumble_is_not_a_teleop_mode():
    values = [float(MODES.index(Mode.TUMBLE)), 0.0, 0.0]
    with pytest.raises(MalformedInput, match='mode tumble is not a teleop command'):
        TeleopCommand.from_values(COMMAND_NAMES[:3], values)


def test_self_correction_without_an_imu_falls_back_to_the_timed_turn():
    gen, _ = generator(self_correct_direction='left', self_correct_duration=2.0)
    assert gen.self_correct(0.0) == (True, 'self-correction: turn_left for 2 s (no IMU)')
    assert gen.manoeuvre is gen.correction
