"""
Topple off the ledge, remap from the twin's IMU, self-correction (issue 11, item 4).

The stories run through the gait generator's core (``Generator``, defaults of the
node's table) into the twin on config/scenes/ledge.yaml; each is run once and cached
across the tests (a few seconds of wall time each).
"""

from dataclasses import replace
from functools import lru_cache
import json
import math
from pathlib import Path

import pytest

from tetrabot_ros.model.params import load_params
from tetrabot_ros.sim.scene import load_scene
from tetrabot_ros.sim.twin import Twin
from tetrabot_ros.tools.cli import main
from tetrabot_ros.tools.topple import default_config, run_self_correction, run_topple

pytest.importorskip('mujoco')

pytestmark = pytest.mark.slow   # MuJoCo runs of 20 to 40 simulated seconds

LEDGE = Path(__file__).resolve().parents[2] / 'config' / 'scenes' / 'ledge.yaml'
CONFIG = default_config()
#: The ledge scene's platform top [m] and its edge [m] in +X.
TOP, EDGE = 0.30, 0.30


def _twin():
    return Twin(load_params(), scene=load_scene(LEDGE))


@lru_cache(maxsize=None)
def topple(toward=None):
    """Return the Topple story, the front limb kept (None) or facing ``toward``."""
    twin = _twin()
    try:
        return run_topple(twin, CONFIG, toward=toward)
    finally:
        twin.close()


@lru_cache(maxsize=None)
def correction(method='tumble'):
    """Return the self-correction story by ``method`` (the default, or the paper's turn)."""
    twin = _twin()
    try:
        return run_self_correction(twin, replace(CONFIG, self_correct_method=method))
    finally:
        twin.close()


def test_the_robot_starts_standing_on_the_ledge():
    settle, crawl = topple().phases[:2]
    assert TOP < settle.xyz[-1][2] < TOP + 0.1, settle.xyz[-1]
    assert settle.upright[-1] > 0.99 and crawl.upright[0] > 0.95
    assert settle.xyz[-1][0] < EDGE - 0.2    # limb 2's tip (0.23 m ahead) still on top


def test_it_crawls_off_the_ledge_and_lands_resting_on_another_limb():
    r = topple()
    assert r.fell and 0.0 < r.t_fall < 20.0, r.numbers()
    landed = r.phases[2]
    assert landed.xyz[-1][0] > EDGE and landed.xyz[-1][2] < 0.1, landed.xyz[-1]
    assert r.top_limb != 1, r.numbers()
    # limb 1 now lies on the floor: about the tetrahedral angle from up, cos -1/3
    assert landed.upright[-1] < -0.2, r.numbers()
    assert r.rest_speed < 0.01 and r.rest_spin < 0.05, r.numbers()


def test_auto_orientation_picks_the_limb_the_twin_says_is_up():
    r = topple()
    assert r.picked_limb == r.top_limb and r.up_cos > 0.95, r.numbers()
    assert f'IMU: limb {r.top_limb} is up' in r.messages, r.messages
    assert any(m.startswith('remap to orientation') for m in r.messages), r.messages


def test_forward_after_the_remap_moves_away_from_the_ledge():
    """With the front limb set toward the open floor (+X), forward runs in the new frame."""
    r = topple(toward=(1.0, 0.0))
    dx, dy = r.forward
    assert dx > 0.05 and abs(dy) < 0.3 * dx, r.numbers()
    assert r.forward_upright > 0.9, r.numbers()     # still on the same limbs
    forward = r.phases[-1]
    assert forward.xyz[-1][0] > forward.xyz[0][0] + 0.03       # away from the ledge


def test_the_kept_front_limb_points_back_at_the_ledge():
    """
    auto_orientation keeps front limb 2; falling forward off the ledge turns it back.

    So forward in that orientation heads into the ledge wall (limb 2's tip lands 2 cm
    from it) and is blocked; its motion is reported (docs/twin.md), not asserted. The
    operator sets ``front_limb`` (the test above).
    """
    r = topple()
    assert r.front_limb == 2 and r.heading[0] < -0.5, r.numbers()


def test_self_correction_turns_away_from_the_topple_until_its_timeout():
    """What the twin does: Sec. V-F's turn spins the toppled robot, it stays on its side."""
    c = correction('turn')
    assert c.fell and c.upright_before < 0.0, c.numbers()
    assert c.turn in ('turn_left', 'turn_right') and c.result == 'timed out', c.numbers()
    assert c.seconds == pytest.approx(CONFIG.self_correct_timeout, abs=0.05), c.numbers()
    assert abs(c.yaw) > 0.5, c.numbers()          # it turns about up ...
    assert c.upright_after < 0.0, c.numbers()     # ... without rolling back onto limb 1


def test_the_paper_turn_does_not_right_the_robot():
    """
    The paper's turn spins the toppled robot about up and never rolls it.

    Measured: from the toppled pose (limb 1 at 110 deg from up) Sec. V-F's turn
    (turn_right, rho 0.08 m, 15 s): the turn gait moves the limbs in the plane of the
    floor, nothing lifts the centre of mass over a support edge (docs/twin.md). The
    default self-correction tumbles instead (below).
    """
    c = correction('turn')
    assert not c.righted and max(c.upright_before, c.upright_after) < 0.0, c.numbers()


def test_self_correction_rights_the_robot_by_tumbling_round_the_ledge_wall():
    """
    The default method tumbles limb 1 up, within 15 deg.

    Measured: the direct tumble
    (limb 3 up -> limb 1 up) leans limb 1 on the ledge wall (54 deg from up), so it goes
    round: limb 2 up, then limb 1 (3 attempts, 17.3 s; docs/tumble.md).
    """
    c = correction()
    assert c.fell and c.upright_before < 0.0 and c.turn == 'tumble', c.numbers()
    assert c.righted and c.upright_after > math.cos(math.radians(15.0)), c.numbers()
    assert c.result.endswith('after 3 attempt(s)'), c.numbers()


def test_tetrabot_twin_runs_the_topple_story(capsys):
    assert main(['twin', '--topple', 'remap', '--away', '--scene', str(LEDGE), '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    assert out['fell'] and out['picked_limb'] == out['top_limb'] != 1, out
    assert out['front_limb'] != 2 and out['forward_dx_m'] > 0.05, out
    assert main(['twin', '--topple', 'remap']) == 1
    assert '--topple needs a --scene with a ledge' in capsys.readouterr().err
