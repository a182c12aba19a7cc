"""Self-correction, Sec. V-F (tetrabot_ros.core.self_correction)."""

import numpy as np

from tetrabot_ros.core.self_correction import SelfCorrection
from tetrabot_ros.model.gait import GaitCommand, Mode
from tetrabot_ros.model.kinematics import rot_x


def toppled(roll):
    """Up in the robot frame after rolling by ``roll`` about +X (roll < 0: left side down)."""
    return rot_x(roll).T @ np.array([0.0, 0.0, 1.0])


def test_self_correction_direction_comes_from_the_tilt():
    c = SelfCorrection(rho=0.08, duration=2.0, timeout=10.0, tolerance=0.3)
    left_down = toppled(-1.0)
    assert left_down[1] < 0.0
    started, message = c.start(0.0, left_down)
    assert started and c.turn is Mode.TURN_RIGHT and 'until upright' in message
    assert c.update(1.0, left_down) == GaitCommand(Mode.TURN_RIGHT, 0.08, 0.08)
    assert c.update(1.1, toppled(-0.2)) is None and c.result == 'upright'
    assert c.start(2.0, toppled(1.0))[0] and c.turn is Mode.TURN_LEFT
    assert c.update(12.5, toppled(1.0)) is None and c.result == 'timed out'


def test_self_correction_without_imu_runs_for_its_duration():
    c = SelfCorrection(rho=0.05, duration=2.0, timeout=10.0, tolerance=0.3,
                       default_turn=Mode.TURN_LEFT)
    assert c.start(5.0, None)[0]
    assert c.update(6.9).mode is Mode.TURN_LEFT
    assert c.update(7.0) is None and c.result == 'done'


def test_self_correction_when_upright_does_nothing():
    c = SelfCorrection(rho=0.05, duration=2.0, timeout=10.0, tolerance=0.3)
    assert c.start(0.0, np.array([0.0, 0.0, 1.0])) == (False, 'already upright')
    assert not c.active and c.update(0.1) is None
