"""
daq_joystick: the teleoperation joystick's trimpots and switch as sensor_msgs/Joy.

Publishes joy (sensor_msgs/Joy, like the standard joy node): axes [x, y] in
[-1, 1] from the trimpot voltages ((v - centre_v) / span_v, 3 V centre), buttons
[switch]. source: nidaqmx reads the card (PCI-6221 Dev1/ai0:1 and a digital
line); mock plays mock.pattern or mock.file (CSV t,vx,vy,switch).
Parameters: config/daq_joystick.yaml.

usage: daq_joystick [--ros-args --params-file config/daq_joystick.yaml -p source:=mock]
"""

import sys
import time

from rclpy.node import Node
from sensor_msgs.msg import Joy

from . import ConfigError, declare_params, run_node
from ..hardware import BackendError, BackendUnavailable
from ..hardware.joystick import AxisCalibration, create_source, SOURCES

PARAMS = {
    'source': ('mock', 'sample source: nidaqmx or mock'),
    'rate_hz': (50.0, 'publication rate, Hz', (0.1, 1000.0)),
    'frame_id': ('joystick', 'header frame_id of the Joy messages'),
}
for _axis in ('x', 'y'):
    PARAMS.update({
        f'{_axis}.centre_v': (3.0, f'{_axis} trimpot voltage at the centre, V', (-10.0, 10.0)),
        f'{_axis}.span_v': (2.0, f'{_axis}: volts from the centre to full deflection',
                            (0.001, 20.0)),
        f'{_axis}.invert': (False, f'negate the {_axis} axis'),
    })


class DaqJoystickNode(Node):
    """Samples the joystick source at rate_hz and publishes Joy."""

    def __init__(self):
        super().__init__('daq_joystick')
        p = declare_params(self, PARAMS)
        kind = p['source']
        if kind not in SOURCES:
            raise ConfigError(f'daq_joystick: source must be one of {", ".join(SOURCES)}')
        try:
            options = declare_params(self, {
                f'{kind}.{key}': (opt.default, opt.description)
                for key, opt in SOURCES[kind].options.items()})
            self.calibration = [
                AxisCalibration(p[f'{a}.centre_v'], p[f'{a}.span_v'], p[f'{a}.invert'])
                for a in ('x', 'y')]
            self.source = create_source(
                kind, **{key.split('.', 1)[1]: value for key, value in options.items()})
        except (ValueError, BackendUnavailable) as err:
            raise ConfigError(f'daq_joystick: {err}') from None
        self.frame_id = p['frame_id']
        self.read_errors = 0
        self.t0 = time.monotonic()
        self.pub = self.create_publisher(Joy, 'joy', 10)
        self.create_timer(1.0 / p['rate_hz'], self._on_tick)
        self.get_logger().info(f'joystick source {kind}, {p["rate_hz"]} Hz on joy')

    def _on_tick(self):
        try:
            sample = self.source.sample(time.monotonic() - self.t0)
        except BackendError as err:
            self.read_errors += 1
            self.get_logger().warning(f'{err}', throttle_duration_sec=1.0)
            return
        msg = Joy()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = self.frame_id
        msg.axes = [self.calibration[0].axis(sample.vx), self.calibration[1].axis(sample.vy)]
        msg.buttons = [int(sample.pressed)]
        self.pub.publish(msg)

    def on_shutdown(self):
        """Release the card (called by run_node)."""
        close = getattr(self.source, 'close', None)
        if close is not None:
            close()


def main(args=None):
    """Run the daq_joystick node."""
    sys.exit(run_node(lambda: DaqJoystickNode(), args, __doc__))


if __name__ == '__main__':
    main()
