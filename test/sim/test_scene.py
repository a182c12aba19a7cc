"""Scene files: where the robot starts, the ground under it, the ledge scene, errors."""

from pathlib import Path
import re

import pytest

from tetrabot_ros.model.params import load_params
from tetrabot_ros.sim.mjcf import build_mjcf
from tetrabot_ros.sim.scene import load_scene, parse_scene, Scene, SceneError

LEDGE = Path(__file__).resolve().parents[2] / 'config' / 'scenes' / 'ledge.yaml'
PLATFORM = {'name': 'p', 'size': [1.0, 0.4, 0.2], 'pos': [0.0, 0.0, 0.1]}


def hub_start(scene):
    """Return the hub's start position in the MJCF of ``scene``."""
    text = build_mjcf(load_params().limb_length, scene=scene)
    return [float(v) for v in re.search(r'<body name="hub" pos="([^"]+)"', text)[1].split()]


def test_the_start_point_defaults_to_the_origin_and_is_read():
    assert parse_scene({}).start == (0.0, 0.0) and Scene().start == (0.0, 0.0)
    assert parse_scene({'start': [0.5, -0.25]}).start == (0.5, -0.25)


def test_the_ground_under_a_point_is_the_highest_box_top_over_it():
    scene = parse_scene({'boxes': [PLATFORM, {'size': [0.2, 0.2, 0.5],
                                              'pos': [0.4, 0.0, 0.25]}]})
    assert scene.ground_under(0.0, 0.0) == pytest.approx(0.2)
    assert scene.ground_under(0.0, 0.3) == 0.0              # beside it: the floor
    assert scene.ground_under(0.45, 0.0) == pytest.approx(0.5)
    turned = parse_scene({'boxes': [dict(PLATFORM, yaw=1.5707963)]})
    assert turned.ground_under(0.0, 0.45) == pytest.approx(0.2)
    assert turned.ground_under(0.45, 0.0) == 0.0


def test_the_robot_starts_on_the_box_under_its_start_point():
    floor = hub_start(None)
    on_top = hub_start(parse_scene({'boxes': [PLATFORM]}))
    assert on_top == pytest.approx([0.0, 0.0, floor[2] + 0.2])
    moved = hub_start(parse_scene({'boxes': [PLATFORM], 'start': [2.0, 1.0]}))
    assert moved == pytest.approx([2.0, 1.0, floor[2]])


def test_the_ledge_scene_has_the_robot_on_a_platform_with_its_edge_ahead():
    scene = load_scene(LEDGE)
    (box,) = scene.boxes
    top = box.pos[2] + box.size[2] / 2.0
    edge = box.pos[0] + box.size[0] / 2.0
    assert scene.ground_under(*scene.start) == pytest.approx(top)
    assert top > load_params().limb_length         # higher than a limb reaches down
    assert 0.23 < edge - scene.start[0] < 0.4      # just ahead of limb 2's tip


@pytest.mark.parametrize('data, words', [
    ({'start': [0, 0, 0]}, r'start must be a list of two numbers'),
    ({'start': [0, float('nan')]}, r'start must hold finite numbers'),
    ({'begin': [0, 0]}, r'unknown key.*"start"'),
])
def test_start_errors_name_the_file_and_field(data, words):
    with pytest.raises(SceneError, match='scene.yaml: ' + words):
        parse_scene(data, 'scene.yaml')
