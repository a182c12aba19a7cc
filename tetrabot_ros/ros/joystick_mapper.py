"""
joystick_mapper: sensor_msgs/Joy to the gait command, with deadman, e-stop and remap buttons.

Usage: ros2 run tetrabot_ros joystick_mapper [--ros-args --params-file config/tetrabot.yaml
       --params-file config/teleop.yaml -r joy:=...]

A thin driver of the mapper core (tetrabot_ros.core.mapper.JoyMapper), which maps the
stick to sigma (axis indices and signs) and sigma to rho with the model's joystick map
(eqs 13-15, deadzone and rho_max from config/tetrabot.yaml).

Subscribes:  joy           sensor_msgs/Joy         reliable, depth 10
Publishes:   gait/command  sensor_msgs/JointState  reliable, depth 10; named values
             mode (index into stop, forward, backward, turn_left, turn_right),
             rho_left, rho_right [m], sigma_x, sigma_y [m], estop (0 or 1)
             estop         std_msgs/Bool           true when the e-stop button is pressed
                                                   (pressure_driver latches safe pressure)
Calls:       remap_next, self_correct (std_srvs/Trigger) and
             <generator_node>/set_parameters (top_limb) on the gait generator.
Parameters:  axis_sigma_x, axis_sigma_y, sign_sigma_x, sign_sigma_y,
             require_enable_button, enable_button, estop_button, remap_next_button,
             self_correct_button, top_limb_buttons, joy_timeout, generator_node (see README).
A joystick silent for joy_timeout, or a released enable button, commands stop once;
malformed Joy (too few axes or buttons, NaN) is refused with a throttled warning.
"""

import sys

from rcl_interfaces.msg import SetParametersResult
from rcl_interfaces.srv import SetParameters
from rclpy.node import Node
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from .lifecycle import ConfigError, run_node
from .messages import COMMAND_QOS, Preallocated
from .parameters import declare_model_parameters, declare_parameters, JOYSTICK_MAPPER
from .services import call_outcome, top_limb_request
from ..core.commands import MalformedInput
from ..core.mapper import JoyMap, JoyMapper, STALE_CHECK_PERIOD
from ..interfaces import COMMAND_NAMES, Service, Topic


class JoystickMapperNode(Node):
    """Joy in, gait commands and remap requests out."""

    def __init__(self):
        """Declare parameters and wire the topics and service clients."""
        super().__init__('joystick_mapper')
        self.model = declare_model_parameters(self)
        self.cfg = declare_parameters(self, JOYSTICK_MAPPER)
        try:
            self.mapper = JoyMapper.from_parameters(self.cfg, self.model)
        except ValueError as err:
            raise ConfigError(str(err)) from err
        self.pub = self.create_publisher(JointState, Topic.GAIT_COMMAND, COMMAND_QOS)
        self._command = Preallocated(JointState(name=list(COMMAND_NAMES)), 'position',
                                     len(COMMAND_NAMES))   # refilled for each command
        self.estop_pub = self.create_publisher(Bool, Topic.ESTOP, COMMAND_QOS)
        self.create_subscription(Joy, Topic.JOY, self._on_joy, COMMAND_QOS)
        self._remote = {
            'remap_next': self.create_client(Trigger, Service.REMAP_NEXT),
            'self_correct': self.create_client(Trigger, Service.SELF_CORRECT),
            'top_limb': self.create_client(
                SetParameters, self.cfg['generator_node'] + '/set_parameters'),
        }
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._post_set)
        self.create_timer(STALE_CHECK_PERIOD, self._on_timer)
        self._clock = self.get_clock()
        self.get_logger().info(f'mapping {self.mapper.joymap}')

    def _validate(self, params):
        cfg = dict(self.cfg)
        cfg.update({p.name: p.value for p in params if p.name in cfg})
        try:
            JoyMap.from_parameters(cfg)
        except (ValueError, TypeError) as err:
            return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def _post_set(self, params):
        changed = {p.name: p.value for p in params if p.name in self.cfg}
        self.cfg.update(changed)
        self.mapper.reconfigure(changed)

    def _now(self):
        return self._clock.now().nanoseconds * 1e-9

    def _on_joy(self, msg):
        try:
            result = self.mapper.on_joy(msg.axes, msg.buttons, self._now())
        except MalformedInput as err:
            self.get_logger().warning(f'refused Joy: {err}', throttle_duration_sec=1.0)
            return
        stamp = msg.header.stamp
        if stamp.sec == 0 and stamp.nanosec == 0:
            stamp = self._clock.now().to_msg()
        if result.command is not None:
            self._publish(result.command, stamp)
        for action in result.actions:
            self._act(action)

    def _on_timer(self):
        command = self.mapper.check_stale(self._now())
        if command is not None:
            self.get_logger().warning(
                f'no Joy for {self.mapper.joy_timeout:g} s: commanding stop')
            self._publish(command, self.get_clock().now().to_msg())

    def _publish(self, command, stamp):
        self._command.values[:] = command.values()
        self._command.set_stamp(stamp.sec, stamp.nanosec)
        self._command.publish(self.pub)

    def _act(self, action):
        if action == 'estop':
            self.estop_pub.publish(Bool(data=True))
            self.get_logger().warning('e-stop: commanding stop until released with the '
                                      'stick centred (the driver holds safe pressure until '
                                      'its ~/reset)')
            return
        if isinstance(action, tuple):
            name, limb = action
            request = top_limb_request(limb)
            what = f'top limb {limb}'
        else:
            name, request, what = action, Trigger.Request(), action.replace('_', ' ')
        client = self._remote[name]
        if not client.service_is_ready():
            self.get_logger().warning(f'{what}: service {client.srv_name} is not available')
            return
        self.get_logger().info(f'button: {what}')
        client.call_async(request).add_done_callback(
            lambda future: self._done(what, future))

    def _done(self, what, future):
        ok, text = call_outcome(future)
        (self.get_logger().info if ok else self.get_logger().warning)(f'{what}: {text}')


def main(args=None):
    """Run the joystick mapper node."""
    sys.exit(run_node(JoystickMapperNode, args, __doc__))
