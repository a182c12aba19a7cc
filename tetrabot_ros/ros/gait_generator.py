"""
gait_generator: run the gait and publish the 12 muscle pressures, remappable after a topple.

Usage: ros2 run tetrabot_ros gait_generator [--ros-args --params-file config/tetrabot.yaml
       --params-file config/teleop.yaml ...]

A thin driver of the generator core (tetrabot_ros.core.generator): inputs go to it, a
timer of the node's clock (use_sim_time works) steps it at rate_hz and the outputs are
published; the gait phase comes from the clock time, so timer jitter does not drift it.
rcl's timer keeps absolute deadlines (t0 + k / rate_hz; a late tick skips to the next
one, never bursts); a changed command steps at once and restarts the period.

Subscribes (reliable, depth 10 unless noted):
  gait/command  sensor_msgs/JointState  named values mode, rho_left, rho_right,
                                        sigma_x, sigma_y, estop (joystick_mapper);
                                        NaN, inf, rho < 0 or > rho_max: refused
  cmd_vel       geometry_msgs/TwistStamped (cmd_vel_stamped: true) or Twist
  imu           sensor_msgs/Imu         sensor-data QoS; linear_acceleration gives up,
                                        angular_velocity the heading hold's yaw
Publishes:
  pressure/command  std_msgs/Float64MultiArray  12 pressures [Pa], limb x muscle layout
  limb_states       sensor_msgs/JointState      limbK_theta, limbK_phi [rad], K = 1..4
  gait/state        sensor_msgs/JointState      mode, orientation, rho per role, ...
  orientation       std_msgs/String             JSON, transient local, depth 1
Services:
  remap_next    std_srvs/Trigger  remap to the next of the 12 orientations
  self_correct  std_srvs/Trigger  right the robot: tumble onto self_correct_top_limb
                                  (or the paper's turn, self_correct_method)
  tumble_front, tumble_left, tumble_right  std_srvs/Trigger  tumble so that the limb in
                                  that role comes up (the IMU decides when it has)
  /diagnostics  diagnostic_msgs/DiagnosticArray  how each self-correction or tumble ended
Parameters: the model's (config/tetrabot.yaml, read-only) and rate_hz, command_timeout,
  top_limb, front_limb, auto_orientation, imu_*, self_correct_*, tumble_timeout,
  cmd_vel_* (see README). A remap the generator makes itself (after a tumble) sets
  top_limb and front_limb.
"""

import sys

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import Trigger

from .lifecycle import ConfigError, run_node
from .messages import COMMAND_QOS, LATCHED_QOS, Preallocated, pressure_buffer
from .parameters import declare_model_parameters, declare_parameters, GAIT_GENERATOR
from ..core.commands import MalformedInput
from ..core.generator import Generator, GeneratorConfig, Offer
from ..interfaces import (LIMB_STATE_NAMES, seconds_stamp, Service, stamp_seconds, STATE_NAMES,
                          Topic)


class GaitGeneratorNode(Node):
    """The gait on a clock timer, its command sources, outputs and the topple remap."""

    def __init__(self):
        """Declare parameters, build the gait and wire topics, services and the timer."""
        super().__init__('gait_generator')
        self.model = declare_model_parameters(self)
        self.cfg = declare_parameters(self, GAIT_GENERATOR, self.model)
        try:
            self.core = Generator(self.model, GeneratorConfig.from_parameters(self.cfg),
                                  info=self.get_logger().info)
        except ValueError as err:
            raise ConfigError(str(err)) from err

        self.pub_pressure = self.create_publisher(Float64MultiArray, Topic.PRESSURE_COMMAND,
                                                  COMMAND_QOS)
        self.pub_limbs = self.create_publisher(JointState, Topic.LIMB_STATES, COMMAND_QOS)
        self.pub_state = self.create_publisher(JointState, Topic.GAIT_STATE, COMMAND_QOS)
        self.pub_orientation = self.create_publisher(String, Topic.ORIENTATION, LATCHED_QOS)
        # the tick's messages, serialized once: the core writes each step into their bytes
        self._pressure = pressure_buffer()
        self._limbs = Preallocated(JointState(name=list(LIMB_STATE_NAMES)), 'position',
                                   len(LIMB_STATE_NAMES))
        self._state = Preallocated(JointState(name=list(STATE_NAMES)), 'position',
                                   len(STATE_NAMES))
        self._into = (self._pressure.values, self._limbs.values, self._state.values)
        self._stamped = ((self.pub_limbs, self._limbs), (self.pub_state, self._state))
        self._clock = self.get_clock()
        self.create_subscription(JointState, Topic.GAIT_COMMAND, self._on_command, COMMAND_QOS)
        if self.cfg['cmd_vel_stamped']:
            from geometry_msgs.msg import TwistStamped
            self.create_subscription(TwistStamped, Topic.CMD_VEL,
                                     lambda m: self._on_twist(m.twist, m.header.stamp),
                                     COMMAND_QOS)
        else:
            from geometry_msgs.msg import Twist
            self.create_subscription(Twist, Topic.CMD_VEL, self._on_twist, COMMAND_QOS)
        self.create_subscription(Imu, Topic.IMU, self._on_imu, qos_profile_sensor_data)
        self.create_service(Trigger, Service.REMAP_NEXT, self._on_remap_next)
        self.create_service(Trigger, Service.SELF_CORRECT, self._on_self_correct)
        for role, name in Service.TUMBLE.items():
            self.create_service(Trigger, name, lambda req, res, role=role:
                                self._on_tumble(role, res))
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.add_pre_set_parameters_callback(self._pre_set)
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._post_set)
        self.timer = self.create_timer(self.core.period, self._on_timer)
        # a changed command is stepped at once, or this soon after the last step
        self._soon = self.create_timer(self.core.min_gap, self._on_soon, autostart=False)
        self.pub_orientation.publish(String(data=self.core.orientation_message()))
        o = self.core.requested
        self.get_logger().info(
            f'gait at {self.cfg["rate_hz"]:g} Hz, period {self.model.period:g} s, '
            f'orientation {o.index} (top limb {o.top_limb}, front limb {o.front_limb})')

    # --- parameters -------------------------------------------------------------------
    def _pre_set(self, params):
        """Keep the front limb on a top_limb change unless it is the new top limb."""
        given = {p.name for p in params}
        for p in params:
            # a bad value is left to the descriptor's type and range check that follows
            if p.name == 'top_limb' and 'front_limb' not in given and \
                    p.type_ == Parameter.Type.INTEGER and p.value in (1, 2, 3, 4):
                o = self.core.keeping_front(p.value)
                if o.front_limb != self.cfg['front_limb']:
                    params = list(params) + [Parameter('front_limb', value=o.front_limb)]
        return params

    def _validate(self, params):
        """Refuse a combination of values that cannot be used."""
        cfg = dict(self.cfg)
        cfg.update({p.name: p.value for p in params if p.name in cfg})
        problem = GeneratorConfig.from_parameters(cfg).problem()
        return SetParametersResult(successful=not problem, reason=problem)

    def _post_set(self, params):
        """Apply new values; a new top or front limb starts a remap."""
        changed = {p.name: p.value for p in params if p.name in self.cfg}
        self.cfg.update(changed)
        self.core.configure(changed)

    def _request(self, orientation):
        """Ask for ``orientation`` through the parameters; return the result."""
        return self.set_parameters_atomically([
            Parameter('top_limb', value=orientation.top_limb),
            Parameter('front_limb', value=orientation.front_limb)])

    # --- inputs -----------------------------------------------------------------------
    def _now(self):
        return self._clock.now().nanoseconds * 1e-9

    def _on_command(self, msg):
        stamp, t = msg.header.stamp, self._now()
        try:
            offer = self.core.on_command(msg.name, msg.position, t,
                                         stamp_seconds(stamp.sec, stamp.nanosec))
        except MalformedInput as err:
            self.get_logger().warning(f'refused gait/command: {err}', throttle_duration_sec=1.0)
            return
        self._offered(offer, 'joy', t)

    def _on_twist(self, twist, stamp=None):
        seconds = 0.0 if stamp is None else stamp_seconds(stamp.sec, stamp.nanosec)
        t = self._now()
        try:
            offer = self.core.on_twist(twist.linear.x, twist.angular.z, t, seconds)
        except MalformedInput as err:
            self.get_logger().warning(f'refused cmd_vel: {err}', throttle_duration_sec=1.0)
            return
        self._offered(offer, 'cmd_vel', t)

    def _offered(self, offer, source, t):
        """Warn of a refused command; step at once (or soon) on a changed one."""
        if offer is Offer.REFUSED:
            self.get_logger().warning(f'{source} command refused: e-stop held by '
                                      f'{self.core.estop_source}', throttle_duration_sec=1.0)
        elif offer is Offer.STEP_NOW:
            self._react(t)
        elif offer is Offer.STEP_SOON and self._soon.is_canceled():
            self._soon.reset()

    def _on_imu(self, msg):
        a, w = msg.linear_acceleration, msg.angular_velocity
        # covariance[0] = -1: the IMU gives no rates (sensor_msgs/Imu)
        gyro = None if msg.angular_velocity_covariance[0] == -1.0 else (w.x, w.y, w.z)
        try:
            o = self.core.on_imu((a.x, a.y, a.z), self._now(), gyro,
                                 msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec)
        except MalformedInput as err:
            self.get_logger().warning(f'refused imu: {err}', throttle_duration_sec=1.0)
            return
        if o is not None:
            self._request(o)

    def _on_remap_next(self, request, response):
        o = self.core.next_orientation()
        result = self._request(o)
        response.success = result.successful
        response.message = (f'remapping to orientation {o.index} (top limb {o.top_limb}, '
                            f'front limb {o.front_limb})' if result.successful else
                            result.reason)
        return response

    def _on_self_correct(self, request, response):
        response.success, response.message = self.core.self_correct(self._now())
        return response

    def _on_tumble(self, role, response):
        response.success, response.message = self.core.tumble_role(self._now(), role)
        return response

    def _report(self, t):
        """Publish how each ended manoeuvre ended; follow a remap the core made itself."""
        o = self.core.requested
        if (o.top_limb, o.front_limb) != (self.cfg['top_limb'], self.cfg['front_limb']):
            self._request(o)
        sec, nanosec = seconds_stamp(t)
        for what, result, ok in self.core.outcomes:
            (self.get_logger().info if ok else self.get_logger().error)(f'{what}: {result}')
            status = DiagnosticStatus(
                level=DiagnosticStatus.OK if ok else DiagnosticStatus.ERROR,
                name=f'{self.get_name()}: {what}', message=result,
                hardware_id=self.get_fully_qualified_name(),
                values=[KeyValue(key='top_limb', value=str(o.top_limb)),
                        KeyValue(key='front_limb', value=str(o.front_limb))])
            array = DiagnosticArray(status=[status])
            array.header.stamp.sec, array.header.stamp.nanosec = sec, nanosec
            self.diag_pub.publish(array)
        self.core.outcomes.clear()

    # --- output -----------------------------------------------------------------------
    def _on_timer(self):
        self._step(self._now())

    def _on_soon(self):
        self._react(self._now())

    def _react(self, t):
        """Step now and restart the period from here."""
        self._soon.cancel()
        self._step(t)
        self.timer.reset()

    def _step(self, t):
        """
        Step the core into the serialized messages and publish them (nothing converted).

        A clock that has not advanced since the last step steps nothing: on the twin's
        /clock (10 ms a message) a changed command and the timer meet on one clock value,
        and the change is then stepped at the next one.
        """
        if self.core.t_last_step is not None and t <= self.core.t_last_step:
            return
        out = self.core.step(t, self._into)
        self._pressure.publish(self.pub_pressure)
        sec, nanosec = seconds_stamp(t)
        for pub, message in self._stamped:
            message.set_stamp(sec, nanosec)
            message.publish(pub)
        if out.orientation is not None:
            self.pub_orientation.publish(String(data=out.orientation))
        if self.core.outcomes or self.core.requested.top_limb != self.cfg['top_limb'] or \
                self.core.requested.front_limb != self.cfg['front_limb']:
            self._report(t)


def main(args=None):
    """Run the gait generator node."""
    sys.exit(run_node(GaitGeneratorNode, args, __doc__))
