"""Stereo core without ROS: calibration files, frames, stereo model, depth, sync, camera choice."""

import json
import math

from conftest import DATA
import cv2
import numpy as np
import pytest
from tetrabot_ros.vision.camera_info import (
    CameraCalibration, dump_calibration, load_calibration, parse_calibration, write_calibration)
from tetrabot_ros.vision.camera_select import (
    camera_for_orientation, check_camera_limbs, limb_for_role)
from tetrabot_ros.vision.depth import (
    DPP, MatcherParams, RangeParams, SEMI_GLOBAL_BLOCK_MATCHING, StereoDepth)
from tetrabot_ros.vision.frames import (
    image_array, image_fields, side_by_side, split_side_by_side, to_mono8)
from tetrabot_ros.vision.stereo_model import StereoModel
from tetrabot_ros.vision.sync import ExactSync

# As ROS's cameracalibrator writes them (numpy array2string layout, 5 and 8 decimals).
ROS_LEFT = (DATA / 'calibration' / 'left.yaml').read_text()
ROS_RIGHT = (DATA / 'calibration' / 'right.yaml').read_text()


def nominal_pair(fx=260.0, baseline=0.06, size=(320, 240), cx_right=160.0):
    """Return a distortion-free rectified pair with the given geometry."""
    k = np.array([[fx, 0, 160.0], [0, fx, 120.0], [0, 0, 1]])
    p_left = np.hstack([k, np.zeros((3, 1))])
    p_right = p_left.copy()
    p_right[0, 2], p_right[0, 3] = cx_right, -fx * baseline
    common = {'width': size[0], 'height': size[1], 'k': k, 'd': np.zeros(5), 'r': np.eye(3)}
    return (CameraCalibration(p=p_left, camera_name='t/left', **common),
            CameraCalibration(p=p_right, camera_name='t/right', **common))


def test_cameracalibrator_files_parse_into_a_stereo_model():
    left = parse_calibration(ROS_LEFT, 'left.yaml')
    right = parse_calibration(ROS_RIGHT, 'right.yaml')
    assert left.size == (320, 240) and left.camera_name == 'narrow_stereo/left'
    assert left.k[0, 0] == pytest.approx(261.95431) and left.k[1, 2] == pytest.approx(117.86602)
    assert left.d.tolist() == pytest.approx([-0.120341, 0.034528, 0.000658, -0.000576, 0.0])
    assert left.r[1, 0] == pytest.approx(-0.00132069)
    model = StereoModel(left, right)
    assert model.f == pytest.approx(257.06152)
    assert model.baseline == pytest.approx(15.42337 / 257.06152)
    assert model.cx_offset == 0.0


def test_written_file_reads_back_identically_and_as_plain_yaml(tmp_path):
    import yaml
    left, _ = nominal_pair()
    left = CameraCalibration(width=320, height=240, k=left.k, d=[1e-5, -2e-7, 0, 0, 0.1],
                             r=left.r, p=left.p, camera_name='t/left')
    path = write_calibration(tmp_path / 'sub' / 'left.yaml', left)
    back = load_calibration(f'file://{path}')
    for name in ('k', 'd', 'r', 'p'):
        np.testing.assert_array_equal(getattr(back, name), getattr(left, name))
    assert (back.width, back.height, back.camera_name) == (320, 240, 't/left')
    doc = yaml.safe_load(dump_calibration(left))  # a YAML 1.1 reader sees numbers, not strings
    assert doc['distortion_coefficients']['data'][:2] == [1e-5, -2e-7]
    assert set(doc) == {'image_width', 'image_height', 'camera_name', 'camera_matrix',
                        'distortion_model', 'distortion_coefficients', 'rectification_matrix',
                        'projection_matrix'}


@pytest.mark.parametrize('change, message', [
    (('projection_matrix:\n  rows: 3\n  cols: 4', 'projection_matrix:\n  rows: 3\n  cols: 3'),
     'projection_matrix'),
    (('distortion_model: plumb_bob', 'distortion_model: equidistant'), 'not supported'),
    (('image_width: 320\n', ''), 'image_width'),
    (('[-0.120341,', '[oops,'), 'not a number'),
])
def test_broken_calibration_files_say_what_is_wrong(change, message):
    with pytest.raises(ValueError, match=message):
        parse_calibration(ROS_LEFT.replace(*change), 'left.yaml')


def test_missing_calibration_file_names_the_path(tmp_path):
    with pytest.raises(ValueError, match='cannot read calibration file .*nowhere.yaml'):
        load_calibration(str(tmp_path / 'nowhere.yaml'))


def test_stereo_model_refuses_pairs_that_do_not_belong_together():
    left, right = nominal_pair()
    with pytest.raises(ValueError, match='Tx = 0'):
        StereoModel(left, left)
    with pytest.raises(ValueError, match='swapped'):
        StereoModel(*nominal_pair(baseline=-0.06))
    small, _ = nominal_pair(size=(160, 120))
    with pytest.raises(ValueError, match='not one pair'):
        StereoModel(small, right)
    other, _ = nominal_pair(fx=300.0)
    with pytest.raises(ValueError, match='not rectified together'):
        StereoModel(other, right)


@pytest.mark.parametrize('index, value, message', [
    ((0, 0), 0.0, 'projection_matrix has no focal length'),
    ((1, 1), -260.0, 'projection_matrix has no focal length'),
    ((0, 0), math.nan, 'NaN or infinite'),
    ((0, 3), math.inf, 'NaN or infinite'),
])
def test_a_camera_info_without_focal_length_or_with_nan_is_refused(index, value, message):
    """A right P[0, 0] of 0 divided by zero in StereoModel (not a ValueError: a crash)."""
    left, right = nominal_pair()
    p = right.p.copy()
    p[index] = value
    with pytest.raises(ValueError, match=message):
        StereoModel(left, CameraCalibration(width=320, height=240, k=right.k, d=right.d,
                                            r=right.r, p=p, camera_name='t/right'))


def test_split_side_by_side_honours_left_half_and_round_trips():
    left = np.full((4, 6, 3), 10, np.uint8)
    right = np.full((4, 6, 3), 200, np.uint8)
    for half in ('first', 'second'):
        frame = side_by_side(left, right, half)
        assert frame.shape == (4, 12, 3)
        got_left, got_right = split_side_by_side(frame, half)
        assert (got_left == 10).all() and (got_right == 200).all()
    assert (split_side_by_side(side_by_side(left, right), 'second')[0] == 200).all()
    with pytest.raises(ValueError, match='even width'):
        split_side_by_side(np.zeros((2, 5), np.uint8))
    with pytest.raises(ValueError, match='left_half'):
        split_side_by_side(np.zeros((2, 4), np.uint8), 'left')


def test_image_array_reads_padded_rows_and_image_fields_round_trip():
    image = np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3)
    padded = np.zeros((2, 12), np.uint8)
    padded[:, :9] = image.reshape(2, 9)
    view = image_array(2, 3, 'bgr8', 12, padded.tobytes())
    np.testing.assert_array_equal(view, image)
    fields = image_fields(image, 'rgb8')
    assert (fields['height'], fields['width'], fields['step']) == (2, 3, 9)
    np.testing.assert_array_equal(
        image_array(2, 3, 'rgb8', fields['step'], fields['data']), image)
    depth = image_fields(np.ones((2, 3), np.float32), '32FC1')
    assert depth['step'] == 12 and len(depth['data']) == 24
    with pytest.raises(ValueError, match='not supported'):
        image_array(2, 3, 'yuv422', 6, bytes(12))
    with pytest.raises(ValueError, match='bytes'):
        image_array(2, 3, 'mono8', 3, bytes(5))
    gray = to_mono8(np.dstack([np.zeros((2, 2)), np.zeros((2, 2)), np.full((2, 2), 255)])
                    .astype(np.uint8), 'bgr8')
    assert gray.shape == (2, 2) and gray[0, 0] == 76  # red in BGR weighs 0.299


@pytest.mark.parametrize('changes, message', [
    ({'correlation_window_size': 20}, 'multiple of 2'),
    ({'disparity_range': 40}, 'multiple of 16'),
    ({'prefilter_cap': 64}, r'\[1, 63\]'),
    ({'uniqueness_ratio': math.nan}, 'number'),
    ({'stereo_algorithm': SEMI_GLOBAL_BLOCK_MATCHING, 'P1': 400.0, 'P2': 300.0}, 'P2'),
    ({'speckle_size': 1.5}, 'integer'),
])
def test_matcher_params_are_validated(changes, message):
    with pytest.raises(ValueError, match=message):
        MatcherParams(**changes)


def test_matcher_params_check_the_image_and_give_opencvs_valid_window():
    params = MatcherParams()
    assert params.max_disparity == 63
    x, y, w, h = params.valid_window(320, 240)
    assert (x, y) == (63 + 10, 10)  # max disparity + half window, half window
    assert x + w <= 320 - 10 and y + h == 240 - 10
    with pytest.raises(ValueError, match='larger'):
        MatcherParams(correlation_window_size=251).check_fits(320, 240)
    with pytest.raises(ValueError, match='nothing'):
        MatcherParams(disparity_range=320).check_fits(320, 240)


def _fixed_point(disparity):
    return np.rint(np.asarray(disparity) * DPP).astype(np.int16)


def test_convert_follows_stereo_image_proc_and_rep_118():
    left, right = nominal_pair(cx_right=158.0)  # verged: cx_l - cx_r = 2 px
    depth = StereoDepth(StereoModel(left, right), MatcherParams(min_disparity=0))
    d16 = np.full((240, 320), _fixed_point(12.0), np.int16)
    d16[:, :50] = -DPP  # OpenCV's invalid marker: (min_disparity - 1) * 16
    d16[0, 100] = _fixed_point(1.5)  # below the cx offset: no valid depth
    result = depth.convert(d16)
    assert result.disparity.dtype == np.float32 and result.depth.dtype == np.float32
    assert result.disparity[100, 100] == pytest.approx(10.0)  # 12 - (cx_l - cx_r)
    assert result.depth[100, 100] == pytest.approx(260.0 * 0.06 / 10.0)
    assert np.isnan(result.depth[:, :50]).all() and np.isnan(result.depth[0, 100])
    assert (result.disparity[:, :50] < result.min_disparity).all()
    assert (result.f, result.baseline) == pytest.approx((260.0, 0.06))
    assert (result.min_disparity, result.max_disparity, result.delta_d) == (0, 63, 1 / 16)
    assert result.min_range == pytest.approx(260 * 0.06 / 63)


def test_disparities_below_a_positive_min_disparity_are_invalid():
    depth = StereoDepth(StereoModel(*nominal_pair()), MatcherParams(min_disparity=4))
    d16 = np.full((240, 320), _fixed_point(5.0), np.int16)
    d16[:, :10] = (4 - 1) * DPP  # OpenCV's marker for min_disparity 4
    result = depth.convert(d16)
    assert np.isnan(result.depth[:, :10]).all()
    assert result.depth[0, 20] == pytest.approx(15.6 / 5.0)
    assert (result.min_disparity, result.max_disparity) == (4.0, 67.0)
    assert result.max_range == pytest.approx(15.6 / 4)
    assert result.preview[0, 5] == 0 and result.preview[0, 20] == round(255 / 64)


def test_preview_is_lighter_for_closer_and_black_where_invalid():
    depth = StereoDepth(StereoModel(*nominal_pair()))
    d16 = np.zeros((240, 320), np.int16)
    d16[:, 100:200] = _fixed_point(10.0)
    d16[:, 200:] = _fixed_point(40.0)
    d16[:, :100] = -DPP
    preview = depth.convert(d16).preview
    assert preview.dtype == np.uint8
    assert preview[5, 50] == 0 and 0 < preview[5, 150] < preview[5, 250]


def test_obstacle_range_is_a_low_percentile_of_the_central_region():
    depth = StereoDepth(StereoModel(*nominal_pair()),
                        range_params=RangeParams(roi_width=0.5, roi_height=0.5, percentile=10.0))
    disparity = np.full((240, 320), 10.0)  # 1.56 m everywhere ...
    rng = np.random.default_rng(0)
    centre = (slice(60, 180), slice(80, 240))
    disparity[centre] = rng.uniform(20.0, 30.0, (120, 160))  # ... 0.52..0.78 m in the centre
    disparity[120, 160] = 60.0  # one outlier nearer than everything
    result = depth.convert(_fixed_point(disparity))
    expected = np.percentile(15.6 / (np.rint(disparity[centre] * DPP) / DPP), 10)
    assert result.obstacle_range == pytest.approx(expected, rel=0.01)
    assert result.field_of_view == pytest.approx(2 * math.atan(160 / 2 / 260.0))
    blind = _fixed_point(disparity)
    blind[40:200, 60:260] = -DPP  # nothing valid in the region
    assert math.isinf(depth.convert(blind).obstacle_range)
    far = StereoDepth(StereoModel(*nominal_pair()), range_params=RangeParams(max_range=0.3))
    assert math.isinf(far.convert(_fixed_point(disparity)).obstacle_range)


def test_block_matching_recovers_a_shifted_texture_and_sgbm_agrees():
    rng = np.random.default_rng(3)
    texture = cv2.GaussianBlur(rng.integers(0, 255, (240, 360)).astype(np.uint8), (0, 0), 1.0)
    left, right = texture[:, 20:340].copy(), texture[:, 32:352].copy()  # 12 px disparity
    depth = StereoDepth(StereoModel(*nominal_pair()))
    for params in (MatcherParams(), MatcherParams(stereo_algorithm=SEMI_GLOBAL_BLOCK_MATCHING,
                                                  correlation_window_size=7)):
        depth.set_params(params)
        result = depth.process(left, right)
        x, y, w, h = result.valid_window
        window = result.disparity[y:y + h, x:x + w]
        assert np.median(window) == pytest.approx(12.0, abs=0.1)
        assert np.nanmedian(result.depth[y:y + h, x:x + w]) == pytest.approx(15.6 / 12, rel=0.01)


def test_exact_sync_pairs_equal_stamps_and_drops_stale_ones():
    sets = []
    sync = ExactSync(2, lambda a, b: sets.append((a, b)), queue_size=2)
    sync.add(0, 1, 'l1')
    sync.add(0, 2, 'l2')
    sync.add(1, 2, 'r2')  # completes 2; 1 can never complete any more
    sync.add(1, 1, 'r1')
    assert sets == [('l2', 'r2')] and sync.dropped == 1
    for stamp in (3, 4, 5):
        sync.add(0, stamp, f'l{stamp}')
    sync.add(1, 3, 'r3')  # evicted by the queue limit
    sync.add(1, 5, 'r5')
    assert sets[-1] == ('l5', 'r5') and ('l3', 'r3') not in sets


def test_camera_follows_the_limb_playing_the_role():
    limbs = ['limb1/stereo', 'limb2/stereo', 'limb3/stereo', 'limb4/stereo']
    text = json.dumps({'index': 5, 'top_limb': 3, 'front_limb': 4, 'limb_of_role': [3, 4, 1, 2]})
    assert camera_for_orientation(text, limbs) == 'limb4/stereo'
    assert camera_for_orientation(text, limbs, 'left') == 'limb1/stereo'
    for bad in ('not json', json.dumps([1, 2]), json.dumps({'limb_of_role': [1, 9, 3, 4]}),
                json.dumps({'front_limb': 2})):
        with pytest.raises(ValueError):
            limb_for_role(bad)
    with pytest.raises(ValueError, match='role'):
        limb_for_role(text, 'top')
    with pytest.raises(ValueError, match='camera_limbs'):
        check_camera_limbs(limbs[:3])
    with pytest.raises(ValueError, match='empty'):
        camera_for_orientation(text, [])
