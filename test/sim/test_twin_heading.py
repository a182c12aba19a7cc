"""
The heading hold of straight crawls (model/heading.py) in the twin, fed by its IMU.

On a side slope the crawl slides downhill; the study's misses of forward and backward
are that drift. Two samples of the study's physics (seed 0) whose drift breaks the named
way with the hold off keep it with the hold on; on a level floor of the nominal physics
(no yaw to correct) the hold changes nothing.
"""

from conftest import ROOT
import pytest

from tetrabot_ros.model.params import load_params, read_gait_file

pytest.importorskip('mujoco')

from tetrabot_ros.sim import study  # noqa: E402

pytestmark = pytest.mark.slow   # MuJoCo runs of several simulated seconds each

#: The tuner's gait (docs/gait_search.md) and the hold's gains of docs/gaits/tuned_hold.yaml.
TUNED = read_gait_file(ROOT / 'docs' / 'gaits' / 'tuned.yaml')
HOLD = {'heading_hold_gain': 1.5, 'heading_hold_gain_backward': 1.5, 'heading_ferry': 6.0,
        'heading_max_steer': 0.25}


def motion(physics, mode, hold):
    params = load_params(**TUNED, **(HOLD if hold else {}))
    return study.run_case(physics, study.Case(mode, 0.08), params, 5.0)


def test_the_documented_gait_file_is_the_tuned_gait_with_these_gains():
    with_hold = read_gait_file(ROOT / 'docs' / 'gaits' / 'tuned_hold.yaml')
    assert load_params(**with_hold) == load_params(**TUNED, **HOLD)


@pytest.mark.parametrize('mode', ['forward', 'backward'])
def test_on_a_level_floor_the_hold_changes_nothing(mode):
    off, on = (motion(study.Physics(), mode, hold) for hold in (False, True))
    assert on.dx_mm == pytest.approx(off.dx_mm, abs=0.5), (off, on)
    assert abs(on.dy_mm) < 0.5 and abs(on.yaw_rad) < 1e-3, on


@pytest.mark.parametrize('mode', ['forward', 'backward'])
@pytest.mark.parametrize('sample', [5, 9])
def test_on_a_side_slope_the_hold_keeps_the_named_way(mode, sample):
    physics = study.sample_physics(16, 0)[sample]
    assert physics.floor_tilt_deg > 2.0                  # a slope the study draws
    off, on = (motion(physics, mode, hold) for hold in (False, True))
    assert not study.moves_named_way(mode, off), off     # drift > a third of the advance
    assert study.moves_named_way(mode, on), on
    assert abs(on.dy_mm) < abs(off.dy_mm), (off, on)
