"""
Depth in the loop (issue 11, 5): crawling toward a box, obstacle_range tracks the truth.

The twin crawls forward (rho 0.12 m, tau 100) toward the textured box of
config/scenes/box_ahead.yaml; every 0.05 s of simulated time its stereo frame goes
through vision's StereoDepth (the core ``stereo_depth`` runs) with the twin's
calibration. Limb 1 carries the camera and bends with the gait, so the view pitches
by tens of degrees and often takes in the floor. Two truths, each what obstacle_range
is defined as (stereo_depth's docstring: the range_percentile of the depths in the
central range_roi_width x range_roi_height of the image), computed here from a true
depth image of the left eye:

- ``scene``: the depth MuJoCo renders (box, floor, everything);
- ``box``: each pixel's ray meets the box's front face (geometry), NaN elsewhere: the
  true distance to the box.
"""

from functools import lru_cache
import math
from pathlib import Path

import numpy as np
import pytest

from tetrabot_ros.model.gait import GaitCommand, Mode
from tetrabot_ros.model.params import load_params

pytest.importorskip('mujoco')

from tetrabot_ros.sim.camera import stereo_calibration, true_depth  # noqa: E402
from tetrabot_ros.sim.drive import run_gait  # noqa: E402
from tetrabot_ros.sim.scene import load_scene  # noqa: E402
from tetrabot_ros.sim.twin import Twin  # noqa: E402
from tetrabot_ros.vision.depth import StereoDepth  # noqa: E402
from tetrabot_ros.vision.stereo_model import StereoModel  # noqa: E402

pytestmark = pytest.mark.slow   # about 7 s simulated with 130 stereo frames

SCENE = Path(__file__).resolve().parents[2] / 'config' / 'scenes' / 'box_ahead.yaml'
NEAR, FAR = 0.3, 1.0
#: Distance bins [m] each of which must meet the median.
BINS = (0.3, 0.5, 0.7, 1.0)


class _Reached(Exception):
    """The camera is closer to the box than NEAR: the run has covered the range."""


def defined_range(depth, rp):
    """Return obstacle_range as defined, of a depth image [m] (NaN: none), RangeParams ``rp``."""
    height, width = depth.shape
    w, h = round(width * rp.roi_width), round(height * rp.roi_height)
    region = depth[(height - h) // 2:(height - h) // 2 + h, (width - w) // 2:(width - w) // 2 + w]
    values = region[np.isfinite(region)]
    if values.size < rp.min_valid * region.size:
        return math.inf
    near = float(np.percentile(values, rp.percentile, method='nearest'))
    return near if near <= rp.max_range else math.inf


def box_depth(twin, box, calibration):
    """Return the Z depth [m] at which each left-eye pixel's ray meets ``box``'s -X face."""
    cam = twin.model.camera('stereo_left').id
    origin = twin.data.cam_xpos[cam]
    rot = twin.data.cam_xmat[cam].reshape(3, 3)     # MuJoCo camera: x right, y up, -z ahead
    k = calibration.k
    v, u = np.mgrid[0:calibration.height, 0:calibration.width]
    rays = np.stack(((u - k[0, 2]) / k[0, 0], -(v - k[1, 2]) / k[1, 1],
                     -np.ones(u.shape)), axis=-1) @ rot.T   # world, unit optical Z
    face_x = box.pos[0] - box.size[0] / 2.0
    with np.errstate(divide='ignore', invalid='ignore'):
        z = (face_x - origin[0]) / rays[..., 0]
    hit = origin + z[..., None] * rays
    inside = ((z > 0) & (np.abs(hit[..., 1] - box.pos[1]) <= box.size[1] / 2.0) &
              (np.abs(hit[..., 2] - box.pos[2]) <= box.size[2] / 2.0))
    return np.where(inside, z, np.nan).astype(np.float32)


@lru_cache(maxsize=None)
def crawl(every_ticks=5, limit_s=20.0):
    """Return rows (t, measured, scene truth, box truth, pitch deg) while crawling ahead."""
    scene = load_scene(SCENE)
    twin = Twin(load_params(), scene=scene)
    calibration = stereo_calibration(twin.model)
    depth = StereoDepth(StereoModel(*calibration))
    cam = twin.model.camera('stereo_left').id
    rows = []

    def sample(twin, i):
        if i % every_ticks:
            return
        measured = depth.process_frame(twin.stereo_frame(), 'rgb8').obstacle_range
        scene_truth = defined_range(true_depth(twin), depth.range_params)
        box_truth = defined_range(box_depth(twin, scene.boxes[0], calibration[0]),
                                  depth.range_params)
        axis = -twin.data.cam_xmat[cam].reshape(3, 3)[:, 2]
        rows.append((twin.t, measured, scene_truth, box_truth,
                     math.degrees(math.asin(axis[2]))))
        ahead = scene.boxes[0].pos[0] - scene.boxes[0].size[0] / 2 - twin.data.cam_xpos[cam][0]
        if ahead < NEAR - 0.05:
            raise _Reached

    try:
        run_gait(twin, GaitCommand(Mode.FORWARD, 0.12, 0.12), limit_s, on_tick=sample)
    except _Reached:
        pass
    finally:
        twin.close()
    return np.array(rows)


def errors(rows, truth_column):
    """Return (truth, |relative error|) of the rows whose truth is in [NEAR, FAR]."""
    truth = rows[:, truth_column]
    keep = (truth >= NEAR) & (truth <= FAR)
    return truth[keep], np.abs(rows[keep, 1] / truth[keep] - 1.0)


def test_the_crawl_covers_the_range():
    rows = crawl()
    truth, _ = errors(rows, 3)
    bins = np.histogram(truth, bins=np.linspace(NEAR, FAR, 8))[0]
    assert (bins > 0).all(), f'samples per 0.1 m of box distance: {bins.tolist()}'
    assert np.ptp(rows[:, 4]) > 10.0, 'the camera pitches with the gait'


@pytest.mark.parametrize('truth_column', [2, 3], ids=['scene', 'box'])
def test_obstacle_range_tracks_the_true_distance(truth_column):
    truth, error = errors(crawl(), truth_column)
    assert np.median(error) < 0.05, f'median {np.median(error):.3%}, max {error.max():.3%}'
    for lo, hi in zip(BINS, BINS[1:]):
        part = error[(truth >= lo) & (truth <= hi)]
        assert part.size >= 5 and np.median(part) < 0.05, (lo, hi, part.size, part)
