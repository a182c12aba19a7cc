"""
pressure_driver as a real process over DDS, on the mock backend (and once on CAN).

The test process publishes commands; the mock backend appends every write it
receives to a record file (``mock.record_path``), which the tests read back.
"""

import math
from pathlib import Path
import signal
import time

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

from tetrabot_ros.hardware.mock import read_record

diagnostic_msgs = pytest.importorskip('diagnostic_msgs.msg')
qos = pytest.importorskip('rclpy.qos')
std_msgs = pytest.importorskip('std_msgs.msg')
std_srvs = pytest.importorskip('std_srvs.srv')
messages = pytest.importorskip('tetrabot_ros.ros.messages')
pytestmark = pytest.mark.ros   # node processes over DDS; all but start-up errors slow
DiagnosticStatus = diagnostic_msgs.DiagnosticStatus
OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR

CONFIG = Path(__file__).resolve().parents[2] / 'config'
SAFE = 0.5e5
SLEW_SLACK_S = 0.005   # the driver and the mock read the clock at slightly different moments


def start_driver(start_node, tmp_path, **params):
    """Start pressure_driver on the mock with a record file; return (process, record path)."""
    record = tmp_path / 'record.csv'
    params = {'mock.record_path': str(record), 'diagnostics_rate_hz': 20.0, **params}
    args = ['--params-file', str(CONFIG / 'driver.yaml')]
    for key, value in params.items():
        args += ['-p', f'{key}:={str(value).lower() if isinstance(value, bool) else value}']
    return start_node('pressure_driver', *args), record


class Probe:
    """The test's side of the topics: command and e-stop publishers, diagnostics, measured."""

    def __init__(self, node, proc):
        self.node, self.proc = node, proc
        reliable = qos.QoSProfile(depth=10, reliability=qos.ReliabilityPolicy.RELIABLE)
        self.pub = node.create_publisher(std_msgs.Float64MultiArray, 'pressure/command',
                                         reliable)
        self.estop_pub = node.create_publisher(std_msgs.Bool, 'estop', reliable)
        self.measured = []
        self.status = None
        self.statuses = []
        node.create_subscription(
            std_msgs.Float64MultiArray, 'pressure/measured',
            lambda m: self.measured.append(messages.pressures_from_msg(m)), reliable)
        node.create_subscription(diagnostic_msgs.DiagnosticArray, '/diagnostics',
                                 self._on_diag, reliable)
        ready = self.spin_until(lambda: self.status is not None
                                and self.pub.get_subscription_count() > 0
                                and self.estop_pub.get_subscription_count() > 0, timeout=20)
        assert ready, f'driver not up:\n{proc.output()}'

    def _on_diag(self, msg):
        for status in msg.status:
            if status.name == 'pressure_driver: regulators':
                self.status = status
                self.statuses.append(status)

    def value(self, key):
        """Return a value of the last diagnostics status."""
        return {kv.key: kv.value for kv in self.status.values}[key]

    def spin_until(self, condition, timeout=10.0):
        """Spin the probe until ``condition()``; fail early if the driver died."""
        return self.node.spin_until(lambda: condition() or self.proc.proc.poll() is not None,
                                    timeout) and condition()

    def send(self, values):
        """Publish one command."""
        self.pub.publish(messages.pressure_msg(values))

    def hold(self, values, until, timeout=10.0, period=0.05):
        """Publish ``values`` every ``period`` until ``until()``; return whether it came true."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self.send(values)
            if self.spin_until(until, timeout=period):
                return True
        return False

    def call(self, service):
        """Call a Trigger service of the driver and return the response."""
        client = self.node.create_client(std_srvs.Trigger, f'/pressure_driver/{service}')
        assert self.spin_until(client.service_is_ready)
        future = client.call_async(std_srvs.Trigger.Request())
        assert self.spin_until(future.done)
        return future.result()


def last_row(record):
    """Return the last write in the record (None before the first)."""
    if not record.exists():
        return None
    pa = read_record(record).pa
    return pa[-1].tolist() if len(pa) else None


def assert_slew_limited(rec, rate_pa_per_s):
    """Assert that no write moved a channel faster than the slew limit."""
    steps = np.abs(np.diff(rec.pa, axis=0))
    allowed = rate_pa_per_s * (np.diff(rec.t) + SLEW_SLACK_S)
    assert (steps <= allowed[:, None]).all(), f'max step {steps.max()} Pa'


@pytest.mark.slow
def test_measured_follows_commands_through_the_lag_model(start_node, ros_node, tmp_path):
    proc, record = start_driver(start_node, tmp_path, slew_rate_bar_per_s=10.0)
    probe = Probe(ros_node, proc)
    target = 0.5e5 + 0.2e5 * np.arange(12)          # distinct per channel: 0.5 .. 2.7 bar
    assert probe.hold(target, lambda: probe.measured and np.allclose(
        probe.measured[-1], target, atol=300)), proc.output()
    rec = read_record(record)
    assert rec.pa[0].tolist() == [SAFE] * 12         # the driver starts at the safe state
    assert rec.pa[-1].tolist() == target.tolist()    # order and values kept exactly
    assert_slew_limited(rec, 10e5)
    ramp = rec.pa[:, 11]
    assert ((ramp > SAFE) & (ramp < target[11])).sum() >= 3
    lagging = {round(m[11]) for m in probe.measured if SAFE + 1e3 < m[11] < target[11] - 1e3}
    assert len(lagging) >= 3                          # measured rises through the lag
    assert probe.spin_until(lambda: probe.value('state') == 'active')
    assert probe.status.level == OK
    assert probe.status.hardware_id == 'mock'


@pytest.mark.slow
def test_bad_commands_are_refused_logged_and_not_written(start_node, ros_node, tmp_path):
    proc, record = start_driver(start_node, tmp_path)
    probe = Probe(ros_node, proc)
    good = [1e5] * 12
    assert probe.hold(good, lambda: last_row(record) == good)
    written = len(read_record(record).pa)
    make = messages.pressure_msg
    bad_layout = make(good)
    bad_layout.layout.dim[0].label = 'muscle'
    for msg in [make(good[:11]), make([math.nan] + good[1:]), make(good[:11] + [math.inf]),
                make([3.5e5] * 12), make([-0.1e5] + good[1:]), bad_layout]:
        probe.pub.publish(msg)
    assert probe.spin_until(lambda: probe.value('commands refused') == '6'), proc.output()
    assert probe.spin_until(lambda: len(read_record(record).pa) > written + 5)
    after = read_record(record).pa[written - 1:]
    assert (after == good).all()                      # nothing new reached the backend
    assert 'layout' in probe.value('last refusal')
    log = proc.output()
    for reason in ('wrong length: 11 values', 'non-finite value at L1M1', 'outside', 'layout'):
        assert reason in log


@pytest.mark.slow
def test_a_refusal_log_shows_enough_digits(start_node, ros_node, tmp_path):
    proc, record = start_driver(start_node, tmp_path)
    probe = Probe(ros_node, proc)
    probe.send([300001.0] + [1e5] * 11)
    assert probe.spin_until(lambda: probe.value('commands refused') == '1'), proc.output()
    assert probe.spin_until(lambda: 'L1M1 = 3.00001 bar outside [0, 3] bar' in proc.output())
    assert 'L1M1 = 3.00001 bar' in probe.value('last refusal')
    assert (read_record(record).pa == SAFE).all()      # never written: still the safe state


@pytest.mark.slow
def test_stale_commands_ramp_to_safe_with_error_until_fresh(start_node, ros_node, tmp_path):
    proc, record = start_driver(start_node, tmp_path, command_timeout=0.3,
                                slew_rate_bar_per_s=5.0)
    probe = Probe(ros_node, proc)
    assert probe.hold([2e5] * 12, lambda: last_row(record) == [2e5] * 12)
    n_active = len(read_record(record).pa)
    # Refused commands must not keep the driver alive.
    assert probe.hold([math.nan] * 12, lambda: last_row(record) == [SAFE] * 12), proc.output()
    rec = read_record(record)
    ramp = rec.pa[n_active - 1:, 0]
    assert (np.diff(ramp) <= 0).all()
    assert ((ramp > SAFE) & (ramp < 2e5)).sum() >= 3  # ramped through the slew limiter
    assert_slew_limited(rec, 5e5)
    assert probe.spin_until(lambda: probe.status.level == ERROR)
    assert 'no command' in probe.status.message and probe.value('state') == 'stale'
    assert probe.hold([1.5e5] * 12, lambda: last_row(record) == [1.5e5] * 12)
    assert probe.spin_until(lambda: probe.status.level == OK)


class SimClock:
    """The test's /clock: ``factor`` simulated seconds per wall second, on a wall timer."""

    def __init__(self, node, factor):
        from rclpy.clock import Clock, ClockType
        from rosgraph_msgs.msg import Clock as ClockMsg

        self.t, self.factor, self.msg = 100.0, factor, ClockMsg
        self.pub = node.create_publisher(ClockMsg, '/clock', 10)
        self.timer = node.create_timer(0.01, self._tick,
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _tick(self):
        self.t += 0.01 * self.factor
        msg = self.msg()
        msg.clock.sec, msg.clock.nanosec = int(self.t), int(self.t % 1 * 1e9)
        self.pub.publish(msg)


@pytest.mark.slow
def test_on_sim_time_commands_age_in_sim_seconds_and_a_stalled_clock_expires_them(
        start_node, ros_node, tmp_path):
    """A /clock at 0.25x real time stretches the timeout 4x; a /clock that stops ends it."""
    clock = SimClock(ros_node, 0.25)
    proc, record = start_driver(start_node, tmp_path, use_sim_time=True, command_timeout=0.3,
                                clock_timeout=0.5, slew_rate_bar_per_s=5.0)
    probe = Probe(ros_node, proc)
    high = [2e5] * 12
    assert probe.hold(high, lambda: last_row(record) == high and
                      probe.value('state') == 'active'), proc.output()
    assert probe.value('clock') == '/clock (simulated time)'
    sent = time.monotonic()
    assert probe.spin_until(lambda: probe.value('state') == 'stale', timeout=10), proc.output()
    assert time.monotonic() - sent > 0.9          # 0.3 s of sim time: 1.2 s of wall time
    assert probe.hold(high, lambda: last_row(record) == high and
                      probe.value('state') == 'active'), proc.output()
    clock.timer.cancel()                          # the twin hangs: /clock stops
    stopped = time.monotonic()
    assert probe.spin_until(lambda: last_row(record) == [SAFE] * 12, timeout=10), proc.output()
    assert 0.7 < time.monotonic() - stopped < 5.0  # clock_timeout 0.5 s + 0.3 s + the ramp
    rec = read_record(record)
    assert_slew_limited(rec, 5e5)                 # ramped on the wall clock, slew kept
    assert probe.spin_until(lambda: 'still for' in probe.value('clock'))
    assert probe.value('state') == 'stale' and probe.status.level == ERROR
    assert '/clock stood still for ' in proc.output()


@pytest.mark.slow
def test_estop_latches_safe_until_explicit_reset(start_node, ros_node, tmp_path):
    proc, record = start_driver(start_node, tmp_path)
    probe = Probe(ros_node, proc)
    high = [2e5] * 12
    assert probe.hold(high, lambda: last_row(record) == high)
    n_high = len(read_record(record).pa)
    probe.estop_pub.publish(std_msgs.Bool(data=True))
    assert probe.hold(high, lambda: last_row(record) == [SAFE] * 12), proc.output()
    rec = read_record(record)
    first = np.flatnonzero((rec.pa[n_high - 1:] != high).any(axis=1))[0] + n_high - 1
    assert rec.pa[first].tolist() == [SAFE] * 12      # at once, not through the slew
    probe.estop_pub.publish(std_msgs.Bool(data=False))         # releasing the button is no reset
    n_latched = len(read_record(record).pa)
    assert not probe.hold(high, lambda: (read_record(record).pa[n_latched:] != SAFE).any(),
                          timeout=1.0)
    assert len(read_record(record).pa) > n_latched + 10
    assert probe.status.level == ERROR and 'e-stop' in probe.status.message
    assert int(probe.value('commands ignored while latched')) > 0
    assert probe.call('reset').success
    assert probe.hold(high, lambda: last_row(record) == high)
    assert probe.call('estop').success                # the service latches too
    assert probe.spin_until(lambda: last_row(record) == [SAFE] * 12)
    assert not probe.hold(high, lambda: last_row(record) != [SAFE] * 12, timeout=0.5)


@pytest.mark.slow
@pytest.mark.parametrize('sig, executor', [(signal.SIGINT, 'events'), (signal.SIGTERM, 'single'),
                                           (signal.SIGHUP, 'events')],
                         ids=['INT-events', 'TERM-single', 'HUP-events'])
def test_signal_writes_the_safe_state_before_exit(start_node, ros_node, tmp_path, sig,
                                                  executor):
    """SIGINT, SIGTERM and SIGHUP (a closed terminal) stop the driver: the safe state first."""
    proc, record = start_driver(start_node, tmp_path, command_timeout=5.0, executor=executor)
    probe = Probe(ros_node, proc)
    high = [2.5e5] * 12
    assert probe.hold(high, lambda: last_row(record) == high)
    proc.signal(sig)
    assert proc.wait(timeout=10) == 0, proc.output()
    rec = read_record(record)
    assert rec.closed
    assert rec.pa[-1].tolist() == [SAFE] * 12
    assert rec.pa[-2].tolist() == high                # straight from the command to safe
    assert 'shutdown: wrote the safe state' in proc.output()


@pytest.mark.slow
def test_backend_loss_writes_the_safe_state_and_exits(start_node, ros_node, tmp_path):
    # 750 writes at rate_hz 50: 15 s, time for discovery and the climb to 2 bar first (a
    # loaded CI machine took over 3 s to discover the driver)
    proc, record = start_driver(start_node, tmp_path, **{'mock.fault': 'link_lost',
                                                         'mock.fault_after': 750})
    probe = Probe(ros_node, proc)
    probe.hold([2e5] * 12, lambda: proc.proc.poll() is not None, timeout=30)
    assert proc.wait(timeout=10) == 1, proc.output()
    rec = read_record(record)
    assert (rec.pa == 2e5).all(axis=1).any()
    assert rec.closed and rec.pa[-1].tolist() == [SAFE] * 12
    assert 'backend lost' in proc.output()
    probe.spin_until(lambda: False, timeout=0.5)        # take what is still in the queue
    last = probe.statuses[-1]
    assert last.level == ERROR, [(s.level, s.message) for s in probe.statuses[-3:]]
    assert 'backend lost' in last.message and 'injected link loss' in last.message
    assert probe.value('link') == 'lost' and probe.value('state') == 'fault'


@pytest.mark.slow
def test_write_errors_are_counted_and_survived(start_node, ros_node, tmp_path):
    proc, record = start_driver(start_node, tmp_path, **{'mock.fault': 'write_error',
                                                         'mock.fault_after': 20,
                                                         'mock.fault_count': 3})
    probe = Probe(ros_node, proc)
    assert probe.hold([1e5] * 12, lambda: probe.value('write errors') == '3'), proc.output()
    n = len(read_record(record).pa)
    assert probe.hold([1.2e5] * 12, lambda: last_row(record) == [1.2e5] * 12)
    assert len(read_record(record).pa) > n and proc.proc.poll() is None
    assert probe.value('link') == 'ok'


@pytest.mark.slow
def test_stuck_regulator_is_reported(start_node, ros_node, tmp_path):
    proc, _ = start_driver(start_node, tmp_path, tracking_timeout=0.3,
                           **{'mock.fault': 'stuck', 'mock.stuck_channel': 4,
                              'mock.fault_after': 5})
    probe = Probe(ros_node, proc)
    assert probe.hold([2e5] * 12, lambda: probe.value('stuck channels') == 'L2M2'), \
        proc.output()
    assert probe.status.level == ERROR
    assert 'L2M2' in probe.status.message
    assert probe.spin_until(lambda: 'not following the setpoint' in proc.output())
    line = next(x for x in proc.output().splitlines() if 'not following the setpoint' in x)
    assert line.startswith('[WARN]') and 'L2M2' in line and 'setpoint 2 bar' in line, line
    assert proc.output().count('not following the setpoint') < 5   # throttled


@pytest.mark.slow
@pytest.mark.parametrize('executor', ['events', 'single'])
def test_commands_dropped_by_a_full_queue_are_counted(start_node, ros_node, tmp_path,
                                                      executor):
    proc, _ = start_driver(start_node, tmp_path, command_depth=10, executor=executor,
                           command_timeout=5.0)
    probe = Probe(ros_node, proc)
    slow = 20                                        # 20 Hz: the queue never fills
    for _ in range(slow):
        probe.send([1e5] * 12)
        probe.spin_until(lambda: False, timeout=0.05)
    assert probe.spin_until(lambda: probe.value('commands accepted') == str(slow)), \
        proc.output()
    assert probe.value('commands dropped') == '0' and probe.status.level == OK
    assert 'dropped' not in proc.output()
    before = len(probe.statuses)
    burst = 1000
    for _ in range(burst):                           # as fast as the publisher can
        probe.send([1e5] * 12)
    sent = slow + burst

    def accounted():
        return int(probe.value('commands accepted')) + int(probe.value('commands dropped'))

    # Every command sent was either taken or counted as dropped (the last one always arrives).
    assert probe.spin_until(lambda: accounted() == sent), \
        f'{accounted()} of {sent}: {[(kv.key, kv.value) for kv in probe.status.values[:12]]}'
    dropped = int(probe.value('commands dropped'))
    assert dropped > 0, 'no drop: the burst did not overflow depth 10'
    assert any('dropped since last report' in st.message and st.level == WARN
               for st in probe.statuses[before:])        # one report says so, WARN
    assert 'commands dropped so far: the command queue (command_depth 10)' in proc.output()


@pytest.mark.slow
def test_can_backend_with_simulated_board(start_node, ros_node, tmp_path):
    proc, _ = start_driver(start_node, tmp_path, backend='can',
                           **{'can.interface': 'virtual', 'can.channel': 'driver-test',
                              'can.simulate_board': True})
    probe = Probe(ros_node, proc)
    target = np.full(12, 2e5)
    assert probe.hold(target, lambda: probe.measured and np.allclose(
        probe.measured[-1], target, atol=300)), proc.output()
    assert probe.status.hardware_id == 'can'


floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
commands = st.one_of(
    st.lists(floats, min_size=12, max_size=12),
    st.lists(st.floats(-0.5e5, 3.5e5), min_size=12, max_size=12),
    st.lists(floats, max_size=20))


@pytest.mark.slow
def test_fuzzed_commands_never_reach_the_backend_out_of_limits(start_node, ros_node,
                                                               tmp_path):
    proc, record = start_driver(start_node, tmp_path, slew_rate_bar_per_s=50.0)
    probe = Probe(ros_node, proc)
    sent = [0]

    def handled():
        return int(probe.value('commands accepted')) + int(probe.value('commands refused'))

    @settings(max_examples=40, deadline=None, database=None)
    @given(st.lists(commands, min_size=1, max_size=5))
    def check(batch):
        for values in batch:
            probe.send(values)
        sent[0] += len(batch)
        assert probe.spin_until(lambda: handled() >= sent[0]), proc.output()
        pa = read_record(record).pa
        assert np.isfinite(pa).all()
        assert (pa >= 0.0).all() and (pa <= 3e5).all()

    check()
    assert int(probe.value('commands accepted')) > 0 and int(probe.value('commands refused')) > 0
    assert_slew_limited(read_record(record), 50e5)


@pytest.mark.parametrize('params, message', [
    ({'backend': 'nidaqmx'}, 'NI-DAQmx driver not found'),
    ({'backend': 'ethercat'}, 'unknown backend'),
    ({'channels_file': '/nonexistent/channels.yaml'}, 'cannot read channel map'),
    ({'min_pressure_bar': 2.0, 'max_pressure_bar': 1.0}, 'min pressure'),
    ({'safe_pressure_bar': 4.0}, 'safe pressure'),
    ({'mock.fault': 'fire'}, 'mock.fault'),
    ({'rate_hz': 0.0}, 'rate_hz must lie in'),
    ({'executor': 'threaded'}, 'executor must be events or single'),
    ({'tracking_tolerance_bar': '.nan'}, 'tracking_tolerance_bar must lie in'),
    ({'slew_rate_bar_per_s': '.nan'}, 'slew_rate_bar_per_s must lie in'),
    ({'mock.tau_s': '.nan'}, 'mock.tau_s must be a finite number'),
    ({'backend': 'can', 'can.interface': 'virtual', 'can.status_timeout_s': '.nan'},
     'can.status_timeout_s must be a time > 0 s'),
])
def test_bad_configuration_is_fatal_with_a_reason(start_node, tmp_path, params, message):
    if params.get('backend') == 'nidaqmx':
        nidaqmx = pytest.importorskip('nidaqmx')
        try:
            nidaqmx.system.System.local().driver_version
            pytest.skip('NI-DAQmx is installed here')
        except nidaqmx.errors.DaqNotFoundError:
            pass
    proc, _ = start_driver(start_node, tmp_path, **params)
    assert proc.wait(timeout=20) == 2
    out = proc.output()
    assert '[FATAL]' in out and message in out, out
