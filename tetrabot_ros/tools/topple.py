"""
The topple story in the twin, no ROS: fall off a ledge, remap from the IMU, self-correct.

The paper's topple experiment (Sec. V-E, VI): the robot crawls off an elevated floor,
lands on another limb and either goes on in its new orientation (the remap) or turns
back onto limb 1 (the self-correction, Sec. V-F). Both are driven through
:class:`~tetrabot_ros.core.generator.Generator`, the whole ``gait_generator`` node
without rclpy, as ``tetrabot offline`` drives it (here in tools/: sim/ does not import
core/). Every control tick the twin's IMU acceleration (with gravity) goes to
:meth:`Generator.on_imu` (its ``auto_orientation``: the UpTracker's filter, hysteresis
and hold), an orientation it asks for is requested as the node requests it, the
command is offered as ``gait/command`` would offer it, and the 12 pressures of
:meth:`Generator.step` go into the twin. ``config`` is a
:class:`~tetrabot_ros.core.generator.GeneratorConfig` (the node's parameters;
:func:`default_config` has the defaults of its table, tetrabot_ros/ros/parameters.py).

Frames: the *heading* of an orientation is its gait frame's +X (the front role, the
direction ``forward`` moves) seen in the world and projected on the floor;
:func:`run_topple` measures the motion after the remap along the heading the new
orientation has at the start of that motion (+x ahead, +y to its left).
"""

from dataclasses import dataclass, field, replace
import math

import numpy as np

from ..core.commands import MalformedInput, TeleopCommand
from ..core.generator import Generator, GeneratorConfig
from ..model.gait import GaitCommand, Mode
from ..model.kinematics import limb_axes, orientation_for
from ..ros.parameters import GAIT_GENERATOR

#: upright() below this is a fall: limb 1 more than 60 degrees from up.
FELL_UPRIGHT = 0.5


def default_config():
    """Return the gait_generator's configuration with its parameters' defaults."""
    return GeneratorConfig.from_parameters({row.name: row.default for row in GAIT_GENERATOR})


@dataclass
class Phase:
    """One commanded phase: hub path in the world, upright and the top limb per tick."""

    name: str
    t: list = field(default_factory=list)          # s, twin time
    xyz: list = field(default_factory=list)        # hub position, world [m]
    upright: list = field(default_factory=list)    # cos(limb 1, up)
    top_limb: list = field(default_factory=list)   # ground truth: the limb nearest up
    requested: list = field(default_factory=list)  # the generator's requested top limb


@dataclass
class Topple:
    """What :func:`run_topple` measured; see :meth:`numbers`."""

    fell: bool
    t_fall: float               # s of crawling until upright < FELL_UPRIGHT (nan if never)
    top_limb: int               # ground truth after the settle
    picked_limb: int            # the generator's top limb after the settle (auto_orientation)
    rest_speed: float           # hub speed at the end of the settle [m/s]
    rest_spin: float            # hub angular speed then [rad/s]
    up_cos: float               # cos(picked limb, world up) after the settle
    forward: tuple              # (dx, dy) [m] after the remap, in the new heading frame
    forward_yaw: float          # rad turned in that time
    forward_upright: float      # cos(picked limb, up) at the end
    front_limb: int             # the front limb of the orientation forward ran in
    heading: tuple              # that orientation's heading, world floor (x, y), at its start
    phases: list
    messages: list

    def numbers(self):
        """Return the measured numbers as a JSON-friendly dict."""
        return {
            'fell': self.fell, 't_fall_s': self.t_fall, 'top_limb': self.top_limb,
            'picked_limb': self.picked_limb, 'rest_speed_m_s': self.rest_speed,
            'rest_spin_rad_s': self.rest_spin, 'up_cos': self.up_cos,
            'forward_dx_m': self.forward[0], 'forward_dy_m': self.forward[1],
            'forward_yaw_rad': self.forward_yaw, 'forward_up_cos': self.forward_upright,
            'front_limb': self.front_limb, 'heading_x': self.heading[0],
            'heading_y': self.heading[1],
        }


@dataclass
class Correction:
    """What :func:`run_self_correction` measured; see :meth:`numbers`."""

    fell: bool
    upright_before: float       # twin.upright() when the correction started
    upright_after: float        # at the end of the correction and a settle
    upright_max: float          # the highest upright() during the correction
    result: str                 # its own: the turn's ('upright', 'timed out'), the tumble's
    seconds: float              # how long the correction ran [s]
    turn: str                   # the direction it chose
    yaw: float                  # rad the hub turned about world up meanwhile
    phases: list
    messages: list

    @property
    def righted(self):
        """Return whether limb 1 is up again (the turn's or the tumble's own word)."""
        return self.result == 'upright' or self.result.startswith('done')

    def numbers(self):
        """Return the measured numbers as a JSON-friendly dict."""
        return {
            'fell': self.fell, 'upright_before': self.upright_before,
            'upright_after': self.upright_after, 'upright_max': self.upright_max,
            'result': self.result, 'seconds': self.seconds, 'turn': self.turn,
            'yaw_rad': self.yaw, 'righted': self.righted,
        }


def true_top_limb(twin):
    """Return the limb (1..4) whose axis is nearest world up, from the twin's ground truth."""
    R = twin.pose()[1]
    return int(np.argmax((R @ limb_axes().T)[2])) + 1


def heading(twin, orientation):
    """Return the unit floor direction of ``orientation``'s gait +X in the world, (2,)."""
    x = twin.pose()[1] @ np.asarray(orientation.rotation).T @ np.array([1.0, 0.0, 0.0])
    h = x[:2] / np.linalg.norm(x[:2])
    return h


class _Driver:
    """The generator and the twin, stepped together at the control tick."""

    def __init__(self, twin, config, on_tick=None):
        self.twin = twin
        self.on_tick = on_tick
        self.messages = []
        self.gen = Generator(twin.params, config, self.messages.append)
        self.tick = twin.params.tick
        self.k = 0
        self.command = TeleopCommand()

    @property
    def t(self):
        return self.k * self.tick

    def step(self):
        """Hand the generator the IMU and the command, step it, run the twin one tick."""
        gen, t = self.gen, self.t
        try:
            asked = gen.on_imu(self.twin.imu()[0], t)
        except MalformedInput:      # free fall: no usable gravity; the node drops it too
            asked = None
        if asked is not None:
            gen.request(asked)
        gen.offer(self.command, 'joy', t)
        out = gen.step(t)
        self.twin.command(out.gait.pressures)
        self.twin.advance(self.tick)
        self.k += 1
        if self.on_tick is not None:
            self.on_tick(self.twin, self.k)

    def run(self, name, command, seconds, until=None):
        """Run ``command`` for ``seconds`` or until ``until(twin)``; return the Phase."""
        self.command = TeleopCommand(gait=command)
        phase = Phase(name)
        for _ in range(int(round(seconds / self.tick))):
            self.step()
            phase.t.append(self.twin.t)
            phase.xyz.append(self.twin.pose()[0])
            phase.upright.append(self.twin.upright())
            phase.top_limb.append(true_top_limb(self.twin))
            phase.requested.append(self.gen.requested.top_limb)
            if until is not None and until(self.twin):
                break
        return phase


def _fall(driver, rho, crawl_s, settle_s):
    """Settle, crawl forward until the robot falls (or ``crawl_s``), stop and settle."""
    rest = GaitCommand(Mode.STOP)
    phases = [driver.run('settle', rest, 1.0)]
    crawl = driver.run('crawl', GaitCommand(Mode.FORWARD, rho, rho), crawl_s,
                       until=lambda twin: twin.upright() < FELL_UPRIGHT)
    phases.append(crawl)
    fell = crawl.upright[-1] < FELL_UPRIGHT
    t_fall = crawl.t[-1] - crawl.t[0] if fell else math.nan
    phases.append(driver.run('landed', rest, settle_s))
    return fell, t_fall, phases


def run_topple(twin, config, rho=0.08, crawl_s=20.0, settle_s=8.0, forward_s=5.0,
               toward=None, on_tick=None):
    """
    Return the :class:`Topple` of the remap story in ``twin`` (a ledge scene).

    Crawl forward at ``rho`` until the robot falls (upright() < FELL_UPRIGHT), stop and
    let it settle ``settle_s`` with ``auto_orientation`` on (forced here) so the
    generator picks the new top limb from the IMU and remaps (keeping the front limb,
    its rule), then go forward for ``forward_s`` and measure the motion in the new
    heading frame. With ``toward`` (a world floor direction (x, y)) the operator first
    sets ``front_limb`` to the lower limb whose heading is nearest it, as
    ``ros2 param set /gait_generator front_limb N`` does (:meth:`Generator.configure`).
    ``on_tick(twin, k)`` is called after each tick.
    """
    driver = _Driver(twin, replace(config, auto_orientation=True), on_tick)
    fell, t_fall, phases = _fall(driver, rho, crawl_s, settle_s)
    gen = driver.gen
    speed = float(np.linalg.norm(twin.velocity()[0]))
    spin = float(np.linalg.norm(twin.velocity()[1]))
    picked = gen.requested.top_limb
    if toward is not None:
        front = max((k for k in (1, 2, 3, 4) if k != picked),
                    key=lambda k: float(heading(twin, orientation_for(picked, k)) @ toward))
        gen.configure({'front_limb': front})
        phases.append(driver.run('front', GaitCommand(Mode.STOP), 1.0))
    up_cos = float((twin.pose()[1] @ limb_axes()[picked - 1])[2])
    top = true_top_limb(twin)
    h = heading(twin, gen.gait.orientation)
    start, yaw0 = twin.pose()[0][:2], math.atan2(h[1], h[0])
    phases.append(driver.run('forward', GaitCommand(Mode.FORWARD, rho, rho), forward_s))
    d = twin.pose()[0][:2] - start
    h1 = heading(twin, gen.gait.orientation)
    turned = math.atan2(h1[1], h1[0]) - yaw0
    return Topple(
        fell, t_fall, top, picked, speed, spin, up_cos,
        (float(d @ h), float(h[0] * d[1] - h[1] * d[0])),
        (turned + math.pi) % (2.0 * math.pi) - math.pi,
        float((twin.pose()[1] @ limb_axes()[picked - 1])[2]), gen.gait.orientation.front_limb,
        (float(h[0]), float(h[1])), phases, driver.messages)


def run_self_correction(twin, config, rho=0.08, crawl_s=20.0, settle_s=8.0, on_tick=None):
    """
    Return the :class:`Correction` of the righting story in ``twin`` (a ledge scene).

    As the paper's operator does (Sec. VI): no remap (``auto_orientation`` off, limb 1
    stays the body limb), crawl off the ledge, settle, then start the Sec. V-F
    self-correction (:meth:`Generator.self_correct`, ``config``'s method: a tumble onto
    limb 1, or Sec. V-F's turn in place toward the side away from the topple until limb
    1 is up or ``self_correct_timeout``), then settle. ``on_tick(twin, k)`` is called
    after each tick.
    """
    driver = _Driver(twin, replace(config, auto_orientation=False), on_tick)
    fell, _, phases = _fall(driver, rho, crawl_s, settle_s)
    before = twin.upright()
    yaw0 = twin.yaw()
    gen = driver.gen
    _, message = gen.self_correct(driver.t)
    manoeuvre = gen.manoeuvre
    rest = GaitCommand(Mode.STOP)
    t0 = driver.t
    limit = config.self_correct_timeout if config.self_correct_method == 'turn' else \
        config.self_correct_attempts * (config.tumble_timeout + 10.0)
    correcting = driver.run('self-correction', rest, limit + 1.0,
                            until=lambda twin: gen.manoeuvre is None)
    seconds = driver.t - t0
    phases.append(correcting)
    phases.append(driver.run('after', rest, settle_s))
    turn = 'none'
    if manoeuvre is gen.correction and gen.correction.turn:
        turn = gen.correction.turn.value
    elif manoeuvre is gen.tumbler:
        turn = 'tumble'
    yaw = (twin.yaw() - yaw0 + math.pi) % (2.0 * math.pi) - math.pi
    return Correction(fell, before, twin.upright(), max(correcting.upright),
                      message if manoeuvre is None else manoeuvre.result,
                      seconds, turn, yaw, phases, driver.messages)
