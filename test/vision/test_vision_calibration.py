"""
Calibration round trip and depth of rendered scenes: `tetrabot calibrate` on known cameras.

Checkerboard views and a scene of a slanted wall and two boxes are rendered by
two distorted pinhole cameras with known intrinsics and a 60 mm baseline
(tetrabot_ros.vision.synthetic.hotpet_pair); the calibration recovered from the
views must give those values back, and depth computed with it must match the
rendered geometry.
"""

import contextlib
import io
from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from tetrabot_ros.tools import cli
from tetrabot_ros.tools.commands.calibrate import calibrate_frames, camera_frames
from tetrabot_ros.vision import synthetic
from tetrabot_ros.vision.calibration import Board
from tetrabot_ros.vision.camera_info import load_calibration
from tetrabot_ros.vision.depth import MatcherParams, SEMI_GLOBAL_BLOCK_MATCHING, StereoDepth
from tetrabot_ros.vision.frames import side_by_side
from tetrabot_ros.vision.stereo_model import StereoModel

BOARD = Board(9, 6, 0.025)
VIEWS = 12


@pytest.fixture(scope='module')
def cameras():
    """Return the true (left, right) cameras."""
    return synthetic.hotpet_pair()


def render_views(cameras, count, seed):
    """Return side-by-side mono8 frames of the checkerboard in ``count`` poses."""
    poses = synthetic.board_poses(cameras, BOARD, count, seed=seed, margin=20)
    return [side_by_side(*(synthetic.render(c, [synthetic.board_plane(BOARD, *pose)],
                                            background=128) for c in cameras))
            for pose in poses], poses


@pytest.fixture(scope='module')
def recovered(cameras, tmp_path_factory):
    """Run `tetrabot calibrate --images` on rendered views; return (left, right, output)."""
    folder = tmp_path_factory.mktemp('views')
    frames, _ = render_views(cameras, VIEWS, seed=1)
    for i, frame in enumerate(frames):
        cv2.imwrite(str(folder / f'view-{i:02d}.png'), frame)
    out = io.StringIO()
    output = tmp_path_factory.mktemp('calibration')
    with contextlib.redirect_stdout(out):
        status = cli.main(['calibrate', '--images', str(folder), '--output', str(output),
                           '--size', '9x6', '--square', '0.025'])
    assert status == 0, out.getvalue()
    left = load_calibration(str(output / 'left.yaml'))
    right = load_calibration(str(output / 'right.yaml'))
    return left, right, out.getvalue()


def test_calibration_gives_back_the_rendered_cameras(cameras, recovered):
    true_left, true_right = cameras
    left, right, output = recovered
    for got, true in ((left, true_left), (right, true_right)):
        assert got.size == (320, 240)
        np.testing.assert_allclose(np.diag(got.k)[:2], np.diag(true.k)[:2], rtol=0.005)
        np.testing.assert_allclose(got.k[:2, 2], true.k[:2, 2], atol=1.5)
        assert got.d[0] == pytest.approx(true.d[0], abs=0.02)
        assert got.distortion_model == 'plumb_bob' and got.d.size == 5
    assert left.tx == 0.0
    baseline = -right.tx / right.fx
    assert baseline == pytest.approx(0.060, rel=0.01)
    assert 'baseline: 60.' in output or 'baseline: 59.' in output
    rms = float(output.split('stereo ')[1].split(' px')[0])
    assert rms < 0.3


def test_rectification_puts_points_on_the_same_rows(cameras, recovered):
    left, right, _ = recovered
    rng = np.random.default_rng(2)
    points = rng.uniform([-0.4, -0.3, 0.3], [0.4, 0.3, 2.0], (200, 3))
    rectified = []
    for calibration, camera in zip((left, right), cameras):
        pixels = camera.project(points).reshape(-1, 1, 2)  # where the true camera sees them
        rectified.append(cv2.undistortPoints(pixels, calibration.k, calibration.d,
                                             R=calibration.r, P=calibration.p)[:, 0])
    seen = np.all([(r >= 0).all(axis=1) & (r < [320, 240]).all(axis=1) for r in rectified],
                  axis=0)
    assert seen.sum() > 50
    (rect_left, rect_right) = (r[seen] for r in rectified)
    rows = np.abs(rect_left[:, 1] - rect_right[:, 1])
    assert np.median(rows) < 0.1 and rows.max() < 0.5  # worst at the edges, beyond the boards
    disparity = rect_left[:, 0] - rect_right[:, 0]
    depth = left.p[0, 0] * (-right.tx / right.fx) / disparity
    true_depth = (points[seen] @ left.r.T)[:, 2]  # along the rectified axis (left at origin)
    np.testing.assert_allclose(depth, true_depth, rtol=0.01)


@pytest.fixture(scope='module')
def scene(cameras, recovered):
    """Return the box scene's planes, raw images and true rectified depth."""
    left_cam, right_cam = cameras
    left, right, _ = recovered
    planes = synthetic.box_scene(seed=4)
    images = [synthetic.render(c, planes) for c in cameras]
    truth, index = synthetic.rectified_depth(left_cam, planes, left.p, left.r)
    return images, truth, index


def interior(index, count, radius):
    """Return pixels at least ``radius`` from any depth edge."""
    kernel = np.ones((2 * radius + 1, 2 * radius + 1), np.uint8)
    masks = [cv2.erode((index == i).astype(np.uint8), kernel).astype(bool) for i in range(count)]
    return np.any(masks, axis=0)


@pytest.mark.parametrize('params', [
    MatcherParams(),
    MatcherParams(stereo_algorithm=SEMI_GLOBAL_BLOCK_MATCHING, correlation_window_size=7,
                  P1=8 * 49, P2=32 * 49),
], ids=['bm21', 'sgbm7'])
def test_depth_of_the_rendered_scene_is_within_a_few_percent(recovered, scene, params):
    left, right, _ = recovered
    (image_left, image_right), truth, index = scene
    result = StereoDepth(StereoModel(left, right), params).process(image_left, image_right)
    x, y, w, h = result.valid_window
    window = np.zeros(truth.shape, bool)
    window[y:y + h, x:x + w] = True
    inner = window & interior(index, 3, params.correlation_window_size // 2 + 2)
    got, true = result.depth[inner], truth[inner]
    valid = np.isfinite(got)
    assert valid.mean() > 0.9
    error = np.abs(got[valid] - true[valid]) / true[valid]
    assert np.median(error) < 0.01
    assert np.percentile(error, 95) < 0.03
    # the near box fills the centre: the obstacle range is its distance
    assert result.obstacle_range == pytest.approx(0.55, rel=0.03)


def test_calibrate_refuses_implausible_results(cameras, tmp_path, capsys):
    frames, _ = render_views(cameras, 8, seed=3)
    for i, frame in enumerate(frames):
        cv2.imwrite(str(tmp_path / f'v{i}.png'), frame)
    base = ['calibrate', '--images', str(tmp_path), '--output', str(tmp_path / 'out')]
    assert cli.main(base + ['--max-rms', '0.001']) == 1
    assert 'refusing' in capsys.readouterr().err
    assert cli.main(base + ['--square', '0.25']) == 1  # board ten times too large
    assert 'baseline 59' in capsys.readouterr().err
    assert cli.main(base + ['--left-half', 'second']) == 1
    assert 'swapped' in capsys.readouterr().err
    assert cli.main(base + ['--min-views', '20']) == 1
    assert not (tmp_path / 'out').exists()


def test_live_capture_takes_one_view_per_enter(cameras, tmp_path):
    frames, _ = render_views(cameras, 8, seed=5)
    blank = np.full_like(frames[0], 128)
    held = [f for frame in [blank] + frames for f in [frame] * 5]  # each view held 5 frames
    video = tmp_path / 'live.avi'
    synthetic.write_video(video, held, fps=30)
    lines = iter(['\n'] * 9 + ['q\n', '\n'])
    out = io.StringIO()
    args = SimpleNamespace(left_half='first', min_views=8, k_coefficients=2,
                           camera_name='live', max_rms=1.0, min_baseline=0.02, max_baseline=0.2)
    result = calibrate_frames(
        camera_frames(str(video), 640, 240, lines=lines, out=out, save=tmp_path / 'saved'),
        BOARD, args, out=out)
    log = out.getvalue()
    assert log.count('board in both halves') == 8 and 'capture-001.png: board not found' in log
    assert len(list((tmp_path / 'saved').iterdir())) == 9
    assert result.baseline == pytest.approx(0.060, rel=0.02)
