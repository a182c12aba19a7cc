"""
stereo_depth: disparity, depth, preview and obstacle range from the stereo camera.

Subscribes CAMERA/left/image_raw, CAMERA/left/camera_info, CAMERA/right/image_raw
and CAMERA/right/camera_info (sensor-data QoS, paired by exact stamp), rectifies
both images with their camera_info, matches them with StereoBM (stereo_algorithm
0, correlation_window_size 21 as in the paper) or SGBM (1) and publishes, with
the left image's stamp and frame_id:

  stereo/disparity       stereo_msgs/DisparityImage, filled as stereo_image_proc does
  stereo/depth           sensor_msgs/Image 32FC1, metres, NaN where invalid (REP-118)
  stereo/depth/preview   sensor_msgs/Image mono8, closer is lighter
  obstacle_range         sensor_msgs/Range: the range_percentile of the depths in the
                         central range_roi_width x range_roi_height of the image
                         (+inf if less than range_min_valid of it is seen)

Only what has a subscriber is computed: each pair is rectified and matched only if
one of the four topics has one, the depth image only for stereo/depth, the preview
only for stereo/depth/preview, and the obstacle range from the disparities of its
region only for obstacle_range (the operator console's and the recorder's).

Matcher parameters have stereo_image_proc's names and ranges and, like the camera
choice, can be changed at runtime. CAMERA is the `camera` parameter or, with
follow_orientation, the camera_limbs entry (one image-topic prefix per limb 1..4)
of the limb that plays follow_role in the gait generator's latched `orientation`,
so a robot with a camera per limb keeps its forward view after a topple.

usage: stereo_depth --ros-args --params-file config/stereo.yaml [-p camera:=stereo]
"""

import sys

import cv2
from rcl_interfaces.msg import SetParametersResult
from rclpy.exceptions import ParameterUninitializedException
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import CameraInfo, Image, Range, RegionOfInterest
from std_msgs.msg import String
from stereo_msgs.msg import DisparityImage

from .lifecycle import ConfigError, run_node
from .messages import LATCHED_QOS
from .parameters import declare_parameters, RANGE_FIELDS, stereo_depth_parameters
from ..model.topology import ROLES
from ..vision.camera_info import CameraCalibration
from ..vision.camera_select import camera_for_orientation, check_camera_limbs
from ..vision.depth import MatcherParams, RangeParams, RANGES, StereoDepth
from ..vision.frames import image_array, image_fields
from ..vision.stereo_model import StereoModel
from ..vision.sync import ExactSync

SENSOR_QOS = qos_profile_sensor_data


def calibration_from_info(info):
    """Return the CameraCalibration carried by a sensor_msgs/CameraInfo."""
    return CameraCalibration(width=info.width, height=info.height, k=info.k, d=info.d,
                             r=info.r, p=info.p,
                             distortion_model=info.distortion_model or 'plumb_bob',
                             camera_name=info.header.frame_id or 'camera')


def _info_key(info):
    return (info.width, info.height, info.distortion_model, tuple(info.k), tuple(info.d),
            tuple(info.r), tuple(info.p))


class StereoDepthNode(Node):
    """Runs the StereoDepth core on paired left/right images of the chosen camera."""

    def __init__(self, **kwargs):
        super().__init__('stereo_depth', **kwargs)
        self.depth = None
        declare_parameters(self, stereo_depth_parameters())
        try:
            self.params, self.range_params = self._configure({})
        except ValueError as err:
            raise ConfigError(f'stereo_depth: {err}') from None
        self.add_on_set_parameters_callback(self._check_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)

        self.pubs = {
            'disparity': self.create_publisher(DisparityImage, 'stereo/disparity', SENSOR_QOS),
            'depth': self.create_publisher(Image, 'stereo/depth', SENSOR_QOS),
            'preview': self.create_publisher(Image, 'stereo/depth/preview', SENSOR_QOS),
            'range': self.create_publisher(Range, 'obstacle_range', SENSOR_QOS),
        }
        self.sync = ExactSync(4, self._on_pair, self._value('queue_size'))
        self.subs = []
        self.camera = None
        self._model_key = None
        self.orientation = None
        self.create_subscription(String, 'orientation', self._on_orientation, LATCHED_QOS)
        self._select_camera()

    # Parameters ---------------------------------------------------------------------------

    def _value(self, name, changes=None):
        if changes and name in changes:
            return changes[name]
        return self.get_parameter(name).value

    def _camera_limbs(self, changes=None):
        if changes and 'camera_limbs' in changes:
            return check_camera_limbs(changes['camera_limbs'] or ())
        try:
            return check_camera_limbs(self.get_parameter('camera_limbs').value or ())
        except ParameterUninitializedException:
            return ()

    def _configure(self, changes):
        """Return (MatcherParams, RangeParams) with ``changes``; raise ValueError if invalid."""
        matcher = MatcherParams(**{name: self._value(name, changes)
                                   for name in (*RANGES, 'full_dp')})
        ranges = RangeParams(**{field: self._value(name, changes)
                                for name, field in RANGE_FIELDS.items()})
        if self._value('follow_role', changes) not in ROLES:
            raise ValueError(f'follow_role must be one of {", ".join(ROLES)}')
        if not str(self._value('camera', changes)).strip():
            raise ValueError('camera must name an image-topic prefix, e.g. stereo')
        limbs = self._camera_limbs(changes)
        if self._value('follow_orientation', changes) and not limbs:
            raise ValueError('follow_orientation needs camera_limbs: one prefix per limb 1..4')
        if self.depth is not None:
            matcher.check_fits(*self.depth.model.size)
        return matcher, ranges

    def _check_parameters(self, parameters):
        changes = {p.name: p.value for p in parameters}
        try:
            self._configure(changes)
        except ValueError as err:
            return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters):
        self.params, self.range_params = self._configure({})
        if self.depth is not None:
            self.depth.set_params(self.params)
            self.depth.range_params = self.range_params
        names = {p.name for p in parameters}
        if names & {'camera', 'camera_limbs', 'follow_orientation', 'follow_role'}:
            self._select_camera()

    # Input camera -------------------------------------------------------------------------

    def _on_orientation(self, msg):
        self.orientation = msg.data
        if self._value('follow_orientation'):
            self._select_camera()

    def _select_camera(self):
        """Subscribe to the camera the parameters (and the orientation) choose."""
        camera = self._value('camera')
        if self._value('follow_orientation') and self.orientation is not None:
            try:
                camera = camera_for_orientation(self.orientation, self._camera_limbs(),
                                                self._value('follow_role'))
            except ValueError as err:
                self.get_logger().warning(f'orientation ignored: {err}')
                camera = self.camera or camera
        if camera == self.camera:
            return
        for sub in self.subs:
            self.destroy_subscription(sub)
        self.sync.clear()
        topics = [(Image, 'left/image_raw'), (CameraInfo, 'left/camera_info'),
                  (Image, 'right/image_raw'), (CameraInfo, 'right/camera_info')]
        self.subs = [self.create_subscription(
            kind, f'{camera.rstrip("/")}/{topic}', self._feeder(i), SENSOR_QOS)
            for i, (kind, topic) in enumerate(topics)]
        self.get_logger().info(f'input camera: {camera}')
        self.camera = camera

    def _feeder(self, index):
        def feed(msg):
            stamp = msg.header.stamp
            self.sync.add(index, (stamp.sec, stamp.nanosec), msg)
        return feed

    # Processing ---------------------------------------------------------------------------

    def _stereo_depth(self, left_info, right_info):
        key = (_info_key(left_info), _info_key(right_info))
        if key != self._model_key:
            model = StereoModel(calibration_from_info(left_info),
                                calibration_from_info(right_info))
            self.depth = StereoDepth(model, self.params, self.range_params)
            self._model_key = key
        return self.depth

    def _image(self, image, info, side):
        if (image.width, image.height) != (info.width, info.height):
            raise ValueError(f'{side} image is {image.width}x{image.height}, its camera_info '
                             f'is for {info.width}x{info.height}')
        return image_array(image.height, image.width, image.encoding, image.step, image.data)

    def consumed(self):
        """Return the StereoDepth outputs whose topics have subscribers now."""
        return frozenset(name for name, pub in self.pubs.items()
                         if pub.get_subscription_count())

    def _on_pair(self, left_image, left_info, right_image, right_info):
        outputs = self.consumed()
        try:  # checked even when nothing is consumed, so a bad camera is reported
            depth = self._stereo_depth(left_info, right_info)
            left = self._image(left_image, left_info, 'left')
            right = self._image(right_image, right_info, 'right')
            if not outputs:
                return
            result = depth.process(left, right, outputs,
                                   (left_image.encoding, right_image.encoding))
        except (ValueError, cv2.error) as err:
            self.get_logger().warning(f'{self.camera}: pair dropped: {err}',
                                      throttle_duration_sec=5.0)
            return
        self.publish(result, left_image.header)

    def publish(self, result, header):
        """Publish the outputs a DepthResult holds with the left image's ``header``."""
        pubs = self.pubs
        if result.disparity is not None:
            msg = DisparityImage(header=header, f=result.f, t=result.baseline,
                                 min_disparity=result.min_disparity,
                                 max_disparity=result.max_disparity, delta_d=result.delta_d)
            msg.image = Image(header=header, **image_fields(result.disparity, '32FC1'))
            x, y, w, h = result.valid_window
            msg.valid_window = RegionOfInterest(x_offset=x, y_offset=y, width=w, height=h)
            pubs['disparity'].publish(msg)
        if result.depth is not None:
            pubs['depth'].publish(Image(header=header, **image_fields(result.depth, '32FC1')))
        if result.preview is not None:
            pubs['preview'].publish(Image(header=header,
                                          **image_fields(result.preview, 'mono8')))
        if result.obstacle_range is not None:
            pubs['range'].publish(Range(
                header=header, radiation_type=Range.INFRARED,
                field_of_view=result.field_of_view, min_range=result.min_range,
                max_range=result.max_range, range=result.obstacle_range))


def main(args=None):
    """Run the stereo_depth node."""
    sys.exit(run_node(StereoDepthNode, args, __doc__))
