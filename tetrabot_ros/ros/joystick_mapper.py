"""
joystick_mapper: sensor_msgs/Joy to the gait command, with deadman, e-stop and remap buttons.

Usage: ros2 run tetrabot_ros joystick_mapper [--ros-args --params-file config/tetrabot.yaml
       --params-file config/teleop.yaml -r joy:=...]

Maps the stick to sigma (axis indices and signs) and sigma to rho with the model's
joystick map (eqs 13-15, deadzone and rho_max from config/tetrabot.yaml).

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
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from .lifecycle import ConfigError, declare, declare_model_parameters, descriptor, run_node
from .messages import COMMAND_QOS
from ..core import teleop

#: Parameters that make up the JoyMap.
JOYMAP_FIELDS = ('axis_sigma_x', 'axis_sigma_y', 'sign_sigma_x', 'sign_sigma_y',
                 'require_enable_button', 'enable_button', 'estop_button',
                 'remap_next_button', 'self_correct_button', 'top_limb_buttons')


class JoystickMapperNode(Node):
    """Joy in, gait commands and remap requests out."""

    def __init__(self):
        """Declare parameters and wire the topics and service clients."""
        super().__init__('joystick_mapper')
        self.model = declare_model_parameters(self)
        button = 'button index, -1 for none'
        self.cfg = declare(self, {
            'axis_sigma_x': (0, descriptor('Joy axis for sigma_x (turn)', 0, 63)),
            'axis_sigma_y': (1, descriptor('Joy axis for sigma_y (forward/backward)', 0, 63)),
            'sign_sigma_x': (-1.0, descriptor(
                'sign of the x axis: Joy gives +1 for left, sigma_x is negative left',
                -1.0, 1.0, step=2.0)),
            'sign_sigma_y': (1.0, descriptor('sign of the y axis (+1: stick up is forward)',
                                             -1.0, 1.0, step=2.0)),
            'require_enable_button': (True, descriptor(
                'move only while the enable (deadman) button is held')),
            'enable_button': (0, descriptor(f'enable (deadman) {button}', -1, 63)),
            'estop_button': (-1, descriptor(
                f'e-stop {button}: stop, latched until released with the stick centred',
                -1, 63)),
            'remap_next_button': (-1, descriptor(f'"remap: next orientation" {button}',
                                                 -1, 63)),
            'self_correct_button': (-1, descriptor(f'self-correction {button}', -1, 63)),
            'top_limb_buttons': ([-1, -1, -1, -1], descriptor(
                '"remap: this limb is on top": one button per limb 1..4, -1 for none')),
            'joy_timeout': (0.5, descriptor('no Joy for this long [s] commands stop once',
                                            0.01, 60.0)),
            'generator_node': ('gait_generator', descriptor(
                'name of the gait generator node whose top_limb the buttons set',
                read_only=True)),
        })
        try:
            joymap = self._joymap(self.cfg)
        except ValueError as err:
            raise ConfigError(str(err)) from err
        self.mapper = teleop.JoyMapper(joymap, self.model, self.cfg['joy_timeout'])
        self.pub = self.create_publisher(JointState, 'gait/command', COMMAND_QOS)
        self.estop_pub = self.create_publisher(Bool, 'estop', COMMAND_QOS)
        self.create_subscription(Joy, 'joy', self._on_joy, COMMAND_QOS)
        self._remote = {
            'remap_next': self.create_client(Trigger, 'remap_next'),
            'self_correct': self.create_client(Trigger, 'self_correct'),
            'top_limb': self.create_client(
                SetParameters, self.cfg['generator_node'] + '/set_parameters'),
        }
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._post_set)
        self.create_timer(0.05, self._on_timer)
        self.get_logger().info(f'mapping {joymap}')

    @staticmethod
    def _joymap(cfg):
        return teleop.JoyMap(**{k: cfg[k] for k in JOYMAP_FIELDS})

    def _validate(self, params):
        cfg = dict(self.cfg)
        cfg.update({p.name: p.value for p in params if p.name in cfg})
        try:
            self._joymap(cfg)
        except (ValueError, TypeError) as err:
            return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def _post_set(self, params):
        self.cfg.update({p.name: p.value for p in params if p.name in self.cfg})
        self.mapper.joymap = self._joymap(self.cfg)
        self.mapper.joy_timeout = self.cfg['joy_timeout']

    def _now(self):
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_joy(self, msg):
        try:
            result = self.mapper.on_joy(msg.axes, msg.buttons, self._now())
        except teleop.MalformedInput as err:
            self.get_logger().warning(f'refused Joy: {err}', throttle_duration_sec=1.0)
            return
        stamp = msg.header.stamp
        if stamp.sec == 0 and stamp.nanosec == 0:
            stamp = self.get_clock().now().to_msg()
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
        msg = JointState(name=list(teleop.COMMAND_NAMES), position=command.values())
        msg.header.stamp = stamp
        self.pub.publish(msg)

    def _act(self, action):
        if action == 'estop':
            self.estop_pub.publish(Bool(data=True))
            self.get_logger().warning('e-stop: commanding stop until released with the '
                                      'stick centred (the driver holds safe pressure until '
                                      'its ~/reset)')
            return
        if isinstance(action, tuple):
            name, limb = action
            request = SetParameters.Request(parameters=[
                Parameter('top_limb', Parameter.Type.INTEGER, limb).to_parameter_msg()])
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
        try:
            response = future.result()
        except Exception as err:  # the call itself failed (generator gone)
            self.get_logger().warning(f'{what}: {err}')
            return
        if isinstance(response, SetParameters.Response):
            ok = all(r.successful for r in response.results)
            message = '; '.join(r.reason for r in response.results if r.reason)
        else:
            ok, message = response.success, response.message
        log = self.get_logger().info if ok else self.get_logger().warning
        log(f'{what}: {message or ("done" if ok else "refused")}')


def main(args=None):
    """Run the joystick mapper node."""
    sys.exit(run_node(JoystickMapperNode, args, __doc__))
