"""
stereo_camera: the side-by-side USB stereo camera as a left and a right ROS camera.

Frames come from an OpenCV camera (device: index or path; width x height at fps
requested), a side-by-side video file (video_file: paced at fps, looped if loop)
or a sensor_msgs/Image topic of another driver (input_topic). Each frame is split
(left_half: which half is the left eye) and published as stereo/left/image_raw,
stereo/right/image_raw and their camera_info from left_calibration and
right_calibration (camera_calibration_parsers YAML, as `tetrabot calibrate` or
ROS's cameracalibrator write them), with one stamp, sensor-data QoS.

A camera that stops delivering frames is reported and reopened every
reopen_period seconds. Missing or mismatched calibration stops the node at
start-up; frames of another size are dropped with a throttled warning.

usage: stereo_camera --ros-args --params-file config/stereo.yaml [-p device:=1]
"""

import os
from pathlib import Path
import sys
import threading
import time

import cv2
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import CameraInfo, Image

from .lifecycle import ConfigError, run_node
from .parameters import declare_parameters, STEREO_CAMERA
from ..model.params import default_config_path
from ..vision.camera_info import load_calibration, resolve_url
from ..vision.frames import (CHANNELS, image_array, image_fields, LEFT_HALVES,
                             split_side_by_side)
from ..vision.stereo_model import StereoModel


def find_calibration(url):
    """Return the calibration file for ``url``; relative names also in the package config."""
    path = resolve_url(url)
    if path.is_absolute() or path.exists():
        return str(path)
    # The config/ of the model file: the ament index's share/ first (a colcon install).
    for folder in (default_config_path().parent,
                   Path(sys.prefix) / 'share' / 'tetrabot_ros' / 'config',
                   Path(__file__).resolve().parents[2] / 'config'):
        if (folder / path).is_file():
            return str(folder / path)
    return str(path)


def quiet_opencv():
    """Keep OpenCV's own warnings (one per failed open) out of the log from now on."""
    logging = getattr(getattr(cv2, 'utils', None), 'logging', None)
    if hasattr(logging, 'setLogLevel'):  # OpenCV 4.x with cv2.utils, 5.x
        logging.setLogLevel(logging.LOG_LEVEL_ERROR)
    elif hasattr(cv2, 'setLogLevel'):  # older 4.x builds
        cv2.setLogLevel(2)  # LOG_LEVEL_ERROR


def camera_info_msg(calibration, frame_id):
    """Return the sensor_msgs/CameraInfo of a CameraCalibration."""
    msg = CameraInfo()
    msg.header.frame_id = frame_id
    msg.width, msg.height = calibration.width, calibration.height
    msg.distortion_model = calibration.distortion_model
    msg.d = [float(v) for v in calibration.d]
    msg.k = calibration.k.ravel().tolist()
    msg.r = calibration.r.ravel().tolist()
    msg.p = calibration.p.ravel().tolist()
    return msg


class StereoCameraNode(Node):
    """Splits side-by-side frames into left and right image_raw with camera_info."""

    def __init__(self):
        super().__init__('stereo_camera')
        p = declare_parameters(self, STEREO_CAMERA)
        self.p = p
        if p['left_half'] not in LEFT_HALVES:
            raise ConfigError(f"stereo_camera: left_half must be 'first' or 'second', "
                              f"got {p['left_half']!r}")
        if p['encoding'] not in ('bgr8', 'mono8'):
            raise ConfigError(f"stereo_camera: encoding must be 'bgr8' or 'mono8', "
                              f"got {p['encoding']!r}")
        if p['fourcc'] and len(p['fourcc']) != 4:
            raise ConfigError(f"stereo_camera: fourcc must be 4 characters (e.g. 'MJPG') or "
                              f"empty, got {p['fourcc']!r}")
        if p['video_file'] and p['input_topic']:
            raise ConfigError('stereo_camera: set video_file or input_topic, not both')
        calibrations = []
        for side in ('left', 'right'):
            if not p[f'{side}_calibration']:
                raise ConfigError(f'stereo_camera: {side}_calibration is not set: give the '
                                  f'{side}.yaml written by `tetrabot calibrate`')
            try:
                calibrations.append(load_calibration(find_calibration(p[f'{side}_calibration'])))
            except ValueError as err:
                raise ConfigError(f'stereo_camera: {side}_calibration: {err}') from None
        try:
            StereoModel(*calibrations)
        except ValueError as err:
            raise ConfigError(f'stereo_camera: calibration files: {err}') from None
        left, _ = calibrations
        self.frame_size = (2 * left.width, left.height)
        self.infos = [camera_info_msg(c, p[f'{side}_frame_id'])
                      for c, side in zip(calibrations, ('left', 'right'))]
        qos = qos_profile_sensor_data
        self.image_pubs = [self.create_publisher(Image, f'stereo/{side}/image_raw', qos)
                           for side in ('left', 'right')]
        self.info_pubs = [self.create_publisher(CameraInfo, f'stereo/{side}/camera_info', qos)
                          for side in ('left', 'right')]
        self._stop = threading.Event()
        self._thread = None
        self._cap = None
        if p['input_topic']:
            self.create_subscription(Image, p['input_topic'], self._on_image, qos)
            self.get_logger().info(f'splitting frames of {p["input_topic"]}')
            return
        self.source = p['video_file'] or p['device']
        self.replay = bool(p['video_file']) or os.path.isfile(self.source)
        if p['video_file']:
            if not os.path.isfile(p['video_file']):
                raise ConfigError(f'stereo_camera: video_file {p["video_file"]} does not exist')
            if not self._open():
                raise ConfigError(f'stereo_camera: OpenCV cannot read video_file '
                                  f'{p["video_file"]}')
        else:
            self._open()
        self._thread = threading.Thread(target=self._capture_loop, daemon=True)
        self._thread.start()

    def _open(self):
        """Open the camera or file; check its frame size; return whether it is open."""
        p = self.p
        source = int(self.source) if self.source.isdigit() else self.source
        cap = cv2.VideoCapture(source)
        if not cap.isOpened():
            cap.release()
            return False
        if not self.replay:
            if len(p['fourcc']) == 4:
                cap.set(cv2.CAP_PROP_FOURCC, cv2.VideoWriter_fourcc(*p['fourcc']))
            cap.set(cv2.CAP_PROP_FRAME_WIDTH, p['width'])
            cap.set(cv2.CAP_PROP_FRAME_HEIGHT, p['height'])
            cap.set(cv2.CAP_PROP_FPS, p['fps'])
        size = (int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT)))
        if size != self.frame_size and size != (0, 0):
            cap.release()
            raise ConfigError(
                f'stereo_camera: {self.source} delivers {size[0]}x{size[1]} frames but the '
                f'calibration is for {self.frame_size[0]}x{self.frame_size[1]} (two '
                f'{self.frame_size[0] // 2}x{self.frame_size[1]} halves): set width/height or '
                'recalibrate')
        self._cap = cap
        self.get_logger().info(f'reading {self.source} ({size[0]}x{size[1]})')
        return True

    def _capture_loop(self):
        p, log = self.p, self.get_logger()
        period = 1.0 / p['fps']
        due = time.monotonic()
        while not self._stop.is_set():
            if self._cap is None:
                try:
                    reopened = self._open()
                except ConfigError as err:
                    log.error(str(err), throttle_duration_sec=10.0)
                    reopened = False
                if not reopened:
                    quiet_opencv()  # its reason was printed once; ours follows
                    log.warning(f'camera {self.source} is not available; retrying every '
                                f'{p["reopen_period"]} s', throttle_duration_sec=10.0)
                    self._stop.wait(p['reopen_period'])
                    continue
                log.info(f'camera {self.source} reopened')
            if self.replay:
                due = max(due + period, time.monotonic() - period)
                self._stop.wait(max(0.0, due - time.monotonic()))
            ok, frame = self._cap.read()
            if not ok and p['video_file'] and p['loop']:
                self._cap.set(cv2.CAP_PROP_POS_FRAMES, 0)
                ok, frame = self._cap.read()
            if not ok:
                self._cap.release()
                self._cap = None
                if p['video_file']:
                    log.info(f'end of {self.source}')
                    return
                log.warning(f'camera {self.source} stopped delivering frames; reopening every '
                            f'{p["reopen_period"]} s')
                self._stop.wait(p['reopen_period'])
                continue
            stamp = self.get_clock().now().to_msg()
            try:
                if p['encoding'] == 'mono8' and frame.ndim == 3:
                    frame = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
                self.publish(frame, 'mono8' if frame.ndim == 2 else 'bgr8', stamp)
            except (ValueError, cv2.error) as err:
                log.warning(f'frame dropped: {err}', throttle_duration_sec=5.0)

    def _on_image(self, msg):
        try:
            frame = image_array(msg.height, msg.width, msg.encoding, msg.step, msg.data)
        except ValueError as err:
            self.get_logger().warning(f'{self.p["input_topic"]}: frame dropped: {err}',
                                      throttle_duration_sec=5.0)
            return
        self.publish(frame, msg.encoding, msg.header.stamp)

    def publish(self, frame, encoding, stamp):
        """Split one side-by-side frame and publish both images and camera infos."""
        if (frame.shape[1], frame.shape[0]) != self.frame_size or encoding not in CHANNELS:
            self.get_logger().warning(
                f'frame dropped: {frame.shape[1]}x{frame.shape[0]} {encoding}, the calibration '
                f'is for {self.frame_size[0]}x{self.frame_size[1]} side-by-side frames',
                throttle_duration_sec=5.0)
            return
        halves = split_side_by_side(frame, self.p['left_half'])
        for image, info, image_pub, info_pub in zip(halves, self.infos, self.image_pubs,
                                                    self.info_pubs):
            msg = Image(**image_fields(image, encoding))
            msg.header.stamp = stamp
            msg.header.frame_id = info.header.frame_id
            info.header.stamp = stamp
            image_pub.publish(msg)
            info_pub.publish(info)

    def on_shutdown(self):
        """Stop the capture thread and release the camera."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        if self._cap is not None:
            self._cap.release()


def main(args=None):
    """Run the stereo_camera node."""
    sys.exit(run_node(StereoCameraNode, args, __doc__))
