"""
Each gait moves the robot the way it is named, measured in the twin (issue 11, 1-3).

Runs are short (a settle second, then a few gait periods); the turn rates are taken
over whole periods after the first two, so the start phase does not count. The gaits
run on the default pressure map, ``common_mode`` (docs/twin.md; the paper's
``linear`` map is compared in benchmarks/bench_pressure_map.py).
"""

from functools import lru_cache
import json
import math

import numpy as np
import pytest

from tetrabot_ros.model.gait import GaitCommand, Mode
from tetrabot_ros.model.params import load_params

pytest.importorskip('mujoco')

from tetrabot_ros.sim.drive import run_gait, summary  # noqa: E402
from tetrabot_ros.sim.twin import Twin  # noqa: E402

pytestmark = pytest.mark.slow   # MuJoCo runs of several simulated seconds each

#: Simulated seconds per run: five periods at tau 100, three at tau 400.
SECONDS = {100: 5.0, 400: 12.0}


@lru_cache(maxsize=None)
def run(mode, rho_left, rho_right, tau, seconds=None, gait=()):
    """Return (Run, summary) of one gait in the twin, cached; ``gait``: (name, value) pairs."""
    params = load_params().replace(gait_period_ticks=float(tau), **dict(gait))
    twin = Twin(params)
    result = run_gait(twin, GaitCommand(Mode(mode), rho_left, rho_right),
                      seconds or SECONDS[tau])
    twin.close()
    return result, summary(result)


def steady_yaw_rate(result, tau):
    """Return the yaw rate [rad/s] over the whole periods after the first two."""
    period = tau * load_params().tick
    i0 = int(round(2 * period / load_params().tick))
    return (result.yaw[-1] - result.yaw[i0]) / (result.t[-1] - result.t[i0])


@pytest.mark.parametrize('tau', [100, 400])
def test_forward_moves_plus_x(tau):
    _, s = run('forward', 0.08, 0.08, tau)
    assert s['dx_m'] > 0.02 and abs(s['dy_m']) < 0.1 * s['dx_m'], s
    assert abs(s['yaw_rad']) < math.radians(5) and s['upright'] > 0.95, s


@pytest.mark.parametrize('tau', [
    pytest.param(100, marks=pytest.mark.xfail(strict=True, reason=(
        'measured: at tau = 100 (1 Hz) backward drifts +X (+104 mm in 5 s; +30 mm on the '
        'linear map, whose clipping weakens every stroke); a 10 ms regulator makes it '
        'worse (+139 mm), so not the ITV3050 lag but the limb dynamics at 1 Hz; at tau = '
        '400 it goes -X. docs/twin.md'))),
    400])
def test_backward_moves_minus_x(tau):
    _, s = run('backward', 0.08, 0.08, tau)
    assert s['dx_m'] < -0.005 and abs(s['dy_m']) < 0.2 * abs(s['dx_m']), s
    assert s['upright'] > 0.95, s


@pytest.mark.parametrize('tau', [100, 400])
def test_turns_spin_the_named_way_in_place_and_mirror(tau):
    left, s_left = run('turn_left', 0.08, 0.08, tau)
    right, s_right = run('turn_right', 0.08, 0.08, tau)
    w_left, w_right = steady_yaw_rate(left, tau), steady_yaw_rate(right, tau)
    assert w_left > 0.01 and w_right < -0.01, (w_left, w_right)      # CCW, CW
    assert abs(w_left + w_right) < 0.1 * abs(w_left), (w_left, w_right)
    for s in (s_left, s_right):
        assert math.hypot(s['dx_m'], s['dy_m']) < 0.01, s


@pytest.mark.parametrize('tau', [
    pytest.param(100, marks=pytest.mark.xfail(strict=True, reason=(
        'measured: at tau = 100 rho3 0.04 / rho4 0.10 goes left (+139 mm x, +146 mm y in '
        '5 s) but the heading turns right (-0.035 rad; +0.187 rad on the linear map, whose '
        'clipping cut the larger stroke most; -0.259 rad with a 10 ms regulator); the '
        'fast strokes move the robot by their dynamics, as backward; at tau = 400 it '
        'curves left. docs/twin.md'))),
    400])
def test_turning_while_moving_curves_to_the_commanded_side_mirrored(tau):
    _, left = run('forward', 0.04, 0.10, tau)       # smaller left stride: curve left
    _, right = run('forward', 0.10, 0.04, tau)
    assert left['dx_m'] > 0.01 and left['yaw_rad'] > math.radians(3), left
    assert right['dx_m'] > 0.01 and right['yaw_rad'] < -math.radians(3), right
    for key, sign in (('dx_m', 1), ('dy_m', -1), ('yaw_rad', -1)):
        assert abs(left[key] - sign * right[key]) <= 0.1 * abs(left[key]) + 1e-4, key


#: The shaped profile at the paper's tau with the front limb steering in curves.
STEERING = (('gait_profile', 'shaped'), ('shaped_curve_steer', 1.0))


def test_the_front_limb_steers_a_curve_to_the_commanded_side_at_tau_100():
    """What the paper's curve lacks at tau = 100 (the xfail above), a steering front limb gives."""
    _, left = run('forward', 0.04, 0.10, 100, gait=STEERING)
    _, right = run('forward', 0.10, 0.04, 100, gait=STEERING)
    assert left['dx_m'] > 0.01 and left['yaw_rad'] > math.radians(3), left
    assert right['dx_m'] > 0.01 and right['yaw_rad'] < -math.radians(3), right
    for key, sign in (('dx_m', 1), ('dy_m', -1), ('yaw_rad', -1)):
        assert abs(left[key] - sign * right[key]) <= 0.1 * abs(left[key]) + 1e-4, key


def test_shaped_turns_mirror_from_the_first_tick():
    """
    Over the first period after the command the shaped turns are mirrors in the twin.

    The paper's turn_right is turn_left's mirror half a period later: over the first
    second they yaw -0.047 and -0.362 rad; the shaped profile's start where the mirror
    does (docs/gait_search.md).
    """
    shaped = (('gait_profile', 'shaped'),)
    _, left = run('turn_left', 0.08, 0.08, 100, seconds=1.0, gait=shaped)
    _, right = run('turn_right', 0.08, 0.08, 100, seconds=1.0, gait=shaped)
    assert abs(left['yaw_rad']) > 0.01, left
    # measured here: equal to 3e-8 of the yaw; the bound leaves the float rounding of
    # another CPU's contact solver room, far under the paper's 0.3 rad difference
    assert abs(left['yaw_rad'] + right['yaw_rad']) <= 1e-3 * abs(left['yaw_rad']), (left, right)
    assert abs(left['dy_m'] + right['dy_m']) <= 1e-5, (left, right)


@pytest.mark.parametrize('tau', [100, 400])
def test_stop_does_not_drift(tau):
    result, s = run('stop', 0.08, 0.08, tau, seconds=10.0)
    assert np.hypot(*result.xy.T).max() < 0.002, s
    assert np.abs(result.yaw).max() < math.radians(1.0), s


def test_speed_grows_with_rho():
    """The paper's proportional control: forward speed rises with rho over [0.02, 0.12] m."""
    rhos = (0.02, 0.04, 0.06, 0.08, 0.10, 0.12)
    speeds = [run('forward', r, r, 100)[1]['dx_m'] for r in rhos]
    assert all(b > a for a, b in zip(speeds, speeds[1:])), dict(zip(rhos, speeds))


def test_the_speed_plot_is_made_by_tetrabot_twin_sweep(capsys, tmp_path):
    """``tetrabot twin --sweep`` writes docs/twin_speed_vs_rho.png's plot (here short runs)."""
    from tetrabot_ros.tools.cli import main

    png = tmp_path / 'speed.png'
    assert main(['twin', '--sweep', str(png), '--seconds', '0.5', '--pressure-map',
                 'common_mode', '--json']) == 0
    rates = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert {(r['mode'], r['rho_m']) for r in rates} == {
        (m, rho) for m in ('forward', 'backward', 'turn_left', 'turn_right')
        for rho in (0.02, 0.04, 0.06, 0.08, 0.10, 0.12)}
    assert {r['pressure_map'] for r in rates} == {'common_mode'}
    assert png.stat().st_size > 10000
