"""The twin's real-time meter and the camera rate it gives up first (tetrabot_ros.sim.pacing)."""

import math

import pytest
from tetrabot_ros.sim.pacing import CameraGovernor, RealTimeMeter


def run(governor, factor, wall_s, frames_per_step=1, dt=0.01, start=(0.0, 0.0)):
    """Step ``governor`` at ``factor`` for ``wall_s``; return its changes and the end times."""
    sim, wall = start
    changes = []
    while wall < start[1] + wall_s:
        sim, wall = sim + dt * factor, wall + dt
        change = governor.update(sim, wall, frames_per_step)
        if change is not None:
            changes.append(change)
    return changes, (sim, wall)


def test_a_twin_that_keeps_up_keeps_its_camera_rate():
    governor = CameraGovernor(30.0, 1.0)
    changes, _ = run(governor, 0.95, 20.0)
    assert changes == [] and governor.fps == 30.0 and governor.period == pytest.approx(1 / 30)


def test_a_slow_twin_halves_its_camera_rate_once_per_window_down_to_the_floor():
    governor = CameraGovernor(30.0, 1.0, min_fps=5.0, window_s=3.0)
    changes, _ = run(governor, 0.6, 20.0)
    assert [c.new_fps for c in changes] == [15.0, 7.5, 5.0]
    assert changes[0].old_fps == 30.0 and changes[0].factor == pytest.approx(0.6, abs=0.01)
    assert '0.60x real time (asked 1x) with the camera at 30 fps: camera lowered to 15 fps' \
        in str(changes[0])
    assert governor.fps == 5.0 and governor.lowered == changes


def test_no_lowering_while_nothing_is_rendered_or_the_camera_is_off():
    governor = CameraGovernor(30.0, 1.0)
    assert run(governor, 0.3, 10.0, frames_per_step=0)[0] == []
    off = CameraGovernor(0.0, 1.0)
    assert run(off, 0.3, 10.0)[0] == [] and off.period is None
    with pytest.raises(ValueError):
        CameraGovernor(30.0, 0.0)


def test_the_meter_gives_the_whole_run_factor():
    meter = RealTimeMeter()
    assert math.isnan(meter.totals()[2])
    for k in range(101):
        meter.update(2.0 + 0.63 * 0.1 * k, 50.0 + 0.1 * k)
    sim, wall, factor = meter.totals()
    assert (sim, wall) == (pytest.approx(6.3), pytest.approx(10.0))
    assert factor == pytest.approx(0.63)
