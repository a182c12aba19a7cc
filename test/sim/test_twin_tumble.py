"""
Tumbles in the twin through the gait generator's core.

Each role's limb up, the self-correction from every top limb, and a seeded sample of
the randomised physics.

docs/tumble.md has the study at N = 64 and the argument that one (from, to) pair stands
for all twelve.
"""

from functools import lru_cache
import json

import pytest

from tetrabot_ros.model.gait import GaitCommand, Mode
from tetrabot_ros.model.params import load_params
from tetrabot_ros.sim.twin import Twin
from tetrabot_ros.tools.cli import main
from tetrabot_ros.tools.topple import _Driver, default_config, true_top_limb
from tetrabot_ros.tools.tumble import run_tumble

pytest.importorskip('mujoco')

pytestmark = pytest.mark.slow   # MuJoCo runs of a few simulated seconds each


@lru_cache(maxsize=None)
def tumbled(what):
    twin = Twin(load_params())
    try:
        return run_tumble(twin, what)
    finally:
        twin.close()


@pytest.mark.parametrize('role, limb', [('front', 2), ('left', 3), ('right', 4)])
def test_a_tumble_brings_the_limb_of_each_role_up_within_10_s(role, limb):
    t = tumbled(role)
    assert t.started and t.success and t.target == limb, t.numbers()
    assert t.top_before == 1 and t.top_after == limb and t.tilt_deg < 15.0, t.numbers()
    assert t.seconds < 10.0, t.numbers()
    assert t.orientation == (limb, 1), t.numbers()     # the old top limb now in front


@pytest.mark.parametrize('top', [2, 3, 4])
def test_self_correction_from_each_top_limb_ends_with_limb_1_up(top):
    """The robot is put on limb ``top`` by a tumble, then asked to right itself."""
    twin = Twin(load_params())
    try:
        driver = _Driver(twin, default_config())
        gen = driver.gen
        rest = GaitCommand(Mode.STOP)
        driver.run('settle', rest, 1.0)
        assert gen.tumble(driver.t, top)[0]
        driver.run('placed', rest, 15.0, until=lambda _: gen.manoeuvre is None)
        assert true_top_limb(twin) == top, gen.tumbler.result
        ok, message = gen.self_correct(driver.t)
        assert ok, message
        t0 = driver.t
        driver.run('self-correct', rest, 60.0, until=lambda _: gen.manoeuvre is None)
        assert gen.tumbler.result.startswith('done: limb 1 up'), gen.tumbler.result
        assert true_top_limb(twin) == 1 and twin.upright() > 0.966, twin.upright()  # 15 deg
        assert driver.t - t0 < 10.0
    finally:
        twin.close()


def test_tetrabot_twin_tumbles_in_a_seeded_sample_of_the_randomised_physics(capsys):
    """8 samples of the study's physics (N = 64 in docs/tumble.md: 64 of 64)."""
    assert main(['twin', '--tumble', 'front', '--randomize', '8', '--seed', '3',
                 '--jobs', '2', '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    # every sample tumbled at N = 64; one miss is left to another CPU's contact rounding
    assert out['n'] == 8 and out['successes'] >= 7, out['failures']
    assert out['within_10_s'] == out['successes'] and out['seconds']['max'] < 10.0, out


def test_self_correction_in_a_seeded_sample_of_the_randomised_physics(capsys):
    """6 samples, two from each of limbs 2, 3, 4 up (N = 64 in docs/tumble.md: 64 of 64)."""
    assert main(['twin', '--tumble', 'self-correct', '--randomize', '6', '--seed', '5',
                 '--jobs', '2', '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    assert out['n'] == 6 and out['successes'] >= 5, out['failures']
    assert out['seconds']['max'] < 10.0, out


def test_tetrabot_twin_runs_one_tumble(capsys):
    assert main(['twin', '--tumble', 'right', '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    assert out['success'] and out['top_after'] == 4, out
    assert main(['twin', '--tumble', 'right', '--topple', 'remap']) == 1
    assert '--tumble runs alone' in capsys.readouterr().err
