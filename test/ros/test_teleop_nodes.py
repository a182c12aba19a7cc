"""
Teleop nodes over real DDS: joystick_mapper and gait_generator as separate processes.

The nodes are started as a user starts them (console scripts with ``--ros-args
--params-file config/...``); a probe node in the test publishes Joy, commands, cmd_vel
and IMU, and judges what arrives through the model's kinematics: which limbs move,
which way each tip turns, how the robot would be pushed, and continuity.
"""

import itertools
import json
import math
import os
from pathlib import Path
import time

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')
geometry_msgs = pytest.importorskip('geometry_msgs.msg')
from rcl_interfaces.srv import GetParameters, SetParameters  # noqa: E402
from rclpy.parameter import Parameter, parameter_value_to_python  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import Imu, JointState, Joy  # noqa: E402
from std_msgs.msg import Bool, Float64MultiArray, String  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402
from tetrabot_ros.interfaces import COMMAND_NAMES, MODES  # noqa: E402
from tetrabot_ros.model import kinematics as k  # noqa: E402
from tetrabot_ros.model.gait import Gait, GaitCommand, Mode  # noqa: E402
from tetrabot_ros.model.params import load_params  # noqa: E402
from tetrabot_ros.model.pressure import lengths_from_pressure  # noqa: E402
from tetrabot_ros.model.topology import ROLES  # noqa: E402
from tetrabot_ros.ros.messages import pressures_from_msg  # noqa: E402
import yaml  # noqa: E402

Twist, TwistStamped = geometry_msgs.Twist, geometry_msgs.TwistStamped
pytestmark = [pytest.mark.ros, pytest.mark.slow]   # node processes over DDS

CONFIG = Path(__file__).resolve().parents[2] / 'config'
P = load_params(CONFIG / 'tetrabot.yaml')
OMEGA = 2.0 * math.pi / P.period
MAX_STEP_PA = P.max_step_bar * 1e5
PAD = yaml.safe_load((CONFIG / 'teleop.yaml').read_text())['/**/joystick_mapper'][
    'ros__parameters']
ENABLE, ESTOP = PAD['enable_button'], PAD['estop_button']
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
ROT = k.limb_rotations()
_graphs = itertools.count()


@pytest.fixture
def ns():
    """Return a namespace of this test's own: other DDS users on the machine stay out."""
    return f'/teleop{os.getpid()}_{next(_graphs)}'


# --- starting the graph ----------------------------------------------------------------------
def params_args(tmp_path, model=None, mapper=None, generator=None):
    """Return --params-file arguments: tetrabot.yaml, teleop.yaml, then this test's overrides."""
    args = ['--params-file', str(CONFIG / 'tetrabot.yaml'),
            '--params-file', str(CONFIG / 'teleop.yaml')]
    over = {}
    for key, values in (('/**', model), ('/**/joystick_mapper', mapper),
                        ('/**/gait_generator', generator)):
        if values:
            over[key] = {'ros__parameters': values}
    if over:
        path = tmp_path / f'override-{len(list(tmp_path.glob("override-*")))}.yaml'
        path.write_text(yaml.safe_dump(over))
        args += ['--params-file', str(path)]
    return args


def joy_axes(x=0.0, y=0.0):
    """Return the eight axes of a pad with the left stick at (x, y) (Joy: +1 left, +1 up)."""
    axes = [0.0] * 8
    axes[PAD['axis_sigma_x']], axes[PAD['axis_sigma_y']] = x, y
    return axes


def joy_buttons(*pressed):
    """Return eleven buttons with ``pressed`` held."""
    return [1 if b in pressed else 0 for b in range(11)]


class Probe:
    """The test's side of the graph: inputs held and repeated, outputs recorded."""

    def __init__(self, node, ns='', joy_topic='joy', twist=TwistStamped):
        self.node = node
        name = (lambda topic: f'{ns}/{topic}') if ns else (lambda topic: topic)
        self.name = name
        self.joy_pub = node.create_publisher(Joy, name(joy_topic), 10)
        self.cmd_pub = node.create_publisher(JointState, name('gait/command'), 10)
        self.twist_type = twist
        self.twist_pub = node.create_publisher(twist, name('cmd_vel'), 10)
        self.imu_pub = node.create_publisher(Imu, name('imu'), 10)
        self.pressures, self.limbs, self.states, self.commands, self.orientations = \
            [], [], [], [], []
        node.create_subscription(Float64MultiArray, name('pressure/command'),
                                 lambda m: self.pressures.append(
                                     np.array(pressures_from_msg(m))), 100)
        node.create_subscription(JointState, name('limb_states'), self._on_limbs, 100)
        node.create_subscription(JointState, name('gait/state'), lambda m: self.states.append(
            dict(zip(m.name, m.position))), 100)
        node.create_subscription(JointState, name('gait/command'), lambda m: self.commands.append(
            dict(zip(m.name, m.position))), 100)
        node.create_subscription(String, name('orientation'), lambda m: self.orientations.append(
            json.loads(m.data)), LATCHED)
        self.joy = self.command = self.twist = self.imu = None
        node.create_timer(0.02, self._repeat)

    def _on_limbs(self, msg):
        assert list(msg.name) == [f'limb{j}_{q}' for j in (1, 2, 3, 4) for q in ('theta', 'phi')]
        q = np.array(msg.position).reshape(4, 2)
        self.limbs.append((msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9,
                           q[:, 0], q[:, 1]))

    def _repeat(self):
        now = self.node.get_clock().now().to_msg()
        if self.joy is not None:
            msg = Joy(axes=self.joy[0], buttons=self.joy[1])
            msg.header.stamp = now
            self.joy_pub.publish(msg)
        if self.command is not None:
            msg = JointState(name=list(self.command), position=list(self.command.values()))
            msg.header.stamp = now
            self.cmd_pub.publish(msg)
        if self.twist is not None:
            twist = Twist()
            twist.linear.x, twist.angular.z = self.twist
            self.twist_pub.publish(twist if self.twist_type is Twist else TwistStamped(
                header=Joy().header, twist=twist))
        if self.imu is not None:
            msg = Imu()
            a = msg.linear_acceleration
            a.x, a.y, a.z = (float(v) for v in self.imu)
            self.imu_pub.publish(msg)

    def spin(self, seconds):
        """Spin for ``seconds``: a window for a stimulus or for silence, not a wait."""
        self.node.spin_until(lambda: False, timeout=seconds)

    def until(self, condition, timeout=15.0, what='condition'):
        """Spin until ``condition()``; fail with ``what`` if it does not come true in time."""
        assert self.node.spin_until(condition, timeout=timeout), f'timed out waiting for {what}'

    def state(self):
        return self.states[-1] if self.states else {}

    def mode(self):
        return MODES[int(self.state()['mode'])] if self.states else None

    def steady(self, mode, n=5, after=None):
        """
        Whether the last ``n`` states show ``mode`` with unchanging radii, no remap.

        With ``after`` (s, the test node's clock), only states following a command
        stamped at or after it count: a new stick position within the same mode.
        """
        states = self.states if after is None else [
            s for s in self.states if s['command_stamp'] >= after]
        if len(states) < n:
            return False
        last = states[-n:]
        rho = [[s['rho_' + r] for r in ROLES] for s in last]
        return (all(MODES[int(s['mode'])] is mode and not s['remapping'] for s in last)
                and np.ptp(rho, axis=0).max() == 0.0)

    def covers(self, start, seconds):
        """Whether the limb_states since index ``start`` span ``seconds`` of their stamps."""
        stamps = [s[0] for s in self.limbs[start:]]
        return len(stamps) > 1 and max(stamps) - min(stamps) >= seconds

    def record_cycle(self, cycles=1.2):
        """Return (t, theta, phi) arrays of limb_states over ``cycles`` gait periods."""
        start = len(self.limbs)
        self.until(lambda: self.covers(start, cycles * P.period), 15.0 + cycles * P.period,
                   what=f'{cycles} periods of limb_states')
        return unpack(self.limbs[start:])

    def call(self, srv_type, name, request, timeout=10.0):
        client = self.node.create_client(srv_type, name)
        self.until(lambda: client.service_is_ready(), what=f'service {name}')
        future = client.call_async(request)
        self.until(future.done, timeout, what=f'answer of {name}')
        self.node.destroy_client(client)
        return future.result()

    def call_until(self, srv_type, name, request, done, what, timeout=15.0):
        """Call ``name`` again until ``done(response)``; return that response."""
        deadline = time.monotonic() + timeout
        while not done(response := self.call(srv_type, name, request)):
            assert time.monotonic() < deadline, f'timed out waiting for {what}: {response}'
        return response

    def set_params(self, node_name, **values):
        request = SetParameters.Request(parameters=[
            Parameter(n, value=v).to_parameter_msg() for n, v in values.items()])
        return self.call(SetParameters, self.name(f'{node_name}/set_parameters'), request).results

    def get_params(self, node_name, *names):
        response = self.call(GetParameters, self.name(f'{node_name}/get_parameters'),
                             GetParameters.Request(names=list(names)))
        return [parameter_value_to_python(v) for v in response.values]


class Command(dict):
    """Named values of a gait/command message."""

    def __init__(self, mode, rho_left, rho_right, estop=0.0):
        super().__init__(mode=float(MODES.index(mode)), rho_left=rho_left,
                         rho_right=rho_right, estop=estop)


def start_generator(start_node, tmp_path, ns, **overrides):
    return start_node('gait_generator', '-r', f'__ns:={ns}', *params_args(tmp_path, **overrides))


def start_mapper(start_node, tmp_path, ns, **overrides):
    return start_node('joystick_mapper', '-r', f'__ns:={ns}', *params_args(tmp_path, **overrides))


def wait_for_generator(probe):
    probe.until(lambda: probe.states and probe.orientations, what='the gait generator')


# --- judging what arrives --------------------------------------------------------------------
def unpack(samples):
    t = np.array([s[0] for s in samples])
    order = np.argsort(t)
    return (t[order], np.array([s[1] for s in samples])[order],
            np.array([s[2] for s in samples])[order])


def tips_robot(theta, phi):
    """Tip of each physical limb in the robot frame (limb_point, then limb_rotations)."""
    local = k.limb_point(theta, phi, P.limb_length)
    return np.einsum('kij,...kj->...ki', ROT, local)


def contact(t, tips, limb):
    """Return (point, velocity) of ``limb``'s tip where it is lowest (ground contact)."""
    z = tips[1:-1, limb - 1, 2]
    i = int(np.argmin(z)) + 1
    v = (tips[i + 1, limb - 1] - tips[i - 1, limb - 1]) / (t[i + 1] - t[i - 1])
    return tips[i, limb - 1], v


def push(t, tips, limb):
    """
    Return the robot's planar motion (vx, vy, yaw) that ``limb``'s stroke drives.

    At contact the ground holds the tip: the body moves by minus the tip's velocity and
    yaws by minus the tip's moment about the centre.
    """
    p, v = contact(t, tips, limb)
    return -v[0], -v[1], -(p[0] * v[1] - p[1] * v[0])


def sense(theta):
    """Rotation sense of a tip about its limb's own +Z: +1 anti-clockwise, -1 clockwise."""
    return int(np.sign(np.mean(np.diff(np.unwrap(theta)))))


def moving(tips):
    """Which physical limbs' tips move (more than 1 mm) over the record."""
    return [bool(np.ptp(tips[:, j], axis=0).max() > 1e-3) for j in range(4)]


def after_in_flight(commands, mode):
    """Return the modes of ``commands`` after the leading ones of ``mode`` (still in flight)."""
    modes = [MODES[int(c['mode'])] for c in commands]
    while modes and modes[0] is mode:
        modes.pop(0)
    return modes


def assert_continuous(pressures):
    p = np.array(pressures)
    steps = np.abs(np.diff(p, axis=0)).max(axis=1)
    i = int(np.argmax(steps))
    assert steps[i] <= MAX_STEP_PA + 1e-6, (
        f'pressure jump of {steps[i]:.0f} Pa after message {i} of {len(p)}:\n'
        f'{np.round(p[max(i - 2, 0):i + 3] / 1e5, 3)}')


# --- the tests -------------------------------------------------------------------------------
def test_joy_sequence_drives_the_gait(start_node, ros_node, tmp_path, ns):
    """Forward, turn left while moving, in-place right, backward, stop: judged from FK."""
    start_generator(start_node, tmp_path, ns)
    start_mapper(start_node, tmp_path, ns)
    probe = Probe(ros_node, ns)
    wait_for_generator(probe)
    records = {}
    for name, (x, y), mode in (('forward', (0.0, 1.0), Mode.FORWARD),
                               ('left', (0.6, 1.0), Mode.FORWARD),
                               ('right_in_place', (-1.0, 0.0), Mode.TURN_RIGHT),
                               ('backward', (0.0, -1.0), Mode.BACKWARD)):
        switched = ros_node.get_clock().now().nanoseconds * 1e-9
        probe.joy = (joy_axes(x, y), joy_buttons(ENABLE))
        probe.until(lambda: probe.steady(mode, after=switched), what=f'{name}: steady {mode}')
        records[name] = probe.record_cycle()
        assert probe.mode() is mode
    probe.joy = (joy_axes(0.0, 0.0), joy_buttons(ENABLE))
    probe.until(lambda: probe.steady(Mode.STOP) and not any(
        probe.state()['rho_' + r] for r in ROLES), what='stop')
    probe.until(lambda: np.allclose(probe.pressures[-1], P.pressure_offset_bar * 1e5) and
                not probe.limbs[-1][2].any(), what='offset pressures and straight limbs')

    # forward: limbs 3 and 4 stroke backward at contact, mirrored; 1 leans, 2 stays straight
    t, theta, phi = records['forward']
    tips = tips_robot(theta, phi)
    assert moving(tips) == [False, False, True, True]
    assert tips[:, 0, 0].min() > 1e-3                 # CoG shift: body tip toward travel
    assert push(t, tips, 3)[0] > 0 and push(t, tips, 4)[0] > 0
    assert push(t, tips, 3)[2] == pytest.approx(-push(t, tips, 4)[2], rel=0.05)
    assert sense(theta[:, 2]) == 1 and sense(theta[:, 3]) == -1   # paper: 3 anti-, 4 clockwise
    # turning left while moving: the left stroke is shorter, the robot yaws left
    t, theta, phi = records['left']
    tips = tips_robot(theta, phi)
    assert moving(tips)[1:] == [False, True, True]
    stroke = np.ptp(tips[:, 2:, 0], axis=0)
    assert stroke[0] < 0.9 * stroke[1]
    assert push(t, tips, 3)[2] + push(t, tips, 4)[2] > 0
    assert push(t, tips, 3)[0] > 0 and push(t, tips, 4)[0] > 0
    # in place to the right: limbs 2, 3, 4 all yaw the robot clockwise, no net push
    t, theta, phi = records['right_in_place']
    tips = tips_robot(theta, phi)
    assert moving(tips) == [False, True, True, True]
    pushes = np.array([push(t, tips, limb) for limb in (2, 3, 4)])
    assert (pushes[:, 2] < 0).all()
    assert np.linalg.norm(pushes[:, :2].sum(axis=0)) < 0.1 * np.linalg.norm(pushes[:, :2],
                                                                            axis=1).sum()
    assert len({sense(theta[:, j]) for j in (1, 2, 3)}) == 1
    # backward: strokes forward at contact, senses flipped
    t, theta, phi = records['backward']
    tips = tips_robot(theta, phi)
    assert push(t, tips, 3)[0] < 0 and push(t, tips, 4)[0] < 0
    assert sense(theta[:, 2]) == -1 and sense(theta[:, 3]) == 1
    assert_continuous(probe.pressures)


def world_tips(theta, phi, orientation):
    """Return the role tips (body, front, left, right) in the gait frame, (..., 4, 3)."""
    world = tips_robot(theta, phi) @ np.asarray(orientation.rotation).T
    return world[..., [limb - 1 for limb in orientation.limb_of_role], :]


def stamped_pressure_tips(probe, start_p, start_l, orientation):
    """
    Pressures since ``start_p`` through the model as (stamps, role tips in the world).

    Each pressure message is stamped by the limb_states message of the same tick (the
    one whose configuration it equals), since Float64MultiArray carries no header.
    """
    lengths = lengths_from_pressure(np.array(probe.pressures[start_p:]) / 1e5,
                                    P.pressure_gain_bar_per_m,
                                    P.pressure_offset_bar).reshape(-1, 4, 3)
    theta, phi = k.config_from_lengths(lengths, P.muscle_radius)
    phys = tips_robot(theta, phi)
    t, theta_s, phi_s = unpack(probe.limbs[start_l:])
    states = tips_robot(theta_s, phi_s)
    stamps, keep = [], []
    for j, p in enumerate(phys):
        err = np.abs(states - p).max(axis=(1, 2))
        i = int(np.argmin(err))
        if err[i] < 1e-9:
            stamps.append(t[i])
            keep.append(j)
    assert len(keep) >= 0.9 * len(phys) > 0, 'pressures without a matching limb_states'
    return np.array(stamps), world_tips(theta[keep], phi[keep], orientation)


def test_every_orientation_moves_the_robot_like_the_canonical_one(
        start_node, ros_node, tmp_path, ns):
    """
    Remap through all 12 at runtime; world-frame tip paths equal the canonical ones.

    The reference is the model's canonical gait (orientation 0) at the same clock time:
    the same phase, so the same motion of the robot over the ground.
    """
    # a low CoG threshold makes the body limb lean too, and radii small enough that no
    # pressure saturates, so the pressures carry the whole configuration back
    model = {'cog_shift_threshold': 0.03}
    start_generator(start_node, tmp_path, ns, model=model)
    probe = Probe(ros_node, ns)
    wait_for_generator(probe)
    canonical = Gait(P.replace(**model))
    crawl = GaitCommand(Mode.FORWARD, 0.03, 0.05)       # turning left while moving
    spin = GaitCommand(Mode.TURN_LEFT, 0.04, 0.04)
    orients = k.orientations()
    worst = []

    def check(command, index):
        probe.command = Command(command.mode, command.rho_left, command.rho_right)
        probe.until(lambda: probe.orientations[-1]['index'] == index and probe.steady(
            command.mode), what=f'orientation {index} steady')
        assert probe.state()['saturated'] == 0
        start_p, start_l = len(probe.pressures), len(probe.limbs)
        probe.until(lambda: probe.covers(start_l, 1.1 * P.period), 15.0 + P.period,
                    what='1.1 periods of limb_states')
        stamps, tips = stamped_pressure_tips(probe, start_p, start_l, orients[index])
        assert np.ptp(np.remainder(OMEGA * stamps, 2 * np.pi)) > 1.8 * np.pi   # a whole cycle
        expected = np.array([world_tips(out.theta, out.phi, orients[0]) for out in (
            canonical.evaluate(command, t) for t in stamps)])
        worst.append(np.abs(tips - expected).max())

    check(spin, 0)
    check(crawl, 0)
    rho = [probe.state()['rho_' + r] for r in ROLES]
    assert rho[0] > 0.0 and rho[1] == 0.0 and 0.0 < rho[2] < rho[3]  # body leans, 2 straight
    for index in range(1, 12):
        o = orients[index]
        if index % 2:
            response = probe.call(Trigger, probe.name('remap_next'), Trigger.Request())
            assert response.success and f'orientation {index}' in response.message
        else:
            results = probe.set_params('gait_generator', top_limb=o.top_limb,
                                       front_limb=o.front_limb)
            assert all(r.successful for r in results), results
        check(crawl, index)
        assert probe.orientations[-1] == {'index': index, 'top_limb': o.top_limb,
                                          'front_limb': o.front_limb,
                                          'limb_of_role': list(o.limb_of_role)}
    check(spin, 11)
    assert max(worst) < 1e-7, f'world-frame tips differ by up to {max(worst):.3g} m'
    assert probe.get_params('gait_generator', 'top_limb', 'front_limb') == [
        orients[11].top_limb, orients[11].front_limb]
    assert_continuous(probe.pressures)


def test_stale_malformed_estop_and_cmd_vel(start_node, ros_node, tmp_path, ns):
    """Stale joystick and command stop; bad input is refused; e-stop blocks cmd_vel."""
    generator = start_generator(start_node, tmp_path, ns)
    mapper = start_mapper(start_node, tmp_path, ns)
    probe = Probe(ros_node, ns)
    wait_for_generator(probe)
    forward = (joy_axes(0.0, 1.0), joy_buttons(ENABLE))

    # a joystick that falls silent: the mapper commands stop once
    probe.joy = forward
    probe.until(lambda: probe.mode() is Mode.FORWARD, what='forward')
    probe.joy = None
    mark = len(probe.commands)
    probe.until(lambda: len(probe.commands) > mark, what='the stale stop')
    probe.spin(1.0)   # a window for silence: no command after the one stop
    assert after_in_flight(probe.commands[mark:], Mode.FORWARD) == [Mode.STOP]
    probe.until(lambda: probe.steady(Mode.STOP) and not probe.state()['rho_left'],
                what='stopped')
    assert 'no Joy' in mapper.output()

    # the deadman released while the stick stays forward: one stop, then silence
    probe.joy = forward
    probe.until(lambda: probe.mode() is Mode.FORWARD, what='forward again')
    mark = len(probe.commands)
    probe.joy = (joy_axes(0.0, 1.0), joy_buttons())
    probe.until(lambda: after_in_flight(probe.commands[mark:], Mode.FORWARD),
                what='the stop at release')
    probe.spin(1.0)   # a window for silence: no command after the one stop
    assert after_in_flight(probe.commands[mark:], Mode.FORWARD) == [Mode.STOP]
    probe.until(lambda: probe.mode() is Mode.STOP, what='stopped by release')

    # malformed Joy: refused with a throttled warning, the mapper keeps running
    mark = len(probe.commands)
    for axes in ([0.5], [float('nan'), 1.0]):
        probe.joy = (axes, joy_buttons(ENABLE))
        probe.spin(1.0)   # the stimulus: a second of it, longer than joy_timeout
    probe.joy = None
    # nothing but the stale stop: malformed messages do not keep the joystick alive
    assert [MODES[int(c['mode'])] for c in probe.commands[mark:]] in ([], [Mode.STOP])
    probe.until(lambda: 'refused Joy' in mapper.output(), what='the refusal of Joy')
    warnings = mapper.output().count('refused Joy')
    assert 1 <= warnings <= 4, mapper.output()
    probe.joy = forward
    probe.until(lambda: len(probe.commands) > mark and probe.mode() is Mode.FORWARD,
                what='the mapper after malformed Joy')

    # a command that stops arriving brings the gait to stop (the generator's own timeout)
    probe.joy = None
    probe.until(lambda: probe.mode() is Mode.STOP, what='stale joystick stop')
    probe.command = Command(Mode.BACKWARD, 0.08, 0.08)
    probe.until(lambda: probe.mode() is Mode.BACKWARD, what='backward from gait/command')
    mark = len(probe.commands)
    probe.command = None
    probe.until(lambda: probe.steady(Mode.STOP) and not probe.state()['rho_left'],
                what='stop after command_timeout')
    assert all(MODES[int(c['mode'])] is Mode.BACKWARD for c in probe.commands[mark:])

    # malformed gait/command and cmd_vel: refused, the generator keeps running
    bad = [(['mode', 'rho_left', 'rho_right'], [1.0, float('nan'), 0.1]),
           (['mode', 'rho_left', 'rho_right'], [9.0, 0.1, 0.1]),
           (['speed'], [1.0])]
    for names, values in bad:
        probe.cmd_pub.publish(JointState(name=names, position=values))
    probe.twist = (float('nan'), 0.0)
    probe.until(lambda: 'refused gait/command' in generator.output() and
                'refused cmd_vel' in generator.output(), what='the refusals')
    probe.twist = None
    mark = len(probe.states)
    probe.until(lambda: len(probe.states) > mark + 10, what='the generator still running')
    assert probe.mode() is Mode.STOP

    # e-stop: latched in the mapper and the generator; cmd_vel cannot drive meanwhile;
    # the driver's estop topic gets true
    estops = []
    ros_node.create_subscription(Bool, f'{ns}/estop', estops.append, 10)
    probe.joy = forward
    probe.until(lambda: probe.mode() is Mode.FORWARD, what='forward before e-stop')
    probe.joy = (joy_axes(0.0, 1.0), joy_buttons(ENABLE, ESTOP))
    probe.until(lambda: probe.state().get('estop') == 1.0 and probe.mode() is Mode.STOP,
                what='e-stop')
    probe.until(lambda: estops, what='estop on the driver topic')
    assert [m.data for m in estops] == [True]
    probe.joy = (joy_axes(0.0, 1.0), joy_buttons())        # button up, stick still forward
    probe.twist = (0.05, 0.0)
    probe.until(lambda: 'e-stop held' in generator.output(), what='cmd_vel held by e-stop')
    probe.spin(1.0)   # the stimulus: a second of cmd_vel, which must not drive
    assert probe.state()['estop'] == 1.0 and probe.mode() is Mode.STOP
    probe.joy = (joy_axes(0.0, 0.0), joy_buttons())        # centred: released
    probe.until(lambda: probe.state()['estop'] == 0.0, what='e-stop released')
    probe.until(lambda: probe.mode() is Mode.FORWARD, what='cmd_vel (TwistStamped) forward')
    probe.twist = (0.0, -0.3)
    probe.until(lambda: probe.mode() is Mode.TURN_RIGHT, what='cmd_vel turn right')
    probe.twist = None
    probe.until(lambda: probe.mode() is Mode.STOP, what='stop after cmd_vel went stale')
    assert_continuous(probe.pressures)


def test_radius_beyond_rho_max_and_overflowing_cmd_vel_are_refused(
        start_node, ros_node, tmp_path, ns):
    """A rho of 5.0 is refused as a negative one (it was limited); so is an inf cmd_vel."""
    generator = start_generator(start_node, tmp_path, ns)
    probe = Probe(ros_node, ns)
    wait_for_generator(probe)
    for command, twist, refusal in (
            (Command(Mode.FORWARD, 5.0, 0.05), None,
             'refused gait/command: rho_left 5 m beyond rho_max 0.12 m'),
            (Command(Mode.FORWARD, -0.05, 0.05), None,
             'refused gait/command: GaitCommand.rho_left must be finite and >= 0'),
            (None, (1e308, 0.0),             # / cmd_vel_max_linear overflows to inf
             'refused cmd_vel: non-finite velocity')):
        probe.command, probe.twist = command, twist
        probe.until(lambda: refusal in generator.output(), what=refusal)
    probe.command = probe.twist = None
    assert all(MODES[int(s['mode'])] is Mode.STOP and s['rho_left'] == 0.0
               for s in probe.states), 'a refused command moved the gait'
    probe.command = Command(Mode.FORWARD, P.rho_max, P.rho_max)   # the cap itself is fine
    probe.until(lambda: probe.mode() is Mode.FORWARD and
                probe.state()['rho_left'] == P.rho_max, what='forward at rho_max')


def test_namespace_remapped_joystick_and_buttons(start_node, ros_node, tmp_path):
    """The graph under /robot1 with the joystick on a remapped topic; the remap buttons work."""
    ns = ['-r', '__ns:=/robot1']
    gen = params_args(tmp_path, generator={'self_correct_duration': 1.0})
    start_node('gait_generator', *ns, *gen)
    start_node('joystick_mapper', *ns, '-r', 'joy:=teleop/joy',
               *params_args(tmp_path, mapper={'joy_timeout': 0.7}))
    probe = Probe(ros_node, ns='/robot1', joy_topic='teleop/joy')
    wait_for_generator(probe)
    # every value of config/teleop.yaml is a declared parameter, applied under /robot1,
    # and the later override file wins
    teleop = yaml.safe_load((CONFIG / 'teleop.yaml').read_text())
    for node, changed in (('joystick_mapper', {'joy_timeout': 0.7}),
                          ('gait_generator', {'self_correct_duration': 1.0})):
        values = dict(teleop[f'/**/{node}']['ros__parameters'], **changed)
        got = probe.get_params(node, *values)
        assert dict(zip(values, got)) == values
    probe.joy = (joy_axes(0.0, 1.0), joy_buttons(ENABLE))
    probe.until(lambda: probe.mode() is Mode.FORWARD, what='forward under /robot1')
    assert len(probe.pressures) > 0 and probe.commands

    def press(button, until, what):
        probe.joy = (joy_axes(0.0, 0.0), joy_buttons(ENABLE, button))
        probe.until(until, what=what)
        probe.joy = (joy_axes(0.0, 0.0), joy_buttons(ENABLE))

    # "this limb is on top": limb 3's button; the heading (front limb 2) is kept
    press(PAD['top_limb_buttons'][2], lambda: probe.orientations[-1]['top_limb'] == 3,
          'top limb 3 by button')
    assert probe.orientations[-1]['front_limb'] == 2
    index = probe.orientations[-1]['index']
    press(PAD['remap_next_button'], lambda: probe.orientations[-1]['index'] == index + 1,
          'next orientation by button')
    # top limb 2 while limb 2 is in front: the node picks a new heading itself
    front = probe.orientations[-1]['front_limb']
    results = probe.set_params('gait_generator', top_limb=front)
    assert results[0].successful
    probe.until(lambda: probe.orientations[-1]['top_limb'] == front, what='top limb = front')
    assert probe.orientations[-1]['front_limb'] != front
    results = probe.set_params('gait_generator', front_limb=probe.orientations[-1]['top_limb'])
    assert not results[0].successful and 'differ' in results[0].reason
    results = probe.set_params('gait_generator', top_limb=7)
    assert not results[0].successful
    results = probe.set_params('gait_generator', top_limb='two')
    assert not results[0].successful
    # self-correction without an IMU: turns right for self_correct_duration, then stops
    press(PAD['self_correct_button'], lambda: probe.state().get('self_correcting') == 1.0,
          'self-correction by button')
    probe.until(lambda: probe.mode() is Mode.TURN_RIGHT, what='self-correction turn')
    probe.until(lambda: probe.state()['self_correcting'] == 0.0 and probe.mode() is Mode.STOP,
                what='self-correction end')
    assert_continuous(probe.pressures)


def toppled(roll, orientation):
    """Accelerometer reading [m/s^2] with ``orientation``'s body limb rolled by ``roll``."""
    up_gait = k.rot_x(roll).T @ np.array([0.0, 0.0, 1.0])
    return 9.81 * np.asarray(orientation.rotation).T @ up_gait


def test_imu_orientation_with_hysteresis_and_self_correction(
        start_node, ros_node, tmp_path, ns):
    """Self-correction follows the IMU; auto_orientation remaps after a lasting topple only."""
    generator = start_generator(start_node, tmp_path, ns, generator={
        'cmd_vel_stamped': False, 'imu_hold': 0.3, 'self_correct_timeout': 20.0,
        'self_correct_method': 'turn'})   # the paper's turn (the tumble: test_twin_graph)
    probe = Probe(ros_node, ns, twist=Twist)
    wait_for_generator(probe)
    orients = k.orientations()
    axes = k.limb_axes()

    # plain Twist on cmd_vel when cmd_vel_stamped is false
    probe.twist = (0.0, 0.3)
    probe.until(lambda: probe.mode() is Mode.TURN_LEFT, what='Twist turn left')
    probe.twist = None
    probe.until(lambda: probe.mode() is Mode.STOP, what='stop after Twist')

    # upright: asked until the IMU has arrived (a call before it starts a timed turn,
    # which the next call, upright, ends)
    probe.imu = 9.81 * axes[0]
    response = probe.call_until(Trigger, probe.name('self_correct'), Trigger.Request(),
                                lambda r: r.message == 'already upright', 'the IMU upright')
    assert response.success
    # toppled to the left: the correction turns right until the IMU says upright; asked
    # until the filtered IMU leaves upright ('already upright' changes nothing)
    probe.imu = toppled(-1.0, orients[0])
    response = probe.call_until(Trigger, probe.name('self_correct'), Trigger.Request(),
                                lambda r: r.message != 'already upright', 'the IMU toppled')
    assert response.success and 'turn_right until upright' in response.message, \
        response.message
    probe.until(lambda: probe.mode() is Mode.TURN_RIGHT and probe.state()['self_correcting'],
                what='correction turning right')
    probe.spin(0.5)   # a window: the correction goes on while the IMU says toppled
    assert probe.state()['self_correcting'] == 1.0
    probe.imu = toppled(-0.1, orients[0])
    probe.until(lambda: probe.state()['self_correcting'] == 0.0, what='correction done')
    probe.until(lambda: probe.mode() is Mode.STOP, what='stop after correction')
    # malformed IMU samples are refused with a warning and change nothing: the generator
    # keeps stepping in its orientation, auto_orientation (on) does not act on them, and
    # they do not reach the filter (a NaN would stay in it: no topple would remap below)
    assert probe.set_params('gait_generator', auto_orientation=True)[0].successful
    before = probe.orientations[-1]
    for bad in ((float('nan'), 0.0, 9.8), (0.0, 0.0, 0.0), (1e308, 1e308, 0.0)):
        refused = generator.output().count('refused imu')
        probe.imu = bad
        probe.until(lambda: generator.output().count('refused imu') > refused,
                    what=f'the refusal of the IMU sample {bad}')
    mark = len(probe.states)
    probe.until(lambda: len(probe.states) > mark + 10, what='the generator after bad IMU')
    assert probe.orientations[-1] == before and probe.mode() is Mode.STOP
    assert not probe.state()['self_correcting'] and not probe.state()['remapping']

    # auto orientation: a lasting topple onto limb 3 makes limb 3 the body limb
    probe.imu = 9.81 * axes[2]
    probe.until(lambda: probe.orientations[-1]['top_limb'] == 3, what='auto remap to limb 3')
    # shaking on the edge between limbs 3 and 4 does not flap
    rng = np.random.default_rng(7)
    edge = (axes[2] + axes[3]) / np.linalg.norm(axes[2] + axes[3])
    mark = len(probe.orientations)
    for i in range(75):
        probe.imu = 9.81 * (edge + 0.15 * (axes[2] - axes[3]) * math.sin(i) +
                            0.2 * rng.normal(size=3))
        probe.spin(0.02)   # the stimulus: one shaken sample a tick
    assert len(probe.orientations) == mark and probe.state()['requested_orientation'] == \
        probe.orientations[-1]['index']
    probe.imu = 9.81 * axes[3]
    probe.until(lambda: probe.orientations[-1]['top_limb'] == 4, what='auto remap to limb 4')
    assert_continuous(probe.pressures)


def test_gait_command_layout_is_the_documented_one(start_node, ros_node, tmp_path, ns):
    """The mapper's gait/command: the named values and stamps its page documents."""
    start_mapper(start_node, tmp_path, ns)
    probe = Probe(ros_node, ns)
    raw = []
    ros_node.create_subscription(JointState, f'{ns}/gait/command', raw.append, 10)
    probe.joy = (joy_axes(0.6, 1.0), joy_buttons(ENABLE))
    probe.until(lambda: raw, what='a gait/command')
    msg = raw[-1]
    assert list(msg.name) == list(COMMAND_NAMES)
    values = dict(zip(msg.name, msg.position))
    assert MODES[int(values['mode'])] is Mode.FORWARD
    assert values['sigma_x'] == pytest.approx(-0.6 * P.sigma_max)
    assert values['sigma_y'] == pytest.approx(P.sigma_max)
    assert values['rho_left'] < values['rho_right'] <= P.rho_max
    assert msg.header.stamp.sec > 0


@pytest.mark.parametrize('executor', ('events', 'single'))
def test_sim_time_drives_the_timer_and_the_phase(start_node, ros_node, tmp_path, ns, executor):
    """With use_sim_time the gait steps on /clock and its phase is that of the sim time."""
    start_node('gait_generator', '-r', f'__ns:={ns}', '-r', f'/clock:={ns}/clock',
               *params_args(tmp_path), '-p', 'use_sim_time:=true', '-p', f'executor:={executor}')
    probe = Probe(ros_node, ns)
    clock_pub = ros_node.create_publisher(Clock, f'{ns}/clock', 10)
    sim = {'t': 1000.0}

    def tick():                      # sim time at half the wall rate, 5 ms a message
        sim['t'] += 0.005
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = int(sim['t']), int(round(sim['t'] % 1 * 1e9))
        clock_pub.publish(msg)
    ros_node.create_timer(0.01, tick)
    command = GaitCommand(Mode.FORWARD, 0.05, 0.05)
    probe.command = Command(command.mode, command.rho_left, command.rho_right)
    probe.until(lambda: probe.steady(Mode.FORWARD), what='forward on sim time')
    start = len(probe.limbs)
    probe.until(lambda: len(probe.limbs) - start >= 50, what='50 limb_states on sim time')
    t, theta, phi = unpack(probe.limbs[start:])
    assert 1000.0 < t[0] and t[-1] < sim['t'] + 1e-6          # stamps are sim time
    assert np.median(np.diff(t)) == pytest.approx(0.01, abs=1e-3)   # 100 Hz of sim time
    model = Gait(P)
    expected = [model.evaluate(command, ti) for ti in t]
    # theta = +pi and -pi are the same plane; rounding may land a sample on either side
    assert np.allclose(k.wrap_angle(theta - [e.theta for e in expected]), 0.0, atol=1e-9)
    assert np.allclose(phi, [e.phi for e in expected], atol=1e-12)
