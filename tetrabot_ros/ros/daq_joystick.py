"""
daq_joystick: the teleoperation joystick's trimpots and switch as sensor_msgs/Joy.

Publishes joy (sensor_msgs/Joy, like the standard joy node): axes [x, y] in
[-1, 1] from the trimpot voltages ((v - centre_v) / span_v, 3 V centre), buttons
[switch]. A sample with a voltage that is not finite or lies more than margin_v
beyond centre_v +- span_v (a broken wire, a short) is refused: nothing is
published for it (joystick_mapper's joy_timeout then stops the robot) and a
warning is logged at most once a second. /diagnostics (diagnostic_msgs) carries
one status per trimpot: ERROR with the raw voltage while refused, OK again once
samples are valid. With start_after_subscribers N, nothing is published until joy has
N subscribers; the source's clock (a mock session's time) starts then. The session's
time is the node's clock: with use_sim_time (the twin's /clock) a session plays in
simulated seconds, its gaits lasting as long in the twin as the file says; with
start_align_s it starts at the next multiple of that (the gait's period: the same gait
phase at every row in every run). source: nidaqmx
reads the card (PCI-6221 Dev1/ai0:1 and a digital line); mock plays mock.pattern or
mock.file (CSV t,vx,vy,switch).
Parameters: config/daq_joystick.yaml.

usage: daq_joystick [--ros-args --params-file config/daq_joystick.yaml -p source:=mock]
"""

import sys

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from sensor_msgs.msg import Joy

from .lifecycle import ConfigError, run_node
from .messages import COMMAND_QOS
from .parameters import DAQ_JOYSTICK, declare_parameters, source_parameters
from ..hardware import BackendError, BackendUnavailable
from ..hardware.joystick import aligned_start, AxisCalibration, create_source, SOURCES

AXES = ('x', 'y')


class DaqJoystickNode(Node):
    """Samples the joystick source at rate_hz and publishes Joy and /diagnostics."""

    def __init__(self):
        super().__init__('daq_joystick')
        p = declare_parameters(self, DAQ_JOYSTICK)
        kind = p['source']
        if kind not in SOURCES:
            raise ConfigError(f'daq_joystick: source must be one of {", ".join(SOURCES)}')
        try:
            options = declare_parameters(self, source_parameters(kind))
            self.calibration = [
                AxisCalibration(p[f'{a}.centre_v'], p[f'{a}.span_v'], p[f'{a}.invert'],
                                p['margin_v'])
                for a in AXES]
            self.source = create_source(
                kind, **{key.split('.', 1)[1]: value for key, value in options.items()})
        except (ValueError, BackendUnavailable) as err:
            raise ConfigError(f'daq_joystick: {err}') from None
        self.kind = kind
        self.frame_id = p['frame_id']
        self.read_errors = 0
        self.read_error = ''                     # the last read's error, '' if it worked
        self.volts = [None] * len(AXES)          # last raw voltage per trimpot
        self.refusal = [''] * len(AXES)          # why the last voltage was refused, or ''
        self.refused = [0] * len(AXES)           # refused samples per trimpot
        self._reported = ([0] * len(AXES), 0)
        self.wait_subscribers = p['start_after_subscribers']
        self.align = p['start_align_s']
        self._clock = self.get_clock()
        self.t0 = None   # the source's time 0: the first tick (on sim time, of /clock)
        self.pub = self.create_publisher(Joy, 'joy', 10)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', COMMAND_QOS)
        self.create_timer(1.0 / p['rate_hz'], self._on_tick)
        self.create_timer(1.0 / p['diagnostics_rate_hz'], self._publish_diagnostics)
        self.get_logger().info(f'joystick source {kind}, {p["rate_hz"]} Hz on joy')

    def _now(self):
        return self._clock.now().nanoseconds * 1e-9

    def _on_tick(self):
        if self.t0 is None:        # start_after_subscribers: the source's clock starts now
            if self.pub.get_subscription_count() < self.wait_subscribers:
                return
            self.t0 = aligned_start(self._now(), self.align)
            if self.wait_subscribers:
                self.get_logger().info(f'{self.wait_subscribers} subscriber(s) on joy: starting '
                                       f'at {self.t0:.3f} s')
        now = self._now()
        if now < self.t0:
            return
        try:
            sample = self.source.sample(now - self.t0)
        except BackendError as err:
            self.read_errors += 1
            self.read_error = f'read failed: {err}'
            self.get_logger().warning(f'{err}', throttle_duration_sec=1.0)
            return
        self.read_error = ''
        axes = []
        for i, (cal, volts) in enumerate(zip(self.calibration, (sample.vx, sample.vy))):
            self.volts[i] = volts
            try:
                axes.append(cal.axis(volts))
                self.refusal[i] = ''
            except ValueError as err:
                self.refusal[i] = str(err)
                self.refused[i] += 1
        bad = [f'{AXES[i]} trimpot {why}' for i, why in enumerate(self.refusal) if why]
        if bad:
            self.get_logger().warning(f'refused joystick sample, nothing published: '
                                      f'{"; ".join(bad)}; check the wiring',
                                      throttle_duration_sec=1.0)
            return
        msg = Joy()
        msg.header.stamp = self._clock.now().to_msg()
        msg.header.frame_id = self.frame_id
        msg.axes = axes
        msg.buttons = [int(sample.pressed)]
        self.pub.publish(msg)

    def _publish_diagnostics(self):
        refused_before, read_errors_before = self._reported
        self._reported = (list(self.refused), self.read_errors)
        statuses = []
        for i, (name, cal) in enumerate(zip(AXES, self.calibration)):
            news = self.refused[i] - refused_before[i]
            if self.read_error:
                level, message = DiagnosticStatus.ERROR, self.read_error
            elif self.refusal[i]:
                level, message = DiagnosticStatus.ERROR, f'refused: {self.refusal[i]}'
            elif self.volts[i] is None:
                level, message = DiagnosticStatus.STALE, 'no sample yet'
            elif news or self.read_errors > read_errors_before:
                level, message = DiagnosticStatus.WARN, (
                    f'{news} refused, {self.read_errors - read_errors_before} read errors '
                    'since last report')
            else:
                level, message = DiagnosticStatus.OK, 'ok'
            values = {
                'volts': 'none' if self.volts[i] is None else f'{self.volts[i]:g}',
                'accepted volts': f'{cal.centre_v - cal.span_v - cal.margin_v:g}..'
                                  f'{cal.centre_v + cal.span_v + cal.margin_v:g}',
                'refused samples': self.refused[i], 'read errors': self.read_errors,
            }
            statuses.append(DiagnosticStatus(
                level=level, name=f'daq_joystick: {name} trimpot', message=message,
                hardware_id=self.kind,
                values=[KeyValue(key=k, value=str(v)) for k, v in values.items()]))
        array = DiagnosticArray(status=statuses)
        array.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(array)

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
