"""
The teleop graph on the twin, over DDS.

Twin node, pressure_driver (sim backend), joystick_mapper and gait_generator run as
real processes; the test is the joystick.

The stick held forward must move the robot +X in ``twin/odom``; the driver's safety
rules stay in the loop (a NaN command is refused and never reaches the twin); a twin
that dies is a backend loss (ERROR, exit 1).
"""

import math
import signal
import time

from conftest import CONFIG
import pytest
from tetrabot_ros.tools import graph
import yaml

pytest.importorskip('mujoco')
nav_msgs = pytest.importorskip('nav_msgs.msg')
sensor_msgs = pytest.importorskip('sensor_msgs.msg')
messages = pytest.importorskip('tetrabot_ros.ros.messages')
pytestmark = [pytest.mark.ros, pytest.mark.slow]

#: Simulated seconds at rest (no drift allowed) and with the stick held forward.
REST_S, STICK_S = 1.0, 3.0
#: Full stick forward for STICK_S: tetrabot twin moves 20-50 mm/s; 30 mm is a clear margin.
MOVED_M = 0.03
#: The robot at rest (driver holding the safe pressure) may not creep more than this.
REST_DRIFT_M = 0.002
ENABLE = 4          # config/teleop.yaml: LB held to move


def start(start_node, tmp_path, name, **params):
    """Start ``name`` with its graph params files, then ``params`` in a file of its own."""
    paths = graph.params_files(name, CONFIG)
    if params:
        # A -p value would lose to driver.yaml's node key (/**/pressure_driver): rcl
        # prefers a node key to -p's /**, so the overrides go under the node key too.
        own = tmp_path / f'{name}.yaml'
        own.write_text(yaml.safe_dump({f'/**/{name}': {'ros__parameters': params}}))
        paths.append(str(own))
    return start_node(name, *[a for path in paths for a in ('--params-file', path)])


def joy(forward):
    msg = sensor_msgs.Joy(axes=[0.0, forward], buttons=[0] * 8)
    msg.buttons[ENABLE] = 1
    return msg


def test_the_stick_moves_the_twin_forward_and_safety_holds(start_node, ros_node, tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64MultiArray

    twin = start(start_node, tmp_path, 'twin')
    driver = start(start_node, tmp_path, 'pressure_driver', backend='sim',
                   diagnostics_rate_hz=20.0)
    nodes = [start(start_node, tmp_path, name) for name in ('joystick_mapper', 'gait_generator')]
    procs = [twin, driver, *nodes]
    logs = lambda: '\n'.join(p.output() for p in procs)  # noqa: E731

    from rclpy.qos import qos_profile_sensor_data
    from rosgraph_msgs.msg import Clock

    odom, status, clock, imu = [], {}, [], []
    reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    ros_node.create_subscription(Clock, '/clock', lambda m: clock.append(m.clock), 10)
    ros_node.create_subscription(sensor_msgs.Imu, 'imu', imu.append, qos_profile_sensor_data)
    ros_node.create_subscription(nav_msgs.Odometry, 'twin/odom',
                                 lambda m: odom.append(m), 10)
    ros_node.create_subscription(
        DiagnosticArray, '/diagnostics',
        lambda m: status.update({s.name: s for s in m.status}), reliable)
    joy_pub = ros_node.create_publisher(sensor_msgs.Joy, 'joy', reliable)
    command_pub = ros_node.create_publisher(Float64MultiArray, 'pressure/command', reliable)

    def driver_value(key):
        s = status.get('pressure_driver: regulators')
        return s and {kv.key: kv.value for kv in s.values}.get(key)

    def alive():
        return all(p.proc.poll() is None for p in procs)

    up = ros_node.spin_until(lambda: not alive() or (
        odom and driver_value('state') is not None and joy_pub.get_subscription_count() > 0),
        timeout=60)
    assert up and alive(), logs()

    def sim_time():
        stamp = odom[-1].header.stamp
        return stamp.sec + 1e-9 * stamp.nanosec

    def xy():
        p = odom[-1].pose.pose.position
        return p.x, p.y

    def for_sim_seconds(seconds, stick=None):
        # Wait for ``seconds`` of the twin's time, publishing Joy at 50 Hz if ``stick``.
        until = sim_time() + seconds
        deadline = time.monotonic() + 20 * seconds + 10
        while time.monotonic() < deadline and alive() and sim_time() < until:
            if stick is not None:
                joy_pub.publish(joy(stick))
            ros_node.spin_until(lambda: not alive() or sim_time() >= until, timeout=0.02)
        assert alive() and sim_time() >= until, logs()

    x0, y0 = xy()
    for_sim_seconds(REST_S)
    drift = math.dist((x0, y0), xy())
    assert drift < REST_DRIFT_M, f'crept {drift * 1e3:.1f} mm at rest'
    # /clock runs with the twin; the IMU at rest feels gravity, mostly along limb 1 (up).
    assert clock and clock[-1].sec + 1e-9 * clock[-1].nanosec >= sim_time() - 0.1
    a = imu[-1].linear_acceleration
    assert imu[-1].header.frame_id == 'base_link'
    assert math.hypot(a.x, a.y, a.z) == pytest.approx(9.81, abs=0.3) and a.z > 9.0, a

    x0, y0 = xy()
    wall = time.monotonic()
    for_sim_seconds(STICK_S, stick=1.0)
    dx, dy = xy()[0] - x0, xy()[1] - y0
    print(f'twin graph: at rest {drift * 1e3:.2f} mm in {REST_S} s; stick forward '
          f'{STICK_S} s: dx {dx * 1e3:+.1f} mm, dy {dy * 1e3:+.1f} mm; '
          f'{STICK_S / (time.monotonic() - wall):.2f}x real time')
    assert dx >= MOVED_M, f'dx {dx:.4f} m, dy {dy:.4f} m\n{logs()}'
    assert abs(dy) < dx / 2, f'not forward: dx {dx:.4f} m, dy {dy:.4f} m'
    assert driver_value('state') == 'active'

    # A NaN command is refused by the driver; the twin never sees a bad setpoint.
    refused = int(driver_value('commands refused'))
    command_pub.publish(messages.pressure_msg([math.nan] + [1e5] * 11))
    assert ros_node.spin_until(lambda: int(driver_value('commands refused')) > refused,
                               timeout=10), logs()
    assert 'non-finite value at L1M1' in driver.output()
    assert 'refused setpoints' not in twin.output()

    # The twin dies: the driver reports the backend lost (ERROR) and exits 1.
    twin.signal(signal.SIGKILL)
    assert driver.wait(timeout=15) == 1, driver.output()
    assert 'backend lost (sim: the twin' in driver.output()
    ros_node.spin_until(lambda: False, timeout=0.5)
    assert driver_value('state') == 'fault', logs()


def test_a_bad_scene_file_stops_the_twin_at_start_up_saying_what_to_fix(start_node, tmp_path):
    scene = tmp_path / 'scene.yaml'
    scene.write_text('boxes:\n  - size: [0.5, -0.5, 0.05]\n    pos: [0.6, 0.0, 0.025]\n')
    proc = start(start_node, tmp_path, 'twin', scene_file=str(scene))
    assert proc.wait(timeout=60) == 2, proc.output()
    assert f'[FATAL] twin: {scene}: boxes[0].size must be > 0 in every axis' in proc.output()


def test_on_a_side_slope_the_imu_gyro_steers_the_heading_hold_over_dds(
        start_node, ros_node, tmp_path):
    """
    The floor falls 3 deg to the left; the generator loads docs/gaits/tuned_hold.yaml.

    The twin's IMU reaches gait_generator over DDS, whose hold makes the two crawling
    limbs' radii unequal (gait/state) and aims the robot uphill (right): it goes forward.
    """
    from conftest import ROOT
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    gait = str(ROOT / 'docs' / 'gaits' / 'tuned_hold.yaml')
    procs = [start(start_node, tmp_path, 'twin', floor_tilt_deg=3.0,
                   floor_tilt_direction_deg=90.0),
             start(start_node, tmp_path, 'pressure_driver', backend='sim'),
             start(start_node, tmp_path, 'joystick_mapper')]
    generator_files = [a for path in graph.params_files('gait_generator', CONFIG) + [gait]
                       for a in ('--params-file', path)]
    procs.append(start_node('gait_generator', *generator_files))
    logs = lambda: '\n'.join(p.output() for p in procs)  # noqa: E731
    odom, unequal = [], []

    def on_state(msg):
        value = dict(zip(msg.name, msg.position))
        if value['rho_left'] > 0.01:
            unequal.append(abs(value['rho_left'] - value['rho_right']))

    reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    ros_node.create_subscription(nav_msgs.Odometry, 'twin/odom', odom.append, 10)
    ros_node.create_subscription(sensor_msgs.JointState, 'gait/state', on_state, 10)
    joy_pub = ros_node.create_publisher(sensor_msgs.Joy, 'joy', reliable)

    def alive():
        return all(p.proc.poll() is None for p in procs)

    assert ros_node.spin_until(lambda: not alive() or (
        odom and joy_pub.get_subscription_count() > 0), timeout=60) and alive(), logs()

    def sim_time():
        stamp = odom[-1].header.stamp
        return stamp.sec + 1e-9 * stamp.nanosec

    def pose():
        p, q = odom[-1].pose.pose.position, odom[-1].pose.pose.orientation
        return p.x, p.y, math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y ** 2 + q.z ** 2))

    start_pose, until = pose(), sim_time() + 5.0
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and alive() and sim_time() < until:
        joy_pub.publish(joy(1.0))
        ros_node.spin_until(lambda: not alive() or sim_time() >= until, timeout=0.02)
    assert alive() and sim_time() >= until, logs()
    (x0, y0, yaw0), (x1, y1, yaw1) = start_pose, pose()
    dx, dy, yaw = x1 - x0, y1 - y0, yaw1 - yaw0
    print(f'side slope 3 deg, hold on: dx {dx * 1e3:+.1f} mm, dy {dy * 1e3:+.1f} mm, '
          f'yaw {yaw:+.3f} rad, largest |rho_left - rho_right| {max(unequal, default=0):.4f} m')
    assert unequal and max(unequal) > 0.005, logs()     # the hold steered
    assert yaw < -0.05                                   # aimed uphill, to the right
    # forward (the study judges the named way; a loaded machine delays this loop more)
    assert dx > 0.02 and abs(dy) < dx / 2, (dx, dy)


def test_the_tumble_services_tip_the_twin_and_self_correction_rights_it(
        start_node, ros_node, tmp_path):
    """
    Over DDS: tumble_front brings limb 2 up, self_correct brings limb 1 back.

    The gait generator reads the twin's IMU; each ends with an OK on /diagnostics, the
    remap on ``orientation`` and the generator's top_limb parameter set to match.
    """
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String
    from std_srvs.srv import Trigger
    from tetrabot_ros.interfaces import parse_orientation

    procs = [start(start_node, tmp_path, 'twin'),
             start(start_node, tmp_path, 'pressure_driver', backend='sim'),
             start(start_node, tmp_path, 'gait_generator')]
    logs = lambda: '\n'.join(p.output() for p in procs)  # noqa: E731
    ended, orientation = [], []
    reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    ros_node.create_subscription(
        DiagnosticArray, '/diagnostics',
        lambda m: ended.extend(s for s in m.status if s.name.startswith('gait_generator')),
        reliable)
    ros_node.create_subscription(String, 'orientation',
                                 lambda m: orientation.append(parse_orientation(m.data)),
                                 latched)
    clients = {name: ros_node.create_client(Trigger, name)
               for name in ('tumble_front', 'self_correct')}

    def call(name):
        client = clients[name]
        assert client.wait_for_service(timeout_sec=60), logs()
        future = client.call_async(Trigger.Request())
        assert ros_node.spin_until(future.done, timeout=30), logs()
        return future.result()

    def until_ended(count):
        # a tumble is a few simulated seconds; the twin may run slower than real time
        assert ros_node.spin_until(lambda: len(ended) >= count, timeout=120), logs()
        return ended[count - 1]

    assert ros_node.spin_until(lambda: orientation, timeout=60), logs()
    # the IMU must be fresh before a tumble can start: retry until the generator has it
    deadline = time.monotonic() + 60
    while (response := call('tumble_front')).success is False and time.monotonic() < deadline:
        assert 'no fresh IMU' in response.message, response.message
        ros_node.spin_until(lambda: False, timeout=0.5)
    assert response.success and response.message.startswith('tumble: limb 2 up'), response
    status = until_ended(1)
    assert status.level == DiagnosticStatus.OK, (status.message, logs())
    assert status.name == 'gait_generator: tumble' and status.message.startswith('done: limb 2')
    assert ros_node.spin_until(lambda: orientation[-1].top_limb == 2, timeout=10), orientation
    response = call('self_correct')
    assert response.success and response.message.startswith('tumble: limb 1 up'), response
    status = until_ended(2)
    assert status.level == DiagnosticStatus.OK and status.message.startswith('done: limb 1'), (
        status.message, logs())
    assert ros_node.spin_until(lambda: orientation[-1].top_limb == 1, timeout=10), orientation
    assert all(p.proc.poll() is None for p in procs), logs()
