"""
twin: the MuJoCo digital twin as a node, the "hardware" of pressure_driver's sim backend.

Serves the sim backend's UNIX datagram socket (``hardware.sim``: 12 setpoints in, the
12 simulated regulator outputs back; no DDS on the safety path), steps the twin at
``real_time_factor`` and publishes:

  /clock        rosgraph_msgs/Clock     simulated time, every servo period (10 ms)
  imu           sensor_msgs/Imu         hub frame (base_link): acceleration with gravity,
                                        angular velocity, orientation; sensor-data QoS
  twin/odom     nav_msgs/Odometry       ground-truth hub pose in odom (the start pose)
  /tf           tf2_msgs/TFMessage      odom -> base_link, the same pose (if tf2_msgs imports;
                                        else logged once at start: /tf is off)
  stereo/left/image_raw, stereo/right/image_raw, stereo/left/camera_info,
  stereo/right/camera_info
                sensor_msgs/Image rgb8 and CameraInfo: the stereo camera on limb 1's tip at
                camera_fps of simulated time, as stereo_camera publishes them, with the
                calibration of the rendered cameras (sim.camera); sensor-data QoS

Parameters: socket, scene_file, real_time_factor, publish_rate_hz, friction,
regulator_tau_s, regulator_dead_time_s, fault, fault_channel, fault_other_channel,
fault_size, floor_tilt_deg, floor_tilt_direction_deg, odom_frame, base_frame,
camera_fps, left_frame_id, right_frame_id, video_file, video_fps and the model
parameters (config/tetrabot.yaml); see the README, section "Digital twin". A step that
fails stops the node with exit 1: the driver then sees no answer and reports the backend
lost. ``video_file`` and the stereo frames are rendered in the step thread (outside the
lock the socket thread takes), ``video_file`` closed at shutdown (SIGINT, SIGTERM). A
twin that steps slower than ``real_time_factor`` while it renders the camera lowers the
camera's rate (halved per 3 s window, down to camera_min_fps) and logs each change once
with the measured factor (sim.pacing); its closing line gives the simulated and wall
seconds and their ratio. With the graph on the twin's /clock (use_sim_time) slower than
real time is slower, not wrong.

usage: twin [--ros-args --params-file config/tetrabot.yaml -p scene_file:=ledge.yaml]
"""

import math
from pathlib import Path
import sys
import threading
import time

from builtin_interfaces.msg import Time
from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, Imu

from .lifecycle import ConfigError, run_node
from .parameters import declare_model_parameters, declare_parameters, TWIN
from .stereo_camera import camera_info_msg
from ..hardware.base import BackendUnavailable
from ..hardware.channel_faults import ChannelFault
from ..hardware.sim import SET, TwinServer
from ..interfaces import seconds_stamp, Topic
from ..model.pressure import PA_PER_BAR
from ..sim.pacing import CameraGovernor, RealTimeMeter
from ..vision.frames import image_fields, split_side_by_side

#: Simulated time a step may fall behind the wall before the twin stops catching up [s]:
#: two steps. Catching up would step in a burst, and a graph on the twin's /clock would
#: tick its timers (the gait's 100 Hz commands) in that burst, faster than the driver's
#: queue drains; a twin that falls behind runs evenly slower instead.
MAX_LAG_S = 0.02


#: How to get /tf where tf2_msgs is missing (no PyPI wheel of it for the venv build).
TF2_HINT = 'sudo apt install ros-jazzy-tf2-msgs (a ROS 2 Jazzy install has it)'


def _stamp(t):
    sec, nanosec = seconds_stamp(t)
    return Time(sec=sec, nanosec=nanosec)


def ground_truth(stamp, frames, position, quaternion, velocity, rate):
    """
    Return (Odometry, TransformStamped) of one hub pose: the same pose in both.

    ``frames``: (odom, base_link); ``position`` (3,) in odom [m]; ``quaternion``
    (w, x, y, z) of base_link in odom; ``velocity`` (3,) [m/s] and ``rate`` (3,)
    [rad/s] in base_link (the odometry's twist).
    """
    odom = Odometry()
    odom.header.stamp, odom.header.frame_id = stamp, frames[0]
    odom.child_frame_id = frames[1]
    pose, twist = odom.pose.pose, odom.twist.twist
    pose.position.x, pose.position.y, pose.position.z = map(float, position)
    (pose.orientation.w, pose.orientation.x, pose.orientation.y,
     pose.orientation.z) = map(float, quaternion)
    twist.linear.x, twist.linear.y, twist.linear.z = map(float, velocity)
    twist.angular.x, twist.angular.y, twist.angular.z = map(float, rate)
    tf = TransformStamped(header=odom.header, child_frame_id=odom.child_frame_id)
    tf.transform.translation.x, tf.transform.translation.y, tf.transform.translation.z = (
        pose.position.x, pose.position.y, pose.position.z)
    tf.transform.rotation = pose.orientation
    return odom, tf


class TwinNode(Node):
    """Steps the twin in a thread of its own and answers the sim backend in another."""

    def __init__(self):
        super().__init__('twin')
        model = declare_model_parameters(self)
        p = declare_parameters(self, TWIN)
        try:
            from ..sim.mjcf import TwinParams
            from ..sim.scene import load_scene
            from ..sim.twin import Twin

            scene = load_scene(p['scene_file']) if p['scene_file'] else None
            physics = TwinParams(friction=p['friction'],
                                 floor_tilt=math.radians(p['floor_tilt_deg']),
                                 floor_tilt_direction=math.radians(
                                     p['floor_tilt_direction_deg']))
            fault = (ChannelFault(p['fault'], p['fault_channel'], p['fault_other_channel'],
                                  p['fault_size']) if p['fault'] else None)
            self.twin = Twin(model, physics, scene, tau_s=p['regulator_tau_s'],
                             dead_time_s=p['regulator_dead_time_s'], fault=fault)
        except (ImportError, ValueError) as err:
            raise ConfigError(f'twin: {err}') from None
        try:
            self.server = TwinServer(p['socket'])
        except BackendUnavailable as err:
            self.twin.close()
            raise ConfigError(str(err)) from None
        self.rtf = p['real_time_factor']
        self.publish_period = 1.0 / p['publish_rate_hz']
        self.frames = (p['odom_frame'], p['base_frame'])
        self.video_file, self.video_fps = p['video_file'], p['video_fps']
        if self.video_file and not Path(self.video_file).resolve().parent.is_dir():
            self.twin.close()
            self.server.close()
            raise ConfigError(f'twin: video_file {self.video_file}: its folder does not exist')
        self.video = None
        self.exit_code = None
        self.requests = self.refused = 0
        self.last_setpoints = None
        self.lock = threading.Lock()
        self.stop = threading.Event()
        self.clock_pub = self.create_publisher(Clock, '/clock', 10)
        self.imu_pub = self.create_publisher(Imu, Topic.IMU, qos_profile_sensor_data)
        self.odom_pub = self.create_publisher(Odometry, 'twin/odom', 10)
        self.camera_period = 1.0 / p['camera_fps'] if p['camera_fps'] > 0.0 else None
        self.governor = CameraGovernor(p['camera_fps'], self.rtf, p['camera_min_fps'])
        self.meter = RealTimeMeter()
        if self.camera_period is not None:
            from ..sim.camera import FRAME_SIZE, stereo_calibration

            self.frame_size = FRAME_SIZE
            self.camera_infos = [camera_info_msg(c, p[f'{side}_frame_id']) for c, side in
                                 zip(stereo_calibration(self.twin.model), ('left', 'right'))]
            self.camera_pubs = [(self.create_publisher(Image, f'stereo/{side}/image_raw',
                                                       qos_profile_sensor_data),
                                 self.create_publisher(CameraInfo, f'stereo/{side}/camera_info',
                                                       qos_profile_sensor_data))
                                for side in ('left', 'right')]
        try:
            from tf2_msgs.msg import TFMessage
            self.tf_type = TFMessage
            self.tf_pub = self.create_publisher(TFMessage, '/tf', 10)
        except ImportError:
            self.tf_type = self.tf_pub = None
            self.get_logger().warning(
                f'/tf is off: tf2_msgs is not installed here (twin/odom has the same pose); '
                f'to get odom -> base_link: {TF2_HINT}')
        self.origin = self.twin.pose()[0]
        self.hub = self.twin.model.body('hub').id
        self.threads = [threading.Thread(target=self._guard(target), daemon=True, name=name)
                        for target, name in ((self._serve, 'twin-socket'),
                                             (self._simulate, 'twin-step'))]
        for thread in self.threads:
            thread.start()
        self.get_logger().info(
            f'twin on {self.server.address.replace(chr(0), "@")}; real-time factor '
            f'{self.rtf}; scene {p["scene_file"] or "flat floor"}')

    def _guard(self, target):
        def run():
            try:
                target()
            except Exception as err:  # noqa: B902 - any failure is the twin's death
                self.get_logger().error(f'twin stopped: {type(err).__name__}: {err}')
                self.exit_code = 1
                self.stop.set()
        return run

    # --- the sim backend's end ------------------------------------------------------------
    def _handle(self, kind, values_pa):
        with self.lock:
            self.requests += 1
            if kind == SET:
                setpoints = values_pa / PA_PER_BAR
                try:
                    self.twin.command(setpoints)
                    self.last_setpoints = setpoints
                except ValueError as err:
                    self.refused += 1
                    self.get_logger().warning(f'refused setpoints: {err}',
                                              throttle_duration_sec=1.0)
                    raise
            return self.twin.measured() * PA_PER_BAR

    def _serve(self):
        while not self.stop.is_set():
            self.server.serve_once(self._handle, timeout_s=0.1)

    # --- stepping and sensors ---------------------------------------------------------------
    def _simulate(self):
        try:
            self._open_video()
            self._step_loop()
        finally:
            if self.video is not None:
                self.video.close()
            self.twin.close()   # the renderers' GL contexts are current in this thread only

    def _open_video(self):
        """Open ``video_file`` here, in the step thread that renders it (its GL context)."""
        if not self.video_file:
            return
        from ..sim.video import VideoWriter
        try:
            self.video = VideoWriter(self.twin, self.video_file, fps=self.video_fps)
        except (OSError, RuntimeError) as err:
            self.get_logger().error(f'no video: {err}')
            return
        self.get_logger().info(f'video {self.video_file} at {self.video_fps:g} fps of sim time')

    def _step_loop(self):
        dt = self.twin.twin.servo_period
        wall0, sim0 = time.monotonic(), self.twin.t
        next_publish = next_frame = 0.0
        while not self.stop.is_set():
            target = sim0 + self.rtf * (time.monotonic() - wall0)
            if self.twin.t + dt > target:
                self.stop.wait(min(0.005, (self.twin.t + dt - target) / self.rtf))
                continue
            if target - self.twin.t > MAX_LAG_S:       # slower than asked: do not catch up
                self.get_logger().warning(
                    f'the twin runs slower than real_time_factor {self.rtf}',
                    throttle_duration_sec=10.0)
                wall0, sim0 = time.monotonic(), self.twin.t
            # the socket thread answers the driver while MuJoCo steps: a command the gait
            # sends on this /clock must not wait for the next step to end
            self.twin.advance(dt, guard=self.lock)
            with self.lock:
                t, wall = self.twin.t, time.monotonic()
                self.meter.update(t, wall)
                self.clock_pub.publish(Clock(clock=_stamp(t)))
                if t >= next_publish:
                    next_publish = t + self.publish_period
                    self._publish_sensors(_stamp(t))
            if self.video is not None:
                self.video(self.twin)
            # Rendering reads data, which only this thread writes: outside the lock, so the
            # socket thread answers the driver meanwhile.
            rendered = 0
            if self.camera_period is not None and t >= next_frame - 1e-9:
                next_frame += self.camera_period
                if next_frame <= t:                     # behind: no burst of frames
                    next_frame = t + self.camera_period
                rendered = self._publish_frame(_stamp(t))
            if self.camera_period is not None:
                lowered = self.governor.update(t, wall, rendered)
                if lowered is not None:
                    self.camera_period = self.governor.period
                    self.get_logger().warning(str(lowered))

    def _publish_sensors(self, stamp):
        twin = self.twin
        acc, gyro, quat = twin.imu()
        imu = Imu()
        imu.header.stamp, imu.header.frame_id = stamp, self.frames[1]
        (imu.orientation.w, imu.orientation.x, imu.orientation.y, imu.orientation.z) = map(
            float, quat)
        (imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z) = map(
            float, gyro)
        (imu.linear_acceleration.x, imu.linear_acceleration.y,
         imu.linear_acceleration.z) = map(float, acc)
        self.imu_pub.publish(imu)
        pos, rot = twin.pose()
        velocity, rate = twin.velocity()
        pos[:2] -= self.origin[:2]
        odom, tf = ground_truth(stamp, self.frames, pos, twin.data.xquat[self.hub],
                                rot.T @ velocity, rate)
        self.odom_pub.publish(odom)
        if self.tf_pub is not None:
            self.tf_pub.publish(self.tf_type(transforms=[tf]))

    def _publish_frame(self, stamp):
        """Render the side-by-side frame; publish both eyes; return the frames rendered (0, 1)."""
        if not any(image_pub.get_subscription_count() for image_pub, _ in self.camera_pubs):
            return 0                    # nobody looks: no render
        try:
            frame = self.twin.stereo_frame(*self.frame_size)
        except RuntimeError as err:     # no offscreen GL: the twin runs on without
            self.get_logger().error(f'stereo camera off: {err}')
            self.camera_period = None
            return 0
        for image, info, (image_pub, info_pub) in zip(split_side_by_side(frame),
                                                      self.camera_infos, self.camera_pubs):
            msg = Image(**image_fields(image, 'rgb8'))
            msg.header.stamp, msg.header.frame_id = stamp, info.header.frame_id
            info.header.stamp = stamp
            image_pub.publish(msg)
            info_pub.publish(info)
        return 1

    def on_shutdown(self):
        """Stop both threads, close the socket and the twin (called by run_node)."""
        self.stop.set()
        for thread in self.threads:
            thread.join(timeout=2.0)
        self.server.close()
        last = ('none' if self.last_setpoints is None
                else f'{[round(float(v), 2) for v in self.last_setpoints]} bar')
        sim, wall, factor = self.meter.totals()
        camera = (f', camera {self.governor.fps:g} fps' if self.camera_period is not None
                  else '')
        self.get_logger().info(
            f'twin: {self.twin.t:.2f} s simulated, {sim:.2f} s stepped in {wall:.2f} s of wall '
            f'time (real-time factor {factor:.2f}){camera}, {self.requests} backend requests, '
            f'{self.refused} refused, last setpoints {last}' + (
                f'; video {self.video_file}: {self.video.frames} frames'
                if self.video is not None else ''))
        self.twin.close()


def main(args=None):
    """Run the twin node."""
    sys.exit(run_node(lambda: TwinNode(), args, __doc__))


if __name__ == '__main__':
    main()
