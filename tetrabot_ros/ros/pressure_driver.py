"""
pressure_driver: 12 regulator setpoints from pressure commands, with safety.

Subscribes pressure/command (std_msgs/Float64MultiArray, Pa, physical order) and
estop (std_msgs/Bool, true latches); publishes pressure/measured and
/diagnostics; services ~/estop and ~/reset (std_srvs/Trigger).

Each accepted command is written at once and the last setpoints re-written at
rate_hz. Refused: wrong length, NaN/inf, outside [min, max]. Slew limited per
channel. No command for command_timeout: ramp to the safe pressure and report
ERROR. E-stop, backend loss and SIGINT/SIGTERM: safe pressure at once (on
backend loss an ERROR diagnostic first, then exit 1). Commands the publisher
sent but the command queue dropped are counted from the DDS publication
sequence numbers. Parameters: config/driver.yaml; channel map: config/channels.yaml.

Time: the node's clock. On wall time (hardware, mock) the safety timing is the
monotonic clock. With use_sim_time (the twin's /clock) the command timeout, the slew
limit and the re-write timer follow simulated time, as the twin's physics does; a
/clock that stands still for clock_timeout (wall seconds) hands the safety timing to
the wall clock (core.safety.SafetyClock, a steady-clock watchdog timer keeps writing
and reading), so the last command expires and the outputs ramp to the safe pressure.

usage: pressure_driver [--ros-args --params-file config/driver.yaml -p backend:=mock]
"""

import inspect
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Bool, Float64MultiArray
from std_srvs.srv import Trigger

from .lifecycle import ConfigError, run_node
from .messages import COMMAND_QOS, pressure_msg, pressures_from_msg
from .parameters import backend_parameters, declare_parameters, PRESSURE_DRIVER
from .session import executor_for
from ..core.safety import (DropCounter, Limits, Refused, SafetyClock, State, Supervisor,
                           TrackingMonitor)
from ..hardware import (BackendError, BackendUnavailable, ChannelMap,
                        create_backend, LinkLost, load_channel_map)
from ..model.pressure import bar_text, PA_PER_BAR
from ..model.topology import channel_name, CHANNELS

_LEVEL = {'ok': DiagnosticStatus.OK, 'warn': DiagnosticStatus.WARN,
          'error': DiagnosticStatus.ERROR, 'stale': DiagnosticStatus.STALE}
STUCK_LOG_PERIOD_S = 5.0
#: Period of the wall-clock watchdog that writes and reads while /clock stands still [s].
WATCHDOG_PERIOD_S = 0.1


class WithInfo:
    """
    A subscription callback that gets (message, message info) under either executor.

    SingleThreadedExecutor calls a two-argument callback with both; rclpy 7.1's
    EventsExecutor passes the (message, info) tuple as one argument.
    """

    __signature__ = inspect.Signature([
        inspect.Parameter(name, inspect.Parameter.POSITIONAL_ONLY) for name in ('msg', 'info')])

    def __init__(self, callback):
        self.callback = callback

    def __call__(self, *args):
        """Call ``callback(msg, info)``."""
        self.callback(*(args[0] if len(args) == 1 else args))


class PressureDriverNode(Node):
    """Writes validated, slew-limited pressure setpoints to a regulator backend."""

    def __init__(self):
        super().__init__('pressure_driver')
        p = declare_parameters(self, PRESSURE_DRIVER)
        try:
            if p['executor'] not in ('events', 'single'):
                raise ValueError(f'executor must be events or single, not {p["executor"]!r}')
            self.limits = Limits(
                min_pa=p['min_pressure_bar'] * PA_PER_BAR,
                max_pa=p['max_pressure_bar'] * PA_PER_BAR,
                slew_pa_per_s=p['slew_rate_bar_per_s'] * PA_PER_BAR,
                command_timeout_s=p['command_timeout'],
                safe_pa=p['safe_pressure_bar'] * PA_PER_BAR)
            self.tracking = TrackingMonitor(p['tracking_tolerance_bar'] * PA_PER_BAR,
                                            p['tracking_timeout'])
            channel_map = (load_channel_map(p['channels_file']) if p['channels_file']
                           else ChannelMap.default())
            options = declare_parameters(self, backend_parameters(p['backend']))
            options = {key.split('.', 1)[1]: value for key, value in options.items()}
            self.backend = create_backend(p['backend'], channel_map, **options)
        except (ValueError, BackendUnavailable) as err:
            raise ConfigError(f'pressure_driver: {err}') from None
        self.executor_kind = p['executor']
        self.backend_name = p['backend']
        self.max_write_errors = p['max_write_errors']
        self.command_depth = p['command_depth']
        self.exit_code = None
        self.lost = None   # why the backend was lost, and whether the safe state went out
        self.write_errors = self.read_errors = self._consecutive_errors = 0
        self.measured = None
        self.stuck = []
        self.drops = DropCounter()
        self._last_log = ('', 0.0)
        self._reported = (0, 0, 0, 0)
        self._clock = self.get_clock()
        self.safety_clock = SafetyClock(p['clock_timeout'])
        self._stall_reported = None    # wall time of the last stall report, None if moving
        self.sup = Supervisor(self.limits, self._now())
        try:
            self.backend.write(self.sup.output)
        except BackendError as err:
            self.backend.close()
            raise ConfigError(f'pressure_driver: the first write failed: {err}') from None

        self.measured_pub = self.create_publisher(Float64MultiArray, 'pressure/measured',
                                                  COMMAND_QOS)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', COMMAND_QOS)
        self.command_sub = self.create_subscription(
            Float64MultiArray, 'pressure/command', WithInfo(self._on_command),
            QoSProfile(depth=p['command_depth'], reliability=ReliabilityPolicy.RELIABLE))
        self.create_subscription(Bool, 'estop', self._on_estop_topic, COMMAND_QOS)
        self.create_service(Trigger, '~/estop', self._on_estop_service)
        self.create_service(Trigger, '~/reset', self._on_reset_service)
        self.create_timer(1.0 / p['rate_hz'], self._on_tick)
        self.create_timer(1.0 / p['diagnostics_rate_hz'], self._publish_diagnostics)
        # on a clock that stalls the timers above stop: this one, on the wall clock, goes on
        self.diagnostics_period = 1.0 / p['diagnostics_rate_hz']
        self.create_timer(max(1.0 / p['rate_hz'], WATCHDOG_PERIOD_S), self._on_watchdog,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f'backend {self.backend_name}; limits {p["min_pressure_bar"]}..'
            f'{p["max_pressure_bar"]} bar, slew {p["slew_rate_bar_per_s"]} bar/s, timeout '
            f'{p["command_timeout"]} s, safe {p["safe_pressure_bar"]} bar')

    def _now(self):
        """Return the safety time [s]: the node's clock (sim time) or, stalled, the wall's."""
        wall = time.monotonic()
        clock = (self._clock.now().nanoseconds * 1e-9 if self._clock.ros_time_is_active
                 else wall)
        return self.safety_clock.now(clock, wall)

    def _on_watchdog(self):
        """Tick on the wall clock while the node's clock stands still (sim time only)."""
        if not self._clock.ros_time_is_active:
            return
        wall = time.monotonic()
        if not self.safety_clock.stalled(wall):
            if self._stall_reported is not None:
                self._stall_reported = None
                self.get_logger().info('/clock moves again: safety timing on simulated time')
            return
        self._on_tick()
        if not self.safety_clock.started:
            return                # no /clock yet: nothing to stamp the diagnostics with
        if self._stall_reported is None or wall - self._stall_reported >= self.diagnostics_period:
            if self._stall_reported is None:
                self.get_logger().error(
                    f'/clock stood still for {self.safety_clock.still_for(wall):.2f} s: '
                    f'command timeout and slew now on the wall clock (safe pressure after '
                    f'{self.limits.command_timeout_s:g} s more without a command)')
            self._stall_reported = wall
            self._publish_diagnostics()

    def make_executor(self):
        """Return the executor run_node spins this node with (parameter ``executor``)."""
        return executor_for(self.executor_kind)

    # --- commands and e-stop ------------------------------------------------------------

    def _on_command(self, msg, info):
        now = self._now()
        dropped = self.drops.dropped
        self.drops.update(info.get('publication_sequence_number'),
                          self.command_sub.get_publisher_count)
        if self.drops.dropped > dropped:
            self.get_logger().warning(
                f'{self.drops.dropped} commands dropped so far: the command queue '
                f'(command_depth {self.command_depth}) overflowed', throttle_duration_sec=5.0)
        refused = self.sup.refused
        try:
            values = pressures_from_msg(msg)
        except ValueError as err:
            self.sup.refuse(Refused('layout', str(err)))
        else:
            if self.sup.command(values, now):
                self._write(self.sup.step(now))
        if self.sup.refused > refused:
            self._log_refusal(now)

    def _log_refusal(self, now):
        err = self.sup.last_refusal
        kind, since = self._last_log
        if err.kind != kind or now - since >= 1.0:
            self.get_logger().warning(f'refused command #{self.sup.refused}: {err}')
            self._last_log = (err.kind, now)

    def _on_estop_topic(self, msg):
        if msg.data:
            self._estop('estop topic')

    def _on_estop_service(self, request, response):
        self._estop('~/estop service')
        response.success = True
        response.message = 'e-stop latched: safe pressure until ~/reset'
        return response

    def _on_reset_service(self, request, response):
        was = self.sup.state
        response.success = self.sup.reset()
        if was is State.ESTOP:
            response.message = 'e-stop reset: waiting for a fresh command'
            self.get_logger().info(response.message)
        elif response.success:
            response.message = 'no e-stop latched'
        else:
            response.message = 'backend lost: restart the driver'
        return response

    def _estop(self, source):
        if self.sup.state is not State.ESTOP:
            self.get_logger().error(f'e-stop from {source}: safe pressure until ~/reset')
        self._write(self.sup.estop())

    # --- backend ------------------------------------------------------------------------

    def _on_tick(self):
        now = self._now()
        self._write(self.sup.step(now))
        try:
            self.measured = self.backend.read()
        except LinkLost as err:
            self._lose_backend(err)
            return
        except BackendError as err:
            self.read_errors += 1
            self.get_logger().warning(f'read failed: {err}', throttle_duration_sec=1.0)
            return
        if self.measured is not None:
            self.measured_pub.publish(pressure_msg(self.measured))
            stuck = self.tracking.update(self.sup.output, self.measured, now)
            self._log_stuck([channel_name(i) for i in stuck.nonzero()[0]], stuck)

    def _log_stuck(self, names, mask):
        """Log stuck channels at once when the set changes, then every few seconds."""
        log = self.get_logger()
        if names:
            out, measured = self.sup.output, self.measured
            text = 'not following the setpoint: ' + ', '.join(
                f'{channel_name(i)} (setpoint {bar_text(out[i])} bar, measured '
                f'{bar_text(measured[i])} bar)' for i in mask.nonzero()[0])
            if names != self.stuck:
                log.warning(text)
            else:
                log.warning(text, throttle_duration_sec=STUCK_LOG_PERIOD_S)
        elif self.stuck:
            log.info(f'following the setpoint again: {" ".join(self.stuck)}')
        self.stuck = names

    def _write(self, setpoints):
        try:
            self.backend.write(setpoints)
        except LinkLost as err:
            self._lose_backend(err)
        except BackendError as err:
            self.write_errors += 1
            self._consecutive_errors += 1
            self.get_logger().warning(f'write failed: {err}', throttle_duration_sec=1.0)
            if self._consecutive_errors >= self.max_write_errors:
                self._lose_backend(f'{self._consecutive_errors} writes failed in a row')
        else:
            self._consecutive_errors = 0

    def _lose_backend(self, why):
        """Write the safe state, report ERROR on /diagnostics and have run_node exit 1."""
        if self.sup.state is State.FAULT:
            return
        try:
            self.backend.write(self.sup.fault())
            self.lost = (str(why), 'safe state written')
        except BackendError as err:
            self.lost = (str(why), f'could not write the safe state: {err}')
        self.get_logger().error(f'backend lost ({why}): {self.lost[1]}; exiting')
        self._publish_diagnostics()
        self.diag_pub.wait_for_all_acked(Duration(seconds=1.0))
        self.exit_code = 1  # run_node stops spinning and calls on_shutdown

    def on_shutdown(self):
        """Write the safe state at once and close the backend (called by run_node)."""
        try:
            self.backend.write(self.sup.go_safe())
            self.get_logger().info(
                f'shutdown: wrote the safe state ({bar_text(self.limits.safe_pa)} bar)')
        except BackendError as err:
            self.get_logger().error(f'shutdown: could not write the safe state: {err}')
        finally:
            self.backend.close()
            self.get_logger().info(
                f'commands: {self.sup.accepted} accepted, {self.sup.refused} refused, '
                f'{self.drops.dropped} dropped')

    # --- diagnostics --------------------------------------------------------------------

    def _publish_diagnostics(self):
        now = self._now()
        sup = self.sup
        level, message = self._summary(now)
        counts = (sup.refused, self.drops.dropped, self.write_errors, self.read_errors)
        news = [f'{new - old} {what} since last report' for new, old, what in
                zip(counts, self._reported, ('refused', 'dropped', 'write errors', 'read errors'))
                if new > old]
        self._reported = counts
        if news and level == 'ok':
            level = 'warn'
        values = {
            'backend': self.backend_name, 'state': sup.state.value,
            'link': 'lost' if sup.state is State.FAULT else 'ok',
            'command age (s)': f'{sup.command_age(now):.3f}',
            'commands accepted': sup.accepted, 'commands refused': sup.refused,
            'commands dropped': self.drops.dropped,
            'drop gaps not counted (several publishers)': self.drops.uncounted,
            'last refusal': sup.last_refusal or '', 'commands ignored while latched': sup.ignored,
            'write errors': self.write_errors, 'read errors': self.read_errors,
            'stuck channels': ' '.join(self.stuck),
            'clock': self._clock_state(),
        }
        out = sup.output
        for i in range(CHANNELS):
            name = channel_name(i)
            values[f'{name} setpoint (Pa)'] = f'{out[i]:.0f}'
            if self.measured is not None:
                values[f'{name} measured (Pa)'] = f'{self.measured[i]:.0f}'
            values[f'{name} saturations'] = int(sup.saturations[i])
        status = DiagnosticStatus(
            level=_LEVEL[level], name='pressure_driver: regulators',
            message='; '.join([message] + news), hardware_id=self.backend_name,
            values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(array)

    def _clock_state(self):
        if not self._clock.ros_time_is_active:
            return 'wall'
        still = self.safety_clock.still_for(time.monotonic())
        return (f'/clock still for {still:.1f} s: safety timing on the wall clock'
                if self.safety_clock.stalled(time.monotonic()) else '/clock (simulated time)')

    def _summary(self, now):
        state = self.sup.state
        if state is State.FAULT:
            return 'error', 'backend lost ({}): {}'.format(*self.lost)
        if state is State.ESTOP:
            return 'error', 'e-stop latched: safe pressure until ~/reset'
        if state is State.STALE:
            return 'error', (f'no command for {self.sup.command_age(now):.2f} s: '
                             f'going to the safe pressure')
        if self.stuck:
            return 'error', f'not following the setpoint: {" ".join(self.stuck)}'
        if state is State.WAITING:
            return 'stale', 'waiting for commands: holding the safe pressure'
        return 'ok', 'following commands'


def main(args=None):
    """Run the pressure_driver node."""
    sys.exit(run_node(lambda: PressureDriverNode(), args, __doc__))


if __name__ == '__main__':
    main()
