"""StereoDepth computes only the outputs asked for, each bit for bit as the all-outputs path."""

import itertools
import math

import cv2
import numpy as np
import pytest
from test_vision_core import nominal_pair
from tetrabot_ros.vision import synthetic
from tetrabot_ros.vision.calibration import rectify_pair
from tetrabot_ros.vision.depth import (
    DPP, make_matcher, MatcherParams, OUTPUTS, RangeParams, SEMI_GLOBAL_BLOCK_MATCHING,
    StereoDepth)
from tetrabot_ros.vision.frames import side_by_side, split_side_by_side
from tetrabot_ros.vision.stereo_model import StereoModel

SUBSETS = [frozenset(c) for n in range(1, len(OUTPUTS) + 1)
           for c in itertools.combinations(sorted(OUTPUTS), n)]


@pytest.fixture(scope='module')
def box_rig():
    """Return (StereoModel, bgr8 side-by-side frame) of the rendered box scene."""
    left, right = synthetic.hotpet_pair()
    calibration = rectify_pair(left.k, left.d, right.k, right.d, left.size, right.rotation,
                               right.translation, 'test')
    frame = side_by_side(*(synthetic.render(c, synthetic.box_scene()) for c in (left, right)))
    return StereoModel(*calibration), cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR)


def verged_pair():
    """Return (StereoModel with cx_l - cx_r = 2 px, left, right) of a shifted texture."""
    rng = np.random.default_rng(7)
    texture = cv2.GaussianBlur(rng.integers(0, 255, (240, 400)).astype(np.uint8), (0, 0), 1.0)
    texture[80:160, 120:280] = texture[80:160, 100:260]  # a nearer patch in the centre
    return (StereoModel(*nominal_pair(cx_right=158.0)), texture[:, 40:360].copy(),
            texture[:, 54:374].copy())


def reference(core, left, right):
    """
    Return (disparity, depth, preview, obstacle range) as the core computed them before.

    Up to issue 14 it computed everything for every pair, and the range as a
    percentile of the full depth image.
    """
    p, model, rp = core.params, core.model, core.range_params
    d16 = make_matcher(p).compute(*model.rectify(left, right))
    disparity = np.multiply(d16, 1.0 / DPP, dtype=np.float32)
    if model.cx_offset:
        disparity -= np.float32(model.cx_offset)
        invalid = (d16 < p.min_disparity * DPP) | (disparity <= 0.0)
    else:
        invalid = d16 < max(p.min_disparity * DPP, 1)
    with np.errstate(divide='ignore', invalid='ignore'):
        depth = np.divide(np.float32(model.f * model.baseline), disparity, dtype=np.float32)
    depth[invalid] = np.nan
    preview = cv2.convertScaleAbs(
        np.maximum(d16, np.int16(p.min_disparity * DPP)), alpha=255.0 / (DPP * p.disparity_range),
        beta=-255.0 * p.min_disparity / p.disparity_range)
    height, width = depth.shape
    w, h = max(1, int(round(width * rp.roi_width))), max(1, int(round(height * rp.roi_height)))
    region = depth[(height - h) // 2:(height - h) // 2 + h, (width - w) // 2:(width - w) // 2 + w]
    values = region[np.isfinite(region)]
    near = math.inf
    if values.size >= rp.min_valid * region.size:
        k = int(round(rp.percentile / 100.0 * (values.size - 1)))
        near = float(np.partition(values, k)[k])
        near = near if near <= core.max_range() else math.inf
    return disparity, depth, preview, near


def assert_identical(result, expected, outputs):
    """Assert the asked-for outputs equal ``expected`` bit for bit and the others are None."""
    for name, want in zip(('disparity', 'depth', 'preview'), expected[:3]):
        got = getattr(result, name)
        if name in outputs:
            assert got.dtype == want.dtype and got.tobytes() == want.tobytes(), name
        else:
            assert got is None, name
    if 'range' in outputs:
        assert result.obstacle_range == expected[3]  # the same float, or both inf
    else:
        assert result.obstacle_range is None


@pytest.mark.parametrize('params, range_params', [
    (MatcherParams(), RangeParams()),
    (MatcherParams(), RangeParams(percentile=0.0, roi_width=0.6)),
    (MatcherParams(), RangeParams(percentile=100.0, roi_height=0.1)),
    (MatcherParams(min_disparity=4), RangeParams(percentile=50.0)),
    (MatcherParams(disparity_range=32, correlation_window_size=15), RangeParams()),
    (MatcherParams(stereo_algorithm=SEMI_GLOBAL_BLOCK_MATCHING, correlation_window_size=7),
     RangeParams(percentile=20.0)),
    (MatcherParams(), RangeParams(max_range=0.5)),  # everything seen is farther: +inf
    (MatcherParams(), RangeParams(min_valid=1.0)),  # never enough seen: +inf
])
def test_each_subset_of_outputs_equals_the_all_outputs_path_on_the_box_scene(
        box_rig, params, range_params):
    model, frame = box_rig
    core = StereoDepth(model, params, range_params)
    expected = reference(core, *split_side_by_side(cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)))
    assert expected[3] == math.inf or 0.4 < expected[3] < 0.7  # the box at 0.55 m is seen
    for outputs in SUBSETS:
        assert_identical(core.process_frame(frame, 'bgr8', outputs=outputs), expected, outputs)
    assert core.computed == {name: 2 ** (len(OUTPUTS) - 1) for name in OUTPUTS}


@pytest.mark.parametrize('range_params', [RangeParams(), RangeParams(percentile=0.0),
                                          RangeParams(percentile=60.0, roi_width=1.0)])
def test_range_from_the_region_disparities_equals_the_range_from_full_depth_when_verged(
        range_params):
    """With cx_l != cx_r the range is taken from d - (cx_l - cx_r), as the depth image is."""
    model, left, right = verged_pair()
    core = StereoDepth(model, range_params=range_params)
    expected = reference(core, left, right)
    assert math.isfinite(expected[3])
    for outputs in (OUTPUTS, {'range'}, {'depth', 'range'}, {'preview'}):
        assert_identical(core.process(left, right, outputs), expected, outputs)


def test_range_from_disparity_keeps_ties_and_the_percentile_index():
    """Many equal disparities and one outlier: the k-th depth is f T over the k-th largest d."""
    core = StereoDepth(StereoModel(*nominal_pair()),
                       range_params=RangeParams(roi_width=0.5, roi_height=0.5, percentile=10.0))
    rng = np.random.default_rng(1)
    d16 = rng.integers(-DPP, 40 * DPP, (240, 320)).astype(np.int16)
    d16[100:140, 100:200] = 25 * DPP  # ties
    d16[120, 160] = 63 * DPP
    for percentile in (0.0, 10.0, 37.5, 100.0):
        core.range_params = RangeParams(roi_width=0.5, roi_height=0.5, percentile=percentile)
        depth = core.convert(d16, {'depth'}).depth[60:180, 80:240]
        values = depth[np.isfinite(depth)]
        k = int(round(percentile / 100.0 * (values.size - 1)))
        near = float(np.partition(values, k)[k])  # beyond f T / 1 px (100 %): +inf
        assert core.convert(d16, {'range'}).obstacle_range == (
            near if near <= core.max_range() else math.inf)


def test_nothing_asked_for_is_not_matched_and_names_are_checked(box_rig):
    model, frame = box_rig
    core = StereoDepth(model)
    core.matcher = None  # matching now would fail
    result = core.process_frame(frame, 'bgr8', outputs=())
    assert (result.disparity, result.depth, result.preview, result.obstacle_range) == \
        (None, None, None, None)
    assert result.valid_window == MatcherParams().valid_window(*model.size)
    assert not core.computed
    with pytest.raises(ValueError, match='unknown outputs range_image'):
        core.process_frame(frame, 'bgr8', outputs={'range_image'})


def test_results_are_kept_and_the_nodes_bgr8_halves_give_the_frames_result(box_rig):
    model, frame = box_rig
    core = StereoDepth(model)
    first = core.process_frame(frame, 'bgr8')
    kept = [first.disparity.copy(), first.depth.copy(), first.preview.copy()]
    second = core.process_frame(np.zeros_like(frame), 'bgr8')  # blind: all invalid
    for got, want in zip((first.disparity, first.depth, first.preview), kept):
        assert got.tobytes() == want.tobytes()
    assert np.isnan(second.depth).all() and math.isinf(second.obstacle_range)
    left, right = split_side_by_side(frame)  # stereo_camera's halves: one encoding each
    assert core.process(left, right, {'depth'}, ('bgr8', 'bgr8')).depth.tobytes() == \
        kept[1].tobytes()
