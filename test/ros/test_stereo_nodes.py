"""stereo_camera and stereo_depth as processes over DDS: a rendered video in, depth out."""

import json
import math
from pathlib import Path
import shutil

from conftest import DATA
import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from rclpy.qos import (DurabilityPolicy, qos_profile_sensor_data, QoSProfile,  # noqa: E402
                       ReliabilityPolicy)
from tetrabot_ros.vision import synthetic  # noqa: E402
from tetrabot_ros.vision.frames import image_array, image_fields  # noqa: E402

pytestmark = pytest.mark.ros
CONFIG = Path(__file__).resolve().parents[2] / 'config'
NEAR_BOX = 0.55  # m, fills the centre of synthetic.box_scene()


@pytest.fixture(scope='module')
def rig(tmp_path_factory):
    """Write the ideal calibration of the rendered pair and a video of the box scene."""
    folder = tmp_path_factory.mktemp('rig')
    paths = synthetic.write_rig(folder, frames=30, fps=30)
    paths = dict(paths, left=str(paths['left']), right=str(paths['right']),
                 video=str(paths['video']), short=str(folder / 'short.avi'))
    synthetic.write_video(paths['short'], [paths['frame']] * 5, fps=30)
    return paths


def camera_args(rig, *extra, video=None):
    """Return the ROS arguments of a stereo_camera replaying the rig's video."""
    return ('-p', f'video_file:={video or rig["video"]}', '-p', f'left_calibration:={rig["left"]}',
            '-p', f'right_calibration:={rig["right"]}', '-p', 'fps:=30.0', *extra)


class Recorder:
    """Keep the messages of some topics, by name."""

    def __init__(self, node, topics, qos=qos_profile_sensor_data):
        self.messages = {name: [] for name in topics}
        self.subs = [node.create_subscription(kind, name, self.messages[name].append, qos)
                     for name, kind in topics.items()]

    def count(self, name):
        return len(self.messages[name])

    def last(self, name):
        return self.messages[name][-1]


def outputs(node):
    from sensor_msgs.msg import Image, Range
    from stereo_msgs.msg import DisparityImage
    return Recorder(node, {'stereo/left/image_raw': Image, 'stereo/disparity': DisparityImage,
                           'stereo/depth': Image, 'stereo/depth/preview': Image,
                           'obstacle_range': Range})


def stamp_of(msg):
    return (msg.header.stamp.sec, msg.header.stamp.nanosec)


def float_image(msg):
    assert msg.encoding == '32FC1' and msg.step == 4 * msg.width
    return np.frombuffer(msg.data, np.float32).reshape(msg.height, msg.width)


@pytest.mark.slow
def test_video_in_disparity_depth_preview_and_range_out(rig, start_node, ros_node):
    params = ('--params-file', str(CONFIG / 'stereo.yaml'))
    camera = start_node('stereo_camera', *params, *camera_args(rig))
    depth_node = start_node('stereo_depth', *params)
    rec = outputs(ros_node)
    assert ros_node.spin_until(lambda: all(rec.count(t) >= 5 for t in rec.messages), 20.0), \
        camera.output() + depth_node.output()

    left = rec.last('stereo/left/image_raw')
    assert (left.width, left.height, left.encoding) == (320, 240, 'bgr8')
    assert left.header.frame_id == 'stereo_left_optical_frame'
    camera_stamps = {stamp_of(m) for m in rec.messages['stereo/left/image_raw']}
    by_stamp = {name: {stamp_of(m): m for m in rec.messages[name]} for name in rec.messages}
    common = set.intersection(*(set(v) for v in by_stamp.values()))
    assert common, 'no camera stamp reached every output'
    stamp = max(common)
    disparity, depth, preview, near = (by_stamp[name][stamp] for name in (
        'stereo/disparity', 'stereo/depth', 'stereo/depth/preview', 'obstacle_range'))
    for msg in (disparity, disparity.image, depth, preview, near):
        assert msg.header.frame_id == 'stereo_left_optical_frame'
        assert stamp_of(msg) in camera_stamps

    p_right = rig['calibration'][1].p
    assert disparity.f == pytest.approx(p_right[0, 0], rel=1e-6)
    assert disparity.t == pytest.approx(0.060, rel=0.01)
    assert (disparity.min_disparity, disparity.max_disparity) == (0.0, 63.0)
    assert disparity.delta_d == pytest.approx(1 / 16)
    window = disparity.valid_window
    assert (window.x_offset, window.y_offset, window.width, window.height) == (73, 10, 237, 220)
    d = float_image(disparity.image)
    assert (d[:, :60] < disparity.min_disparity).all()  # OpenCV's invalid marker survives

    z = float_image(depth)
    assert z.shape == (240, 320)
    assert np.isnan(z[:, :60]).all()
    centre = z[105:135, 140:180]
    assert np.nanmedian(centre) == pytest.approx(NEAR_BOX, rel=0.03)
    ok = np.isfinite(z) & np.isfinite(d) & (d > 0)
    np.testing.assert_allclose(z[ok], disparity.f * disparity.t / d[ok], rtol=1e-5)

    assert (preview.encoding, preview.width, preview.height) == ('mono8', 320, 240)
    shade = image_array(240, 320, 'mono8', preview.step, preview.data)
    assert shade[110:130, 150:170].mean() > shade[20:40, 250:300].mean() + 20  # box vs wall
    assert near.range == pytest.approx(NEAR_BOX, rel=0.03)
    assert near.min_range == pytest.approx(disparity.f * disparity.t / 63, rel=1e-5)
    assert near.max_range == pytest.approx(4.0) and 0 < near.field_of_view < 1.0


def call_set_parameters(node, target, atomically=False, **values):
    from rcl_interfaces.srv import SetParameters, SetParametersAtomically
    from rclpy.parameter import Parameter
    kind = SetParametersAtomically if atomically else SetParameters
    client = node.create_client(
        kind, f'/{target}/set_parameters' + ('_atomically' if atomically else ''))
    assert node.spin_until(client.service_is_ready, 10.0)
    future = client.call_async(kind.Request(
        parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in values.items()]))
    assert node.spin_until(future.done, 10.0)
    result = future.result()
    return [result.result] if atomically else result.results


@pytest.mark.slow
def test_matcher_parameters_are_checked_and_applied_at_runtime(rig, start_node, ros_node):
    start_node('stereo_camera', *camera_args(rig))
    start_node('stereo_depth')
    rec = outputs(ros_node)
    assert ros_node.spin_until(lambda: rec.count('stereo/disparity') >= 2, 20.0)
    assert rec.last('stereo/disparity').valid_window.x_offset == 73

    refused = call_set_parameters(ros_node, 'stereo_depth', correlation_window_size=20)
    assert not refused[0].successful
    refused = call_set_parameters(ros_node, 'stereo_depth', atomically=True,
                                  stereo_algorithm=1, P1=500.0)
    assert not refused[0].successful and 'P2' in refused[0].reason

    done = call_set_parameters(ros_node, 'stereo_depth', correlation_window_size=15,
                               disparity_range=48)
    assert all(r.successful for r in done)
    rec.messages['stereo/disparity'].clear()
    assert ros_node.spin_until(lambda: rec.count('stereo/disparity') >= 2, 10.0)
    latest = rec.last('stereo/disparity')
    assert latest.valid_window.x_offset == 47 + 7 and latest.max_disparity == 47.0


@pytest.mark.slow
def test_depth_follows_the_front_limbs_camera(rig, start_node, ros_node):
    from std_msgs.msg import String
    for limb in (1, 2):
        start_node('stereo_camera', *camera_args(
            rig, '-r', f'__ns:=/limb{limb}', '-p', f'left_frame_id:=limb{limb}_left'))
    limbs = '[/limb1/stereo,/limb2/stereo,/limb3/stereo,/limb4/stereo]'
    start_node('stereo_depth', '-p', 'camera:=/limb1/stereo', '-p', f'camera_limbs:={limbs}',
               '-p', 'follow_orientation:=true')
    rec = outputs(ros_node)

    def frame_is(frame_id):
        return lambda: bool(rec.messages['stereo/depth']) and \
            rec.last('stereo/depth').header.frame_id == frame_id

    assert ros_node.spin_until(frame_is('limb1_left'), 20.0)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pub = ros_node.create_publisher(String, 'orientation', latched)
    pub.publish(String(data=json.dumps({'index': 3, 'top_limb': 3, 'front_limb': 2,
                                        'limb_of_role': [3, 2, 4, 1]})))
    assert ros_node.spin_until(frame_is('limb2_left'), 10.0)
    pub.publish(String(data=json.dumps({'index': 7, 'top_limb': 2, 'front_limb': 1,
                                        'limb_of_role': [2, 1, 3, 4]})))
    assert ros_node.spin_until(frame_is('limb1_left'), 10.0)
    done = call_set_parameters(ros_node, 'stereo_depth', follow_orientation=False,
                               camera='/limb2/stereo')
    assert all(r.successful for r in done)
    assert ros_node.spin_until(frame_is('limb2_left'), 10.0)


@pytest.mark.slow
def test_topic_input_is_split_and_mismatched_frames_are_dropped(rig, start_node, ros_node):
    from sensor_msgs.msg import CameraInfo, Image
    camera = start_node('stereo_camera', '-p', 'input_topic:=sbs', '-p',
                        f'left_calibration:={rig["left"]}', '-p',
                        f'right_calibration:={rig["right"]}')
    rec = Recorder(ros_node, {'stereo/left/image_raw': Image, 'stereo/right/image_raw': Image,
                              'stereo/right/camera_info': CameraInfo})
    pub = ros_node.create_publisher(Image, 'sbs', qos_profile_sensor_data)
    frame = np.dstack([rig['frame']] * 3)
    wrong = Image(**image_fields(frame[:, :600], 'bgr8'))
    good = Image(**image_fields(frame, 'rgb8'))
    good.header.stamp.sec, good.header.stamp.nanosec = 1234, 5678

    assert ros_node.spin_until(lambda: pub.publish(wrong) or 'frame dropped' in camera.output(),
                               15.0), camera.output()
    assert rec.count('stereo/left/image_raw') == 0
    assert ros_node.spin_until(
        lambda: pub.publish(good) or rec.count('stereo/right/camera_info') > 0, 10.0)
    assert ros_node.spin_until(lambda: rec.count('stereo/right/image_raw') > 0, 5.0)
    right, info = rec.last('stereo/right/image_raw'), rec.last('stereo/right/camera_info')
    assert stamp_of(right) == stamp_of(info) == (1234, 5678)
    assert (right.encoding, right.width) == ('rgb8', 320)
    np.testing.assert_array_equal(image_array(240, 320, 'rgb8', right.step, right.data),
                                  frame[:, 320:])
    assert info.p[3] == pytest.approx(rig['calibration'][1].tx)


@pytest.mark.slow
def test_a_camera_that_stops_delivering_is_reopened(rig, start_node, ros_node):
    from sensor_msgs.msg import Image
    camera = start_node('stereo_camera', '-p', f'device:={rig["short"]}', '-p',
                        f'left_calibration:={rig["left"]}', '-p',
                        f'right_calibration:={rig["right"]}', '-p', 'reopen_period:=0.2',
                        '-p', 'fps:=30.0')
    rec = Recorder(ros_node, {'stereo/left/image_raw': Image})
    assert ros_node.spin_until(lambda: 'reopened' in camera.output(), 15.0), camera.output()
    assert 'stopped delivering frames' in camera.output()
    assert ros_node.spin_until(lambda: rec.count('stereo/left/image_raw') > 5, 10.0)
    assert camera.proc.poll() is None


class PairSender:
    """Publish left/right images and camera_infos of the rig with one fresh stamp a set."""

    def __init__(self, node, rig, sec):
        from sensor_msgs.msg import CameraInfo, Image
        self.rig, self.stamp, self.image = rig, [sec, 0], Image
        self.pubs = [node.create_publisher(kind, f'stereo/{side}/{topic}',
                                           qos_profile_sensor_data)
                     for side in ('left', 'right') for kind, topic in (
                         (Image, 'image_raw'), (CameraInfo, 'camera_info'))]

    def send(self, left=None, right=None, encoding='mono8', right_p=None):
        """Send one set (default: the rig's frame); ``right_p`` {index: value} edits right P."""
        from tetrabot_ros.ros.stereo_camera import camera_info_msg
        frame = self.rig['frame']
        left = frame[:, :320] if left is None else left
        right = frame[:, 320:] if right is None else right
        self.stamp[1] += 1000
        right_info = camera_info_msg(self.rig['calibration'][1], 'cam_right')
        if right_p:
            p = list(right_info.p)
            for index, value in right_p.items():
                p[index] = value
            right_info.p = p
        messages = [self.image(**image_fields(left, encoding)),
                    camera_info_msg(self.rig['calibration'][0], 'cam_left'),
                    self.image(**image_fields(right, encoding)), right_info]
        for msg, pub in zip(messages, self.pubs):
            msg.header.stamp.sec, msg.header.stamp.nanosec = self.stamp
            msg.header.frame_id = msg.header.frame_id or 'cam_left'
            pub.publish(msg)


def test_only_outputs_with_subscribers_are_computed(rig, ros_node):
    """A stereo_depth in this process: its core counts what it computed for each topic."""
    from sensor_msgs.msg import Image, Range
    from tetrabot_ros.ros.stereo_depth import StereoDepthNode
    from tetrabot_ros.vision.depth import StereoDepth
    from tetrabot_ros.vision.stereo_model import StereoModel
    node = StereoDepthNode(context=ros_node.context)
    ros_node.executor.add_node(node)
    pair = PairSender(ros_node, rig, 300)

    def send_until(condition, timeout=15.0):
        """Send a set at a time (one executor spins both nodes) until ``condition()``."""
        return ros_node.spin_until(lambda: condition() or (
            ros_node.spin_until(condition, 0.2) or pair.send()), timeout)

    try:
        # Nobody listens: pairs are checked (the model is built) but not matched.
        assert send_until(lambda: node.depth is not None)
        send_until(lambda: False, 0.5)
        assert not node.depth.computed
        rec = Recorder(ros_node, {'obstacle_range': Range})
        assert send_until(lambda: rec.count('obstacle_range') >= 3)
        assert set(node.depth.computed) == {'range'}
        frame = rig['frame']
        core = StereoDepth(StereoModel(*rig['calibration']))
        expected = core.process(frame[:, :320], frame[:, 320:])
        assert rec.last('obstacle_range').range == pytest.approx(expected.obstacle_range,
                                                                 rel=1e-6)
        previews = Recorder(ros_node, {'stereo/depth/preview': Image})
        assert send_until(lambda: previews.count('stereo/depth/preview') >= 2)
        computed = node.depth.computed
        assert set(computed) == {'range', 'preview'} and computed['range'] > computed['preview']
        assert bytes(previews.last('stereo/depth/preview').data) == expected.preview.tobytes()
    finally:
        ros_node.executor.remove_node(node)
        node.destroy_node()


@pytest.mark.slow
def test_depth_drops_pairs_that_do_not_match_their_camera_info(rig, start_node, ros_node):
    node = start_node('stereo_depth')
    rec = outputs(ros_node)
    pair = PairSender(ros_node, rig, 100)
    frame = rig['frame']
    assert ros_node.spin_until(lambda: pair.send(frame[:, :300], frame[:, 320:620]) or
                               'pair dropped' in node.output(), 15.0), node.output()
    assert '300x240, its camera_info is for 320x240' in node.output()
    assert rec.count('stereo/depth') == 0
    assert ros_node.spin_until(lambda: pair.send() or rec.count('stereo/depth') > 0, 10.0)
    depth = rec.last('stereo/depth')
    assert depth.header.frame_id == 'cam_left' and depth.header.stamp.sec == 100
    centre = float_image(depth)[105:135, 140:180]
    assert np.nanmedian(centre) == pytest.approx(NEAR_BOX, rel=0.03)


@pytest.mark.slow
def test_depth_drops_pairs_whose_camera_info_is_nan_or_has_no_focal_length(
        rig, start_node, ros_node):
    """A right P[0, 0] of 0 crashed stereo_depth (ZeroDivisionError); NaN is dropped too."""
    node = start_node('stereo_depth')
    rec = outputs(ros_node)
    pair = PairSender(ros_node, rig, 200)
    for change, message in (({0: 0.0}, 'projection_matrix has no focal length'),
                            ({2: math.nan}, 'NaN or infinite')):
        assert ros_node.spin_until(lambda: pair.send(right_p=change) or
                                   message in node.output(), 15.0), node.output()
        assert node.proc.poll() is None, node.output()
    assert rec.count('stereo/depth') == 0
    assert ros_node.spin_until(lambda: pair.send() or rec.count('stereo/depth') > 0, 10.0), \
        node.output()
    centre = float_image(rec.last('stereo/depth'))[105:135, 140:180]
    assert np.nanmedian(centre) == pytest.approx(NEAR_BOX, rel=0.03)


@pytest.mark.slow
def test_a_missing_camera_is_not_fatal(start_node, ros_node, tmp_path):
    for side in ('left', 'right'):   # as ROS's cameracalibrator writes them
        shutil.copy(DATA / 'calibration' / f'{side}.yaml', tmp_path)
    camera = start_node('stereo_camera', '-p', 'device:=/dev/video_tetrabot_none', '-p',
                        f'left_calibration:=file://{tmp_path}/left.yaml', '-p',
                        f'right_calibration:={tmp_path}/right.yaml', '-p', 'reopen_period:=0.2')
    assert ros_node.spin_until(lambda: 'not available' in camera.output(), 15.0)
    ros_node.spin_until(lambda: False, 1.0)   # the stimulus: five retries must not stop it
    assert camera.proc.poll() is None, camera.output()


@pytest.mark.parametrize('node, params, message', [   # quick: stops at start-up
    ('stereo_camera', (), 'left_calibration is not set'),
    ('stereo_camera', ('-p', 'left_calibration:=/nonexistent/left.yaml', '-p',
                       'right_calibration:=/nonexistent/right.yaml'), 'cannot read'),
    ('stereo_camera', 'same', 'Tx = 0'),
    ('stereo_camera', 'small', 'delivers 320x120 frames'),
    ('stereo_depth', ('-p', 'correlation_window_size:=20'), 'correlation_window_size'),
    ('stereo_depth', ('-p', 'uniqueness_ratio:=15'), 'uniqueness_ratio must be of type float'),
    ('stereo_depth', ('-p', 'follow_orientation:=true'), 'camera_limbs'),
])
def test_bad_configuration_stops_at_start_up(rig, start_node, tmp_path, node, params, message):
    if params == 'same':
        params = ('-p', f'left_calibration:={rig["left"]}', '-p', f'right_calibration:='
                  f'{rig["left"]}', '-p', f'video_file:={rig["video"]}')
    elif params == 'small':
        small = tmp_path / 'small.avi'
        synthetic.write_video(small, [rig['frame'][::2, ::2]] * 2)
        params = camera_args(rig, video=str(small))
    proc = start_node(node, *params)
    assert proc.wait(20.0) == 2
    assert '[FATAL]' in proc.output() and message in proc.output(), proc.output()


def test_camera_info_round_trip(rig):
    from tetrabot_ros.ros.stereo_camera import camera_info_msg
    from tetrabot_ros.ros.stereo_depth import calibration_from_info
    for calibration in rig['calibration']:
        back = calibration_from_info(camera_info_msg(calibration, 'f'))
        for name in ('k', 'd', 'r', 'p'):
            np.testing.assert_array_equal(getattr(back, name), getattr(calibration, name))
    assert math.isclose(-back.tx / back.fx, 0.060, rel_tol=0.01)
