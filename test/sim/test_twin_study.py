"""
The robustness study (docs/twin_study.md): its sampler, its one definition, its report.

The sampler and the definition are pure and fast; one tiny real study runs through
``tetrabot twin --randomize`` in two processes and is checked against the same study
run in this process.
"""

from dataclasses import asdict, fields
import json
import math

import numpy as np
import pytest

from tetrabot_ros.sim.drive import Run
from tetrabot_ros.sim.mjcf import build_mjcf, GRAVITY, gravity, TwinParams
from tetrabot_ros.sim.study import (cases, Motion, moves_named_way, percentiles, Physics,
                                    RANGES, sample_physics)


# --- the sampler -------------------------------------------------------------------------
def test_the_samples_stay_in_the_stated_ranges_and_make_valid_twins():
    samples = sample_physics(300, seed=3)
    nominal = TwinParams()
    for name, (low, high, _, _) in RANGES.items():
        values = np.array([getattr(s, name) for s in samples])
        assert values.min() >= low and values.max() <= high, name
        assert values.max() - values.min() > 0.8 * (high - low), name   # the range is used
    directions = np.array([s.floor_tilt_direction_deg for s in samples])
    assert directions.min() >= -180.0 and directions.max() < 180.0
    for s in samples:
        tp = s.twin_params()          # TwinParams checks itself (hub mass > 0, ...)
        assert 0.75 * nominal.limb_mass - 1e-12 <= tp.limb_mass <= 1.25 * nominal.limb_mass
        assert 0.75 * nominal.total_mass - 1e-12 <= tp.total_mass <= 1.25 * nominal.total_mass
        assert tp.stiffness_per_bar / nominal.stiffness_per_bar == pytest.approx(
            tp.stiffness_vented / nominal.stiffness_vented)
        assert math.degrees(tp.floor_tilt) <= 3.0 + 1e-9
        assert tp.segments == nominal.segments and tp.timestep == nominal.timestep


def test_the_samples_are_reproducible_by_seed_and_do_not_depend_on_how_many():
    assert sample_physics(6, seed=11) == sample_physics(6, seed=11)
    assert sample_physics(3, seed=11) == sample_physics(6, seed=11)[:3]
    assert sample_physics(3, seed=12) != sample_physics(3, seed=11)


def test_the_nominal_sample_is_the_nominal_twin():
    assert Physics().twin_params() == TwinParams()
    assert gravity(TwinParams()) == (0.0, 0.0, -GRAVITY)
    assert 'gravity="0 0 -9.81"' in build_mjcf(0.24)


def test_a_tilted_floor_tilts_gravity_downhill_keeping_its_size():
    g = np.array(gravity(TwinParams(floor_tilt=math.radians(3.0),
                                    floor_tilt_direction=math.radians(90.0))))
    assert np.linalg.norm(g) == pytest.approx(GRAVITY)
    assert math.degrees(math.acos(-g[2] / GRAVITY)) == pytest.approx(3.0)
    assert abs(g[0]) < 1e-12 and g[1] > 0.0            # downhill toward +Y
    with pytest.raises(ValueError, match='floor_tilt'):
        TwinParams(floor_tilt=-0.1)


def test_every_mode_at_both_radii_and_stop_once():
    labels = [c.label for c in cases(0.08, 0.12)]
    assert labels[-1] == 'stop' and len(labels) == 13 and len(set(labels)) == 13
    assert len(cases(0.12, 0.12)) == 7
    curve = {c.mode: c.command() for c in cases(0.08, 0.12)[:6]}
    assert (curve['curve_left'].rho_left, curve['curve_left'].rho_right) == (0.04, 0.08)
    assert (curve['curve_right'].rho_left, curve['curve_right'].rho_right) == (0.08, 0.04)


def test_a_study_of_some_modes_has_only_their_cases():
    assert [c.label for c in cases(0.08, 0.12, ('backward',))] == ['backward 0.08',
                                                                   'backward 0.12']
    assert [c.label for c in cases(0.08, 0.12, ('stop', 'turn_left'))] == [
        'turn_left 0.08', 'turn_left 0.12', 'stop']
    with pytest.raises(ValueError, match='backwards'):
        cases(0.08, 0.12, ('backwards',))


# --- the definition, on hand-made trajectories ------------------------------------------
def motion(dx_mm=0.0, dy_mm=0.0, yaw_rad=0.0, seconds=5.0, upright=1.0, bump_mm=0.0):
    """Return the Motion of a straight, even run to (dx, dy, yaw), out by ``bump_mm`` midway."""
    t = np.linspace(0.0, seconds, 501)
    s = t / seconds
    xy = 1e-3 * np.stack([dx_mm * s + bump_mm * np.sin(np.pi * s), dy_mm * s], axis=1)
    run = Run(t, xy, yaw_rad * s, np.full(t.shape, upright), 0, 0, 1.0)
    return Motion.of_run(run)


def test_a_hand_made_run_measures_as_made():
    m = motion(dx_mm=-30.0, dy_mm=10.0, yaw_rad=0.5, seconds=5.0)
    assert m.speed('backward') == pytest.approx(6.0)
    assert m.speed('forward') == pytest.approx(-6.0)
    assert m.speed('turn_left') == pytest.approx(math.hypot(30.0, 10.0) / 5.0)
    assert m.drift_mm_s == pytest.approx(2.0) and m.yaw_rate == pytest.approx(0.1)
    assert m.excursion_mm == pytest.approx(math.hypot(30.0, 10.0))


@pytest.mark.parametrize('mode, sign', [('forward', 1.0), ('backward', -1.0)])
def test_straight_modes_advance_their_way_at_three_times_the_drift(mode, sign):
    assert moves_named_way(mode, motion(dx_mm=sign * 10.5))            # 2.1 mm/s
    assert not moves_named_way(mode, motion(dx_mm=sign * 9.5))         # 1.9 mm/s
    assert not moves_named_way(mode, motion(dx_mm=-sign * 30.0))       # the other way
    for dy in (9.9, -9.9):
        assert moves_named_way(mode, motion(dx_mm=sign * 30.0, dy_mm=dy))
    for dy in (10.1, -10.1):
        assert not moves_named_way(mode, motion(dx_mm=sign * 30.0, dy_mm=dy))


@pytest.mark.parametrize('mode, sign', [('turn_left', 1.0), ('turn_right', -1.0)])
def test_turns_yaw_their_way_at_005_rad_s_without_translating(mode, sign):
    assert moves_named_way(mode, motion(yaw_rad=sign * 0.26))          # 0.052 rad/s
    assert not moves_named_way(mode, motion(yaw_rad=sign * 0.24))      # 0.048 rad/s
    assert not moves_named_way(mode, motion(yaw_rad=-sign * 1.0))      # the other way
    assert moves_named_way(mode, motion(dx_mm=30.0, dy_mm=-39.0, yaw_rad=sign))   # 9.8 mm/s
    assert not moves_named_way(mode, motion(dx_mm=30.0, dy_mm=-41.0, yaw_rad=sign))


@pytest.mark.parametrize('mode, sign', [('curve_left', 1.0), ('curve_right', -1.0)])
def test_curves_advance_and_yaw_toward_the_slower_limb(mode, sign):
    assert moves_named_way(mode, motion(dx_mm=50.0, dy_mm=sign * 20.0, yaw_rad=sign * 0.06))
    assert not moves_named_way(mode, motion(dx_mm=50.0, yaw_rad=sign * 0.04))   # 0.008
    assert not moves_named_way(mode, motion(dx_mm=50.0, yaw_rad=-sign * 0.2))   # wrong side
    assert moves_named_way(mode, motion(dx_mm=10.5, yaw_rad=sign * 0.2))
    assert not moves_named_way(mode, motion(dx_mm=9.5, yaw_rad=sign * 0.2))
    assert not moves_named_way(mode, motion(dx_mm=-50.0, yaw_rad=sign * 0.2))


def test_stop_stays_within_2_mm_per_5_s_at_every_moment():
    assert moves_named_way('stop', motion(dx_mm=1.9))
    assert not moves_named_way('stop', motion(dx_mm=2.1))
    assert not moves_named_way('stop', motion(bump_mm=2.1))           # out and back: fails
    assert moves_named_way('stop', motion(dx_mm=3.9, seconds=10.0))   # 4 mm in 10 s
    assert not moves_named_way('stop', motion(dx_mm=4.1, seconds=10.0))
    assert not moves_named_way('stop', motion(dx_mm=2.1, seconds=1.0))   # at least 2 mm


def test_a_toppled_robot_moves_no_named_way():
    assert moves_named_way('forward', motion(dx_mm=50.0, upright=0.51))
    assert not moves_named_way('forward', motion(dx_mm=50.0, upright=0.49))
    assert not moves_named_way('stop', motion(upright=0.3))
    with pytest.raises(ValueError, match='unknown study mode'):
        moves_named_way('sideways', motion())


def test_percentiles_interpolate_as_numpy():
    assert percentiles(range(11)) == pytest.approx({'p10': 1.0, 'p50': 5.0, 'p90': 9.0})


# --- a tiny real study --------------------------------------------------------------------
@pytest.mark.slow    # 2 samples x 13 runs of 1.5 simulated seconds, twice
def test_a_tiny_study_through_the_cli_reports_its_runs_the_same_in_any_number_of_jobs(
        capsys, tmp_path):
    pytest.importorskip('mujoco')
    from tetrabot_ros.model.params import load_params
    from tetrabot_ros.sim.study import report, run_study
    from tetrabot_ros.tools.cli import main

    png = tmp_path / 'study.png'
    assert main(['twin', '--randomize', '2', '--seed', '5', '--seconds', '0.5', '--jobs', '2',
                 '--plot', str(png), '--json']) == 0
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert '[26/26]' in captured.err                     # progress, off stdout
    assert 0 < png.stat().st_size < 300_000
    assert out['n'] == 2 and out['seed'] == 5 and out['jobs'] == 2
    assert [c['label'] for c in out['cases']] == [c.label for c in cases(0.08, 0.12)]
    assert [s['physics'] for s in out['samples']] == [asdict(p) for p in sample_physics(2, 5)]
    for j, case in enumerate(out['cases']):
        runs = [s['runs'][j] for s in out['samples']]
        assert {r['mode'] for r in runs} == {case['mode']}
        assert case['fraction_named_way'] == pytest.approx(np.mean([r['named_way'] for r in runs]))
        for key in ('speed_mm_s', 'yaw_rate_rad_s', 'drift_mm_s'):
            values = [r[key] for r in runs]
            assert [case[key][p] for p in ('p10', 'p50', 'p90')] == pytest.approx(
                np.percentile(values, (10, 50, 90)).tolist(), abs=1e-12)
        for r in runs:
            m = Motion(**{f.name: r[f.name] for f in fields(Motion)})
            assert r['named_way'] == moves_named_way(case['mode'], m)
            assert r['speed_mm_s'] == pytest.approx(m.speed(case['mode']))
            assert r['seconds'] == pytest.approx(0.5)

    alone = report(run_study(2, 5, load_params(), 0.08, 0.5, jobs=1))
    for one, two in zip(alone['samples'], out['samples']):
        for a, b in zip(one['runs'], two['runs']):
            assert (a['mode'], a['named_way']) == (b['mode'], b['named_way'])
            numbers = [k for k, v in a.items() if isinstance(v, float)]
            assert [a[k] for k in numbers] == pytest.approx([b[k] for k in numbers],
                                                            rel=1e-9, abs=1e-9)


def test_the_cli_study_of_some_modes_runs_only_their_cases(capsys, tmp_path):
    pytest.importorskip('mujoco')
    from tetrabot_ros.tools.cli import main

    assert main(['twin', '--randomize', '1', '--seconds', '0.2', '--jobs', '1', '--modes',
                 'backward', 'stop', '--plot', str(tmp_path / 's.png'), '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    assert [c['label'] for c in out['cases']] == ['backward 0.08', 'backward 0.12', 'stop']
    assert main(['twin', '--randomize', '1', '--modes', 'sideways']) == 1   # a ValueError
    assert 'sideways' in capsys.readouterr().err
    assert main(['twin', '--modes', 'stop']) == 1
