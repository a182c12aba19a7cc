"""
operator_console: the operator's console in a browser -- camera, depth, gait, pressures, drive.

Usage: ros2 run tetrabot_ros operator_console [--ros-args --params-file config/tetrabot.yaml
       --params-file config/console.yaml -p host:=0.0.0.0 -p token:=SECRET ...]

Serves one page (README, "Operator console") from an aiohttp server in a thread beside
the executor; prints its URL (with the token) at start. Binding anything but loopback
without a token is refused ([FATAL], exit 2).

Subscribes:  CAMERA (camera_topic), DEPTH (depth_topic)  sensor_msgs/Image, sensor-data QoS
             gait/state, pressure/command, pressure/measured, orientation (latched),
             obstacle_range, /diagnostics
Publishes:   joy    sensor_msgs/Joy  the driving page's stick and deadman, laid out for
                                     the joystick mapper's axis and enable-button indices
                                     (read from its parameters), as the page sends it (20 Hz)
             estop  std_msgs/Bool    true on the page's E-STOP (from any page)
Calls:       <driver_node>/estop and /reset, remap_next, self_correct (std_srvs/Trigger),
             <generator_node>/set_parameters (top_limb), <mapper_node>/get_parameters.
Parameters:  host, port, token, jpeg_quality, max_fps, camera_topic, depth_topic,
             input_rate, mapper_node, generator_node, driver_node (see README).
"""

import math
import struct
import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.node import Node
from rclpy.parameter import parameter_value_to_python
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image, JointState, Joy, Range
from std_msgs.msg import Bool, Float64MultiArray, String
from std_srvs.srv import Trigger

from .lifecycle import run_node
from .messages import COMMAND_QOS, LATCHED_QOS, pressures_from_msg
from .parameters import (ConfigError, declare_model_parameters, declare_parameters,
                         OPERATOR_CONSOLE)
from .services import call_outcome, top_limb_request
from ..core import console
from ..vision.frames import image_array

#: Mapper parameters the Joy layout follows.
MAPPER_KEYS = ('axis_sigma_x', 'axis_sigma_y', 'require_enable_button', 'enable_button',
               'estop_button', 'remap_next_button', 'self_correct_button', 'top_limb_buttons')
#: /diagnostics older than this [s] shows STALE.
DIAGNOSTICS_STALE = 3.0


class OperatorConsoleNode(Node):
    """The console's topics and services, and the web server that shows them."""

    def __init__(self):
        """Declare parameters, wire topics and services, start the web server."""
        super().__init__('operator_console')
        self.model = declare_model_parameters(self)
        self.cfg = declare_parameters(self, OPERATOR_CONSOLE)
        host, token = self.cfg['host'], self.cfg['token']
        if console.needs_token(host) and not token:
            raise ConfigError(f'host {host} is not loopback: set a token (-p token:=...) so '
                              'only operators with the URL can drive')
        self._lock = threading.Lock()
        self.lock = console.DriveLock()
        self.latest = {}
        self.refused = {}
        self.joymap = None
        self.held = False
        self.notice = ''
        self._frame_due = {}

        self.joy_pub = self.create_publisher(Joy, 'joy', COMMAND_QOS)
        self.estop_pub = self.create_publisher(Bool, 'estop', COMMAND_QOS)
        for kind, topic in (('camera', self.cfg['camera_topic']),
                            ('depth', self.cfg['depth_topic'])):
            self.create_subscription(Image, topic, self._image_callback(kind),
                                     qos_profile_sensor_data)
        self.create_subscription(JointState, 'gait/state', self._on_gait, COMMAND_QOS)
        self.create_subscription(String, 'orientation', self._on_orientation, LATCHED_QOS)
        for key in ('command', 'measured'):
            self.create_subscription(Float64MultiArray, f'pressure/{key}',
                                     self._pressure_callback(key), COMMAND_QOS)
        self.create_subscription(Range, 'obstacle_range', self._on_range,
                                 qos_profile_sensor_data)
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics,
                                 COMMAND_QOS)
        driver, generator = self.cfg['driver_node'], self.cfg['generator_node']
        self.remote = {
            'estop': self.create_client(Trigger, f'{driver}/estop'),
            'reset': self.create_client(Trigger, f'{driver}/reset'),
            'remap_next': self.create_client(Trigger, 'remap_next'),
            'self_correct': self.create_client(Trigger, 'self_correct'),
            'top_limb': self.create_client(SetParameters, f'{generator}/set_parameters'),
            'mapper': self.create_client(GetParameters,
                                         f'{self.cfg["mapper_node"]}/get_parameters'),
        }
        self.create_timer(1.0, self._ask_mapper)

        from .console_server import ConsoleServer
        self.server = ConsoleServer(host, self.cfg['port'], token, self,
                                    self.cfg['input_rate'])
        try:
            port = self.server.start()
        except OSError as err:
            raise ConfigError(f'cannot serve on {host}:{self.cfg["port"]}: {err}') from None
        shown = f'[{host}]' if ':' in host else host
        url = f'http://{shown}:{port}/' + (f'?token={token}' if token else '')
        self.get_logger().info(f'operator console at {url}')

    def on_shutdown(self):
        """Release the stick and stop the web server."""
        with self._lock:
            self._release()
        self.server.stop()

    # --- the joystick mapper's layout ---------------------------------------------------
    def _ask_mapper(self):
        client = self.remote['mapper']
        if self.joymap is not None or not client.service_is_ready():
            return
        future = client.call_async(GetParameters.Request(names=list(MAPPER_KEYS)))
        future.add_done_callback(self._on_mapper)

    def _on_mapper(self, future):
        try:
            values = [parameter_value_to_python(v) for v in future.result().values]
        except Exception as err:  # the mapper went away or answered nonsense
            self.get_logger().warning(f'joystick mapper parameters: {err}')
            return
        cfg = dict(zip(MAPPER_KEYS, values))
        enable = cfg['enable_button'] if cfg['require_enable_button'] else -1
        # the mapper refuses a Joy without every button it assigns (all up but the deadman)
        count = max(cfg['enable_button'], cfg['estop_button'], cfg['remap_next_button'],
                    cfg['self_correct_button'], *cfg['top_limb_buttons']) + 1
        self.joymap = (cfg['axis_sigma_x'], cfg['axis_sigma_y'], enable, count)
        self.get_logger().info(f'Joy layout of {self.cfg["mapper_node"]}: axes '
                               f'{self.joymap[:2]}, enable button {enable} of {count}')

    # --- the server's callbacks (server thread) -----------------------------------------
    def join(self, page):
        """Register a new page; the first one drives."""
        with self._lock:
            drives = self.lock.join(page)
        self.get_logger().info(f'page {page} connected ({"drives" if drives else "views"})')

    def leave(self, page):
        """Forget a page; the driver leaving releases the stick."""
        with self._lock:
            if self.lock.leave(page):
                self._release()
                self.get_logger().info(f'page {page} (driving) disconnected: stick released')
            self.refused.pop(page, None)

    def refused_input(self, page, err, counts):
        """Count and warn about a refused page message."""
        self.refused[page] = counts
        self.get_logger().warning(f'page {page}: message dropped ({err}); refused so far '
                                  f'{counts}', throttle_duration_sec=1.0)

    def message(self, page, msg):
        """Act on one validated page message."""
        with self._lock:
            if isinstance(msg, console.Stick):
                if self.lock.drives(page):
                    self._stick(msg)
                return
            name = msg.name
            if name == 'estop':
                self._estop(page)
            elif name == 'take_control':
                if self.lock.take(page) is not None:
                    self._release()
                self.notice = f'page {page} took control'
                self.get_logger().info(self.notice)
            elif not self.lock.drives(page):
                self.notice = f'{name}: only the driving page may do that (take control)'
            elif name.startswith('top_limb_'):
                limb = int(name[-1])
                self._call('top_limb', f'top limb {limb}', top_limb_request(limb))
            else:
                self._call(name, name.replace('_', ' '), Trigger.Request())

    def state(self, page):
        """Return the state JSON text for ``page``."""
        now = time.monotonic()
        latest = dict(self.latest)
        diagnostics = latest.get('diagnostics')
        if diagnostics is None or now - diagnostics[1] > DIAGNOSTICS_STALE:
            diagnostics = (3, self.cfg['driver_node'],
                           f'no /diagnostics from {self.cfg["driver_node"]} for '
                           f'{DIAGNOSTICS_STALE:g} s' if diagnostics else 'no /diagnostics yet')
        else:
            diagnostics = diagnostics[0]
        obstacle = latest.get('range')
        return console.state_message(
            gait=latest.get('gait'), orientation=latest.get('orientation'),
            commanded=latest.get('command'), measured=latest.get('measured'),
            limits_bar=(self.model.pressure_min_bar, self.model.pressure_max_bar),
            diagnostics=diagnostics,
            obstacle=None if obstacle is None else (obstacle[0], now - obstacle[1]),
            driving=self.lock.drives(page), clients=len(self.server.pages),
            refused=self.refused.get(page), notice=self.notice,
            joy_ready=self.joymap is not None)

    # --- actions (under self._lock) ---------------------------------------------------
    def _stick(self, stick):
        if self.joymap is None:
            self.notice = f'{self.cfg["mapper_node"]} not found: the stick does nothing yet'
            return
        if not stick.deadman and not self.held:
            return
        self.held = stick.deadman
        axes, buttons = console.joy_arrays(stick, *self.joymap)
        msg = Joy(axes=axes, buttons=buttons)
        msg.header.stamp = self.get_clock().now().to_msg()
        self.joy_pub.publish(msg)

    def _release(self):
        if self.held:
            self._stick(console.Stick())

    def _estop(self, page):
        self._release()
        self.estop_pub.publish(Bool(data=True))
        self.notice = f'E-STOP from page {page}'
        self.get_logger().error(f'{self.notice}: estop published, calling '
                                f'{self.remote["estop"].srv_name}')
        self._call('estop', 'e-stop', Trigger.Request())

    def _call(self, name, what, request):
        client = self.remote[name]
        if not client.service_is_ready():
            self.notice = f'{what}: service {client.srv_name} is not available'
            self.get_logger().warning(self.notice)
            return
        client.call_async(request).add_done_callback(lambda f: self._done(what, f))

    def _done(self, what, future):
        ok, text = call_outcome(future)
        self.notice = f'{what}: {text}'
        (self.get_logger().info if ok else self.get_logger().warning)(self.notice)

    # --- subscriptions ----------------------------------------------------------------
    def _on_gait(self, msg):
        self.latest['gait'] = dict(zip(msg.name, msg.position))

    def _on_orientation(self, msg):
        import json
        try:
            self.latest['orientation'] = json.loads(msg.data)
        except ValueError:
            self.get_logger().warning('orientation is not JSON', throttle_duration_sec=5.0)

    def _pressure_callback(self, key):
        def on_pressure(msg):
            try:
                self.latest[key] = pressures_from_msg(msg)
            except ValueError as err:
                self.get_logger().warning(f'pressure/{key}: {err}', throttle_duration_sec=5.0)
        return on_pressure

    def _on_range(self, msg):
        self.latest['range'] = (msg.range, time.monotonic())

    def _on_diagnostics(self, msg):
        prefix = self.cfg['driver_node'] + ':'
        for status in msg.status:
            if status.name.startswith(prefix):
                level = status.level[0] if isinstance(status.level, bytes) else status.level
                self.latest['diagnostics'] = ((level, status.name, status.message),
                                              time.monotonic())

    def _image_callback(self, kind):
        def on_image(msg):
            if not self.server.pages:
                return   # no work while nobody views
            # at most max_fps: a frame is due every period, a quarter period early is on
            # time, so a camera at max_fps with jitter loses no frame
            now = time.monotonic()
            period = 1.0 / self.get_parameter('max_fps').value
            due = self._frame_due.get(kind, -math.inf)
            if now < due - period / 4:
                return
            self._frame_due[kind] = max(due + period, now + 0.75 * period)
            stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            try:
                frame = jpeg_frame(kind, stamp, msg, self.get_parameter('jpeg_quality').value)
            except ValueError as err:
                self.get_logger().warning(f'{kind} image dropped: {err}',
                                          throttle_duration_sec=5.0)
                return
            self.server.publish_frame(kind, frame)
        return on_image


#: First byte of a binary frame: which stream it belongs to.
FRAME_KINDS = {'camera': 0, 'depth': 1}


def jpeg_frame(kind, stamp, msg, quality):
    """
    Return one binary frame of sensor_msgs/Image ``msg`` for the page: kind, stamp, JPEG.

    Byte 0 is FRAME_KINDS[kind], bytes 1-8 ``stamp`` (the image's header stamp [s]) as
    a little-endian float64, with which the page measures publish-to-paint latency;
    then the JPEG. Raise ValueError for an encoding other than bgr8, rgb8 or mono8.
    """
    import cv2

    image = image_array(msg.height, msg.width, msg.encoding, msg.step, bytes(msg.data))
    if msg.encoding == 'rgb8':
        image = cv2.cvtColor(image, cv2.COLOR_RGB2BGR)
    elif msg.encoding not in ('bgr8', 'mono8'):
        raise ValueError(f'encoding {msg.encoding!r} is not bgr8, rgb8 or mono8')
    ok, jpeg = cv2.imencode('.jpg', image, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise ValueError('JPEG encoding failed')
    return bytes([FRAME_KINDS[kind]]) + struct.pack('<d', stamp) + jpeg.tobytes()


def main(args=None):
    """Run the operator console node."""
    sys.exit(run_node(OperatorConsoleNode, args, __doc__))
