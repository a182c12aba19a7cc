"""
The twin's stereo calibration matches its rendered cameras (issue 11, the camera sensor).

The calibration is read from the compiled model (``sim.camera``); a box rendered at a
known distance must come out at that distance through vision's disparity -> depth,
the core ``stereo_depth`` runs.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from tetrabot_ros.model.params import load_params

pytest.importorskip('mujoco')

from tetrabot_ros.sim.camera import (EYES, FRAME_SIZE, main, stereo_baseline,  # noqa: E402
                                     stereo_calibration, true_depth)
from tetrabot_ros.sim.mjcf import STEREO_BASELINE  # noqa: E402
from tetrabot_ros.sim.scene import Box, Scene  # noqa: E402
from tetrabot_ros.sim.twin import Twin  # noqa: E402
from tetrabot_ros.vision.camera_info import load_calibration, parse_calibration  # noqa: E402
from tetrabot_ros.vision.depth import StereoDepth  # noqa: E402
from tetrabot_ros.vision.stereo_model import StereoModel  # noqa: E402

#: A wide, tall textured box whose front face is at x = FACE_X in the world.
FACE_X = 1.5
CONFIG = Path(__file__).resolve().parents[2] / 'config'
WALL = Box('wall', (0.1, 3.0, 1.2), (FACE_X + 0.05, 0.0, 0.6))


@pytest.fixture(scope='module')
def twin():
    """Return a twin facing the wall, settled at rest."""
    t = Twin(load_params(), scene=Scene((WALL,)))
    t.advance(0.5)
    yield t
    t.close()


def test_intrinsics_and_baseline_come_from_the_model(twin):
    left, right = stereo_calibration(twin.model)
    fovy = float(twin.model.camera('stereo_left').fovy[0])
    f = (FRAME_SIZE[1] / 2) / math.tan(math.radians(fovy) / 2)
    assert left.size == right.size == (FRAME_SIZE[0] // 2, FRAME_SIZE[1])
    for cal in (left, right):
        np.testing.assert_allclose(cal.k, [[f, 0, 159.5], [0, f, 119.5], [0, 0, 1]])
        np.testing.assert_array_equal(cal.r, np.eye(3))
        np.testing.assert_array_equal(cal.d, np.zeros(5))
    assert left.tx == 0.0
    assert right.tx == pytest.approx(-f * STEREO_BASELINE, rel=1e-9)
    assert stereo_baseline(twin.model) == pytest.approx(STEREO_BASELINE, abs=1e-12)
    model = StereoModel(left, right)        # what stereo_depth builds from camera_info
    assert model.baseline == pytest.approx(STEREO_BASELINE) and model.f == pytest.approx(f)


def test_files_round_trip_in_the_calibration_format(twin, tmp_path, capsys):
    assert main([str(tmp_path)]) == 0
    paths = capsys.readouterr().out.split()
    names = [p.rsplit('/', 1)[-1] for p in paths]
    assert names == ['twin_stereo_left.yaml', 'twin_stereo_right.yaml']
    for path, want in zip(paths, stereo_calibration(twin.model)):
        got = load_calibration(path)
        assert got.camera_name == want.camera_name
        for name in ('k', 'd', 'r', 'p'):
            np.testing.assert_array_equal(getattr(got, name), getattr(want, name))
        parse_calibration(open(path).read())            # plain camera_calibration_parsers


def test_swapped_eyes_are_refused(twin):
    with pytest.raises(ValueError, match='right of it'):
        stereo_baseline(twin.model, left=EYES[1], right=EYES[0])
    with pytest.raises(ValueError, match='no camera'):
        stereo_baseline(twin.model, left='nose')
    with pytest.raises(ValueError, match='even width'):
        stereo_calibration(twin.model, size=(641, 240))


@pytest.mark.parametrize('distance', [0.3, 0.5, 0.7, 1.0])
def test_a_box_at_a_known_distance_gives_that_distance(twin, distance):
    """Place the robot so the left eye is ``distance`` from the wall; depth must say so."""
    mujoco = twin._mj
    cam = twin.model.camera('stereo_left').id
    twin.data.qpos[0] += FACE_X - distance - twin.data.cam_xpos[cam][0]
    mujoco.mj_forward(twin.model, twin.data)
    axis = -twin.data.cam_xmat[cam].reshape(3, 3)[:, 2]
    assert axis[0] > math.cos(math.radians(2.0)), 'the eye should look along +X at rest'
    truth = distance / axis[0]                    # along the optical axis to the face
    depth = StereoDepth(StereoModel(*stereo_calibration(twin.model)))
    result = depth.process_frame(twin.stereo_frame(), 'rgb8')
    assert result.obstacle_range == pytest.approx(truth, rel=0.01)
    rendered = true_depth(twin)
    assert rendered.shape == (FRAME_SIZE[1], FRAME_SIZE[0] // 2)
    assert rendered[119:121, 159:161].mean() == pytest.approx(truth, rel=1e-3)
    # the nominal Hotpet file (fx = 260 px, a guess) does not fit the twin's camera
    nominal = StereoDepth(StereoModel(load_calibration(str(CONFIG / 'stereo_left.yaml')),
                                      load_calibration(str(CONFIG / 'stereo_right.yaml'))))
    wrong = nominal.process_frame(twin.stereo_frame(), 'rgb8').obstacle_range
    assert not wrong == pytest.approx(truth, rel=0.05)
