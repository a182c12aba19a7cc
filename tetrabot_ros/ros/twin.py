"""
twin: the MuJoCo digital twin as a node, the "hardware" of pressure_driver's sim backend.

Serves the sim backend's UNIX datagram socket (``hardware.sim``: 12 setpoints in, the
12 simulated regulator outputs back; no DDS on the safety path), steps the twin at
``real_time_factor`` and publishes:

  /clock        rosgraph_msgs/Clock     simulated time, every servo period (10 ms)
  imu           sensor_msgs/Imu         hub frame (base_link): acceleration with gravity,
                                        angular velocity, orientation; sensor-data QoS
  twin/odom     nav_msgs/Odometry       ground-truth hub pose in odom (the start pose)

Parameters: socket, scene_file, real_time_factor, publish_rate_hz, friction, odom_frame,
base_frame and the model parameters (config/tetrabot.yaml); see the README, section
"Digital twin". A step that fails stops the node with exit 1: the driver then sees no
answer and reports the backend lost.

usage: twin [--ros-args --params-file config/tetrabot.yaml -p scene_file:=ledge.yaml]
"""

import sys
import threading
import time

from builtin_interfaces.msg import Time
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu

from .lifecycle import ConfigError, run_node
from .parameters import declare_model_parameters, declare_parameters, TWIN
from ..hardware.base import BackendUnavailable
from ..hardware.sim import SET, TwinServer
from ..interfaces import Topic
from ..model.pressure import PA_PER_BAR

#: Simulated time a step may fall behind the wall before the twin stops catching up [s].
MAX_LAG_S = 0.25


def _stamp(t):
    sec = int(t)
    return Time(sec=sec, nanosec=int(round((t - sec) * 1e9)) % 1000000000)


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
            self.twin = Twin(model, TwinParams(friction=p['friction']), scene)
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
        self.exit_code = None
        self.requests = self.refused = 0
        self.lock = threading.Lock()
        self.stop = threading.Event()
        self.clock_pub = self.create_publisher(Clock, '/clock', 10)
        self.imu_pub = self.create_publisher(Imu, Topic.IMU, qos_profile_sensor_data)
        self.odom_pub = self.create_publisher(Odometry, 'twin/odom', 10)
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
                try:
                    self.twin.command(values_pa / PA_PER_BAR)
                except ValueError as err:
                    self.refused += 1
                    self.get_logger().warning(f'refused setpoints: {err}',
                                              throttle_duration_sec=1.0)
                    raise
            return self.twin.bank.pressure(self.twin.t) * PA_PER_BAR

    def _serve(self):
        while not self.stop.is_set():
            self.server.serve_once(self._handle, timeout_s=0.1)

    # --- stepping and sensors ---------------------------------------------------------------
    def _simulate(self):
        dt = self.twin.twin.servo_period
        wall0, sim0 = time.monotonic(), self.twin.t
        next_publish = 0.0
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
            with self.lock:
                self.twin.advance(dt)
                t = self.twin.t
                self.clock_pub.publish(Clock(clock=_stamp(t)))
                if t >= next_publish:
                    next_publish = t + self.publish_period
                    self._publish_sensors(_stamp(t))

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
        odom = Odometry()
        odom.header.stamp, odom.header.frame_id = stamp, self.frames[0]
        odom.child_frame_id = self.frames[1]
        pose, twist = odom.pose.pose, odom.twist.twist
        pose.position.x, pose.position.y = map(float, pos[:2] - self.origin[:2])
        pose.position.z = float(pos[2])
        (pose.orientation.w, pose.orientation.x, pose.orientation.y,
         pose.orientation.z) = map(float, twin.data.xquat[self.hub])
        twist.linear.x, twist.linear.y, twist.linear.z = map(float, rot.T @ velocity)
        twist.angular.x, twist.angular.y, twist.angular.z = map(float, rate)
        self.odom_pub.publish(odom)

    def on_shutdown(self):
        """Stop both threads, close the socket and the twin (called by run_node)."""
        self.stop.set()
        for thread in self.threads:
            thread.join(timeout=2.0)
        self.server.close()
        self.get_logger().info(
            f'twin: {self.twin.t:.2f} s simulated, {self.requests} backend requests, '
            f'{self.refused} refused')
        self.twin.close()


def main(args=None):
    """Run the twin node."""
    sys.exit(run_node(lambda: TwinNode(), args, __doc__))


if __name__ == '__main__':
    main()
