"""
gait_generator: run the gait and publish the 12 muscle pressures, remappable after a topple.

Usage: ros2 run tetrabot_ros gait_generator [--ros-args --params-file config/tetrabot.yaml
       --params-file config/teleop.yaml ...]

Steps the gait (tetrabot_ros.model.gait) at rate_hz on a timer of the node's clock (use_sim_time
works); the gait phase comes from the clock time, so timer jitter does not drift it.

Subscribes (reliable, depth 10 unless noted):
  gait/command  sensor_msgs/JointState  named values mode, rho_left, rho_right,
                                        sigma_x, sigma_y, estop (joystick_mapper);
                                        NaN, inf, rho < 0 or > rho_max: refused
  cmd_vel       geometry_msgs/TwistStamped (cmd_vel_stamped: true) or Twist
  imu           sensor_msgs/Imu         sensor-data QoS; linear_acceleration gives up
Publishes:
  pressure/command  std_msgs/Float64MultiArray  12 pressures [Pa], limb x muscle layout
  limb_states       sensor_msgs/JointState      limbK_theta, limbK_phi [rad], K = 1..4
  gait/state        sensor_msgs/JointState      mode, orientation, rho per role, ...
  orientation       std_msgs/String             JSON, transient local, depth 1
Services:
  remap_next    std_srvs/Trigger  remap to the next of the 12 orientations
  self_correct  std_srvs/Trigger  turn in place until the body limb is up
Parameters: the model's (config/tetrabot.yaml, read-only) and rate_hz, command_timeout,
  top_limb, front_limb, auto_orientation, imu_*, self_correct_*, cmd_vel_* (see README).
"""

import sys

from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import Trigger

from .lifecycle import ConfigError, declare, declare_model_parameters, descriptor, run_node
from .messages import COMMAND_QOS, LATCHED_QOS, pressure_msg
from ..core import teleop
from ..model.gait import Gait, Mode
from ..model.kinematics import orientation_for, ROLES
from ..model.pressure import PA_PER_BAR

#: Named values of ``gait/state`` (defined in the core, tetrabot_ros.core.teleop).
STATE_NAMES = teleop.STATE_NAMES

#: Joint names of ``limb_states``.
LIMB_STATE_NAMES = teleop.LIMB_STATE_NAMES


class GaitGeneratorNode(Node):
    """The gait on a clock timer, its command sources, outputs and the topple remap."""

    def __init__(self):
        """Declare parameters, build the gait and wire topics, services and the timer."""
        super().__init__('gait_generator')
        self.model = declare_model_parameters(self)
        self.cfg = declare(self, {
            'rate_hz': (100.0, descriptor('gait timer rate [Hz]', 1.0, 1000.0, read_only=True)),
            'command_timeout': (0.5, descriptor(
                'a command older than this [s] brings the gait smoothly to stop', 0.01, 60.0)),
            'top_limb': (1, descriptor('physical limb (1..4) on top, playing the body role',
                                       1, 4)),
            'front_limb': (2, descriptor('physical limb (1..4) in front (heading); a '
                                         'top_limb change keeps it unless it is the new top '
                                         'limb', 1, 4)),
            'auto_orientation': (False, descriptor(
                'choose top_limb from the IMU (the limb axis nearest up)')),
            'imu_hysteresis': (0.3, descriptor(
                'another limb must be nearer up by this much (cosine) to become top', 0.0, 1.3)),
            'imu_hold': (0.5, descriptor(
                'and stay so for this long [s] before the remap', 0.0, 10.0)),
            'imu_filter_time': (0.2, descriptor(
                'low-pass time constant of the IMU acceleration [s]', 0.0, 10.0)),
            'imu_timeout': (0.5, descriptor('IMU samples older than this [s] are ignored',
                                            0.01, 60.0)),
            'self_correct_rho': (0.08, descriptor(
                'gait radius of the self-correction turn [m], at most rho_max', 0.0,
                self.model.rho_max)),
            'self_correct_duration': (3.0, descriptor(
                'self-correction turn time without a fresh IMU [s]', 0.0, 120.0)),
            'self_correct_timeout': (15.0, descriptor(
                'self-correction gives up after this long with an IMU [s]', 0.0, 600.0)),
            'self_correct_tolerance': (0.35, descriptor(
                'upright when the body limb is within this angle of up [rad]', 0.01, 1.5)),
            'self_correct_direction': ('right', descriptor(
                'turn (left or right) of a self-correction without IMU')),
            'cmd_vel_stamped': (True, descriptor(
                'cmd_vel is geometry_msgs/TwistStamped (true) or Twist (false)',
                read_only=True)),
            'cmd_vel_max_linear': (0.05, descriptor(
                'cmd_vel linear.x that maps to full forward deflection [m/s]', 1e-4, 10.0)),
            'cmd_vel_max_angular': (0.5, descriptor(
                'cmd_vel angular.z that maps to full turn deflection [rad/s]', 1e-4, 100.0)),
        })
        problem = self._check(self.cfg)
        if problem:
            raise ConfigError(problem)
        self.requested = orientation_for(self.cfg['top_limb'], self.cfg['front_limb'])
        self.gait = Gait(self.model, self.requested)
        self.selector = teleop.CommandSelector(self.cfg['command_timeout'])
        self.tracker = teleop.UpTracker()
        self.correction = teleop.SelfCorrection(0.0, 0.0, 0.0, 0.1)
        self._apply(self.cfg)
        self._published_orientation = None
        self._t_last_step = None
        self._stamps = {}

        self.pub_pressure = self.create_publisher(Float64MultiArray, 'pressure/command',
                                                  COMMAND_QOS)
        self.pub_limbs = self.create_publisher(JointState, 'limb_states', COMMAND_QOS)
        self.pub_state = self.create_publisher(JointState, 'gait/state', COMMAND_QOS)
        self.pub_orientation = self.create_publisher(String, 'orientation', LATCHED_QOS)
        self.create_subscription(JointState, 'gait/command', self._on_command, COMMAND_QOS)
        if self.cfg['cmd_vel_stamped']:
            from geometry_msgs.msg import TwistStamped
            self.create_subscription(TwistStamped, 'cmd_vel',
                                     lambda m: self._on_twist(m.twist, m.header.stamp),
                                     COMMAND_QOS)
        else:
            from geometry_msgs.msg import Twist
            self.create_subscription(Twist, 'cmd_vel', self._on_twist, COMMAND_QOS)
        self.create_subscription(Imu, 'imu', self._on_imu, qos_profile_sensor_data)
        self.create_service(Trigger, 'remap_next', self._on_remap_next)
        self.create_service(Trigger, 'self_correct', self._on_self_correct)
        self.add_pre_set_parameters_callback(self._pre_set)
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._post_set)
        self._period = 1.0 / self.cfg['rate_hz']
        self.timer = self.create_timer(self._period, self._on_timer)
        # a changed command is stepped at once, or this soon after the last step
        self._min_gap = 0.1 * self._period
        self._soon = self.create_timer(self._min_gap, self._on_soon, autostart=False)
        self._publish_orientation()
        self.get_logger().info(
            f'gait at {self.cfg["rate_hz"]:g} Hz, period {self.model.period:g} s, '
            f'orientation {self.gait.orientation.index} (top limb {self.requested.top_limb}, '
            f'front limb {self.requested.front_limb})')

    # --- parameters -------------------------------------------------------------------
    @staticmethod
    def _check(cfg):
        """Return what is wrong with the runtime configuration ``cfg``, or ''."""
        if cfg['top_limb'] == cfg['front_limb']:
            return f'front_limb must differ from top_limb (both {cfg["top_limb"]})'
        if cfg['self_correct_direction'] not in ('left', 'right'):
            return ('self_correct_direction must be left or right, got '
                    f'{cfg["self_correct_direction"]!r}')
        return ''

    def _pre_set(self, params):
        """Keep the front limb on a top_limb change unless it is the new top limb."""
        given = {p.name for p in params}
        for p in params:
            # a bad value is left to the descriptor's type and range check that follows
            if p.name == 'top_limb' and 'front_limb' not in given and \
                    p.type_ == Parameter.Type.INTEGER and p.value in (1, 2, 3, 4):
                o = teleop.orientation_keeping_front(p.value, self.cfg['front_limb'])
                if o.front_limb != self.cfg['front_limb']:
                    params = list(params) + [Parameter('front_limb', value=o.front_limb)]
        return params

    def _validate(self, params):
        """Refuse a combination of values that cannot be used."""
        cfg = dict(self.cfg)
        cfg.update({p.name: p.value for p in params if p.name in cfg})
        problem = self._check(cfg)
        return SetParametersResult(successful=not problem, reason=problem)

    def _post_set(self, params):
        """Apply new values; a new top or front limb starts a remap."""
        changed = {p.name: p.value for p in params if p.name in self.cfg}
        self.cfg.update(changed)
        self._apply(changed)
        if 'top_limb' in changed or 'front_limb' in changed:
            o = orientation_for(self.cfg['top_limb'], self.cfg['front_limb'])
            if o.index != self.requested.index:
                self.requested = o
                self.gait.set_orientation(o)
                self.get_logger().info(f'remap to orientation {o.index} (top limb '
                                       f'{o.top_limb}, front limb {o.front_limb})')

    def _apply(self, changed):
        """Copy runtime values into the core objects."""
        cfg = self.cfg
        self.selector.command_timeout = cfg['command_timeout']
        self.tracker.hysteresis = cfg['imu_hysteresis']
        self.tracker.hold = cfg['imu_hold']
        self.tracker.filter_time = cfg['imu_filter_time']
        c = self.correction
        c.rho = cfg['self_correct_rho']
        c.duration = cfg['self_correct_duration']
        c.timeout = cfg['self_correct_timeout']
        c.tolerance = cfg['self_correct_tolerance']
        c.default_turn = Mode.TURN_LEFT if cfg['self_correct_direction'] == 'left' else \
            Mode.TURN_RIGHT

    def _request(self, orientation):
        """Ask for ``orientation`` through the parameters; return the result."""
        return self.set_parameters_atomically([
            Parameter('top_limb', value=orientation.top_limb),
            Parameter('front_limb', value=orientation.front_limb)])

    # --- inputs -----------------------------------------------------------------------
    def _now(self):
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_command(self, msg):
        try:
            command = teleop.TeleopCommand.from_values(msg.name, msg.position,
                                                       self.model.rho_max)
        except teleop.MalformedInput as err:
            self.get_logger().warning(f'refused gait/command: {err}', throttle_duration_sec=1.0)
            return
        self._offer(command, 'joy', msg.header.stamp)

    def _on_twist(self, twist, stamp=None):
        cfg = self.cfg
        try:
            sx, sy = teleop.sigma_from_twist(twist.linear.x, twist.angular.z,
                                             cfg['cmd_vel_max_linear'],
                                             cfg['cmd_vel_max_angular'], self.model.sigma_max)
        except teleop.MalformedInput as err:
            self.get_logger().warning(f'refused cmd_vel: {err}', throttle_duration_sec=1.0)
            return
        self._offer(teleop.command_from_sigmas(sx, sy, self.model), 'cmd_vel', stamp)

    def _offer(self, command, source, stamp):
        t = self._now()
        previous = self.selector.fresh(t)
        correcting = self.correction.active
        if not self.selector.offer(command, source, t):
            self.get_logger().warning(f'{source} command refused: e-stop held by '
                                      f'{self.selector.estop_source}',
                                      throttle_duration_sec=1.0)
            return
        if correcting and not self.correction.active:
            self.get_logger().info(f'self-correction ended: {self.correction.result}')
        self._stamps[source] = 0.0 if stamp is None else stamp.sec + stamp.nanosec * 1e-9
        # react to a changed command at once (latency), at most 10 steps a period
        if previous is None or previous[0].gait != command.gait:
            if self._t_last_step is None or t - self._t_last_step >= self._min_gap:
                self._react(t)
            elif self._soon.is_canceled():
                self._soon.reset()

    def _on_imu(self, msg):
        a = msg.linear_acceleration
        t = self._now()
        try:
            self.tracker.update((a.x, a.y, a.z), t)
        except teleop.MalformedInput as err:
            self.get_logger().warning(f'refused imu: {err}', throttle_duration_sec=1.0)
            return
        if self.cfg['auto_orientation'] and not self.correction.active:
            top = self.tracker.switch_to(self.requested.top_limb, t)
            if top is not None:
                o = teleop.orientation_keeping_front(top, self.requested.front_limb)
                self.get_logger().info(f'IMU: limb {top} is up')
                self._request(o)

    def _on_remap_next(self, request, response):
        o = teleop.next_orientation(self.requested)
        result = self._request(o)
        response.success = result.successful
        response.message = (f'remapping to orientation {o.index} (top limb {o.top_limb}, '
                            f'front limb {o.front_limb})' if result.successful else
                            result.reason)
        return response

    def _on_self_correct(self, request, response):
        t = self._now()
        up = self._up_gait(t)
        started, message = self.correction.start(t, up)
        if started:
            self.selector.correction = self.correction
        response.success = started or message == 'already upright'
        response.message = message
        self.get_logger().info(message)
        return response

    # --- output -----------------------------------------------------------------------
    def _up_gait(self, t):
        up = self.tracker.fresh_up(t, self.cfg['imu_timeout'])
        return teleop.up_in_gait_frame(self.gait.orientation, up)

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
        was_correcting = self.correction.active
        command, source = self.selector.select(t, self._up_gait(t))
        if was_correcting and not self.correction.active:
            self.get_logger().info(f'self-correction ended: {self.correction.result}')
        out = self.gait.step(t, command.gait)
        self._t_last_step = t
        stamp = rclpy.time.Time(nanoseconds=int(round(t * 1e9))).to_msg()
        self.pub_pressure.publish(pressure_msg(out.pressures * PA_PER_BAR))
        limbs = JointState(name=list(LIMB_STATE_NAMES), position=teleop.limb_positions(out))
        limbs.header.stamp = stamp
        self.pub_limbs.publish(limbs)
        state = JointState(name=list(STATE_NAMES), position=teleop.state_values(
            out, self.gait, self.requested, self.correction.active,
            self.selector.estop_source is not None, self._stamps.get(source, 0.0)))
        state.header.stamp = stamp
        self.pub_state.publish(state)
        if self.gait.orientation is not self._published_orientation:
            self._publish_orientation()

    def _publish_orientation(self):
        o = self.gait.orientation
        self.pub_orientation.publish(String(data=teleop.orientation_json(o)))
        if self._published_orientation is not None:
            self.get_logger().info(f'orientation {o.index} active: limbs by role '
                                   f'{dict(zip(ROLES, o.limb_of_role))}')
        self._published_orientation = o


def main(args=None):
    """Run the gait generator node."""
    sys.exit(run_node(GaitGeneratorNode, args, __doc__))
