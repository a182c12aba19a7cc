"""The gait tuner (tetrabot_ros.sim.tune, ``tetrabot tune``): its score, log, resume, file."""

import json

import pytest

from tetrabot_ros.model.params import load_params, read_gait_file
from tetrabot_ros.sim.study import Case, Motion, Study
from tetrabot_ros.sim.tune import (named_rate, score, SPEED_SCALE_MM_S, tune, TuneConfig,
                                   YAW_SCALE_RAD_S)
from tetrabot_ros.tools.cli import main


def motion(dx=0.0, dy=0.0, yaw=0.0, seconds=5.0):
    return Motion(seconds, dx, dy, yaw, max(abs(dx), abs(dy)), 1.0)


def test_the_named_way_rate_is_the_named_speed_and_at_most_zero_the_wrong_way():
    assert named_rate('forward', motion(dx=50.0)) == pytest.approx(10.0 / SPEED_SCALE_MM_S)
    assert named_rate('backward', motion(dx=-25.0)) == pytest.approx(5.0 / SPEED_SCALE_MM_S)
    assert named_rate('backward', motion(dx=25.0)) < 0.0
    assert named_rate('turn_right', motion(yaw=-1.0)) == pytest.approx(0.2 / YAW_SCALE_RAD_S)
    # yawing the named way while translating too much is not the named way: at most 0
    assert named_rate('turn_left', motion(dx=100.0, yaw=1.0)) == 0.0
    assert named_rate('forward', motion(dx=50.0, dy=40.0)) == 0.0


def test_the_score_is_the_least_p10_over_the_moving_cases():
    cases = [Case('forward', 0.08), Case('turn_left', 0.08), Case('stop', 0.0)]
    rows = [[motion(dx=50.0 + i), motion(yaw=0.5 + 0.1 * i), motion(dx=40.0)]
            for i in range(10)]
    study = Study(0, 0.08, [None] * 10, cases, rows, 5.0, 1.0, [], 0.0)
    assert score(study) == pytest.approx(min(1.0 + 0.9 * 0.02, 1.0 + 0.09 * 2))


def test_a_case_that_misses_the_named_way_in_some_samples_scores_that_much_less():
    cases = [Case('forward', 0.08)]
    rows = [[motion(dx=50.0 + i)] for i in range(8)]
    rows += [[motion(dx=-20.0)], [motion(dx=5.0, dy=40.0)]]   # wrong way; drifts
    study = Study(0, 0.08, [None] * 10, cases, rows, 5.0, 1.0, [], 0.0)
    p10 = 0.1 * (-4.0 / SPEED_SCALE_MM_S) + 0.9 * 0.0     # -4 mm/s and the drifter's 0
    assert score(study) == pytest.approx(p10 - 0.2)


def test_the_tuner_climbs_toward_the_best_gait_of_a_known_landscape(tmp_path):
    """CMA-ES maximises the score: a forward speed that peaks at lead 0.2 s, beta 1 is found."""
    pytest.importorskip('cma')

    def study(n, seed, params, rho, seconds, jobs=1, modes=None):
        miss = 10.0 * (params.shaped_lead_s - 0.2) ** 2 + 0.05 * (params.shaped_beta - 1) ** 2
        dx = 5.0 * 12.0 * (1.0 - miss)                         # mm in 5 s: 12 mm/s at best
        return Study(seed, rho, [None] * n, [Case('forward', rho)],
                     [[motion(dx=dx)] for _ in range(n)], seconds, 0.0, [], 0.0)

    config = TuneConfig(n=2, evaluations=40, popsize=4, seed=5,
                        space={'shaped_lead_s': (0.0, 0.3), 'shaped_beta': (-3.0, 3.0)})
    start = load_params(shaped_lead_s=0.0, shaped_beta=0.0)
    result = tune(start, config, tmp_path / 'log.jsonl', study=study)
    assert result.start['x'] == {'shaped_lead_s': 0.0, 'shaped_beta': 0.0}
    assert result.start['score'] == pytest.approx(0.66)          # 6.6 mm/s at the start
    assert result.best['score'] > 1.15                            # of the peak's 12 mm/s
    assert result.best_params.shaped_lead_s == pytest.approx(0.2, abs=0.07)
    assert result.best_params.shaped_beta == pytest.approx(1.0, abs=1.0)
    # and it converged there: its last generation is near the peak (a search that ran
    # away from it would still log a lucky best)
    logged = [json.loads(line) for line in (tmp_path / 'log.jsonl').read_text().splitlines()]
    assert min(r['score'] for r in logged[-4:]) > 1.1


pytest.importorskip('mujoco')
pytest.importorskip('cma')


@pytest.mark.slow
def test_a_short_tuner_run_writes_a_gait_file_that_round_trips_and_resumes(tmp_path, capsys):
    out, log = tmp_path / 'gait.yaml', tmp_path / 'log.jsonl'
    argv = ['tune', '-o', str(out), '--log', str(log), '--n', '1', '--seconds', '0.5',
            '--rho', '0.12', '--params', 'shaped_beta', 'heading_hold_gain', '--popsize', '2',
            '--seed', '3']
    assert main(argv + ['--evaluations', '3']) == 0
    lines = [json.loads(line) for line in log.read_text().splitlines()]
    assert 'header' in lines[0] and [r['i'] for r in lines[1:]] == [0, 1, 2]
    start, best = lines[1]['score'], max(r['score'] for r in lines[1:])
    gait = read_gait_file(out)
    assert gait['gait_profile'] == 'shaped' and best >= start    # the file holds the best
    best_x = max(lines[1:], key=lambda r: r['score'])['x']
    assert set(best_x) == {'shaped_beta', 'heading_hold_gain'}   # HOLD_SPACE on request
    assert load_params(**gait) == load_params(gait_profile='shaped', **best_x)
    # resumed: the logged three are not run again, one more is
    assert main(argv + ['--evaluations', '4']) == 0
    assert len(log.read_text().splitlines()) == 1 + 4
    assert '1 run now, 3 from the log' in capsys.readouterr().out
    # a log of another run is refused
    assert main(argv[:-2] + ['--seed', '4', '--evaluations', '4']) == 1


def test_a_tuner_of_some_modes_asks_the_study_for_them_and_logs_them(tmp_path):
    pytest.importorskip('cma')
    asked = []

    def study(n, seed, params, rho, seconds, jobs=1, modes=None):
        asked.append(modes)
        return Study(seed, rho, [None] * n, [Case('backward', rho)],
                     [[motion(dx=-20.0)] for _ in range(n)], seconds, 0.0, [], 0.0)

    config = TuneConfig(n=2, evaluations=3, popsize=2, modes=('backward',),
                        space={'shaped_lean_backward_rho': (-0.08, 0.08),
                               'heading_hold_gain_backward': (0.0, 6.0)})
    tune(load_params(), config, tmp_path / 'log.jsonl', study=study)
    assert asked == [('backward',)] * 3
    header = json.loads((tmp_path / 'log.jsonl').read_text().splitlines()[0])['header']
    assert header['modes'] == ['backward']
    assert 'modes' not in TuneConfig().header()       # the logs of every mode still resume
