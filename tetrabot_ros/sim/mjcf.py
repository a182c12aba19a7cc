"""
The twin's MJCF: four hinge-chain limbs on a hub, a floor and scene boxes.

Each limb is placed as corrected eq (9) places it (``kinematics.limb_rotations``) and
cut into ``segments`` equal pieces of a capsule of ``limb_diameter``; the joints sit at
the segment midpoints (half a segment at each end), each a pair of hinges about the
segment's x then y axis. A limb of constant bend (theta, phi) turns every joint by
R_Z(theta) R_Y(phi / N) R_Z(-theta) (eq 3 over one N-th of the limb); the hinge pair
gives that joint's axis direction exactly (:func:`hinge_angles`), which puts the tip
on the PCC arc of eqs (4)-(6) to well under a millimetre.

Robot geoms collide with the world (floor, boxes) only, not with each other.
"""

from dataclasses import dataclass
import math

import numpy as np

from ..model.kinematics import limb_rotations

#: The paper's stereo camera: 60 mm baseline, on the top limb's tip.
STEREO_BASELINE = 0.060
#: The floor plane's rendering grid [m] (MuJoCo draws a plane as quads of this size; no
#: effect on contact). 0.1 m made llvmpipe spend 3/4 of a stereo frame on 160 000 quads.
FLOOR_GRID = 0.5
#: Standard gravity [m/s^2], MuJoCo's default.
GRAVITY = 9.81


@dataclass(frozen=True)
class TwinParams:
    """
    The twin's physical parameters; the README's "Digital twin" section states them.

    Joint stiffness per hinge is ``stiffness_vented + stiffness_per_bar * mean P`` of
    the limb (its common-mode pressure, bar) in N m/rad, damping ``damping`` in
    N m s/rad. A floor tilted by ``floor_tilt`` [rad], downhill toward the azimuth
    ``floor_tilt_direction`` [rad from +X], is modelled by tilting gravity toward that side
    (:func:`gravity`): the world frame stays the floor's, so the hub path is measured
    along the floor and the boxes of a scene tilt with it.
    """

    segments: int = 8
    limb_diameter: float = 0.040      # m
    limb_mass: float = 0.15           # kg per limb
    total_mass: float = 0.65          # kg, the hub is the rest
    hub_radius: float = 0.03          # m
    friction: float = 1.0             # sliding friction, robot and floor (friction tape)
    timestep: float = 0.001           # s
    servo_period: float = 0.01        # s, how often the hinge targets follow the regulators
    stiffness_vented: float = 0.05    # N m/rad per hinge at 0 bar: a vented limb is floppy
    stiffness_per_bar: float = 8.0    # N m/rad per hinge per bar of common-mode pressure
    damping: float = 0.05             # N m s/rad per hinge
    armature: float = 2e-4            # kg m^2 per hinge (numerical stability at 1 ms)
    hinge_range: float = 0.6          # rad, each hinge's limit
    floor_tilt: float = 0.0           # rad, the floor's slope (0: level)
    floor_tilt_direction: float = 0.0  # rad, the downhill azimuth in the floor plane
    #: MuJoCo's frictional-to-normal constraint impedance ratio: at its default of 1 the
    #: soft friction let a robot at rest creep down a 3 deg slope at up to 1 mm/s with
    #: friction 1.05 (Coulomb friction holds it: tan 3 deg = 0.05); 10 holds it.
    impratio: float = 10.0

    def __post_init__(self):
        """Check the values; raise ValueError naming the one to fix."""
        if not isinstance(self.segments, int) or self.segments < 8:
            raise ValueError(f'segments must be an integer >= 8, got {self.segments!r}')
        for name in ('limb_diameter', 'limb_mass', 'hub_radius', 'timestep', 'servo_period',
                     'armature', 'hinge_range', 'impratio'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f'{name} must be a finite number > 0, got {v!r}')
        for name in ('friction', 'stiffness_vented', 'stiffness_per_bar', 'damping'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f'{name} must be a finite number >= 0, got {v!r}')
        if not (math.isfinite(self.floor_tilt) and 0.0 <= self.floor_tilt < math.pi / 2.0):
            raise ValueError(f'floor_tilt must be in [0, pi/2) rad, got {self.floor_tilt!r}')
        if not math.isfinite(self.floor_tilt_direction):
            raise ValueError('floor_tilt_direction must be a finite number [rad], got '
                             f'{self.floor_tilt_direction!r}')
        if not self.total_mass > 4.0 * self.limb_mass:
            raise ValueError(f'total_mass {self.total_mass} kg must exceed 4 limbs of '
                             f'{self.limb_mass} kg (the hub has the rest)')


def gravity(tp, g=GRAVITY):
    """
    Return the gravity vector [m/s^2] in the floor's frame for the floor tilt of ``tp``.

    A floor sloping down by ``floor_tilt`` toward azimuth ``floor_tilt_direction`` is, in
    its own frame, level floor under gravity tilted by that angle toward that azimuth.
    """
    a, d = tp.floor_tilt, tp.floor_tilt_direction
    return (g * math.sin(a) * math.cos(d), g * math.sin(a) * math.sin(d), -g * math.cos(a))


def hinge_angles(theta, phi, segments):
    """
    Return the x and y hinge angles of a limb bent to (theta, phi), each shape (..., N).

    The PCC arc turns each joint by J = R_Z(theta) R_Y(phi / N) R_Z(-theta) (eq 3 over
    one N-th of the limb), so segment i's ideal frame is J^i. A hinge pair R_X R_Y
    cannot twist, so joint i is solved in the frame the chain actually reached: its
    angles turn the segment axis onto J^i's axis exactly. The tip, a sum of segment
    axes, is then that of the ideal chain. ``theta`` and ``phi`` broadcast.
    """
    theta, phi = np.broadcast_arrays(np.asarray(theta, dtype=float),
                                     np.asarray(phi, dtype=float))
    ax = np.empty(theta.shape + (segments,))
    ay = np.empty_like(ax)
    rows_x, rows_y = ax.reshape(-1, segments), ay.reshape(-1, segments)
    for k, (th, ph) in enumerate(zip(theta.ravel().tolist(), phi.ravel().tolist())):
        rows_x[k], rows_y[k] = _chain(th, ph / segments, segments)
    return ax, ay


def _chain(theta, a, segments):
    """
    Return the lists of x and y hinge angles of one limb, joint turn ``a`` = phi / N.

    Scalar arithmetic: the twin calls this every servo period for four limbs, where
    numpy's per-call cost on 3-vectors would dominate. The reached frame (columns
    x, y, z) is carried as nine floats and turned by R_X(ax) R_Y(ay) in closed form.
    """
    ct, st = math.cos(theta), math.sin(theta)
    x0, x1, x2, y0, y1, y2, z0, z1, z2 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    ax, ay = [], []
    for i in range(1, segments + 1):
        sa = math.sin(i * a)
        w0, w1, w2 = ct * sa, st * sa, math.cos(i * a)         # z axis of J^i
        lx = min(1.0, max(-1.0, x0 * w0 + x1 * w1 + x2 * w2))  # in the reached frame
        ly = y0 * w0 + y1 * w1 + y2 * w2
        lz = z0 * w0 + z1 * w1 + z2 * w2
        ax.append(math.atan2(-ly, lz))
        ay.append(math.asin(lx))
        rho = math.hypot(ly, lz)
        c, s = (lz / rho, -ly / rho) if rho > 0.0 else (1.0, 0.0)     # cos, sin of ax
        cb = math.sqrt(1.0 - lx * lx)                                  # cos ay; sin ay = lx
        y0, y1, y2, z0, z1, z2 = (c * y0 + s * z0, c * y1 + s * z1, c * y2 + s * z2,
                                  c * z0 - s * y0, c * z1 - s * y1, c * z2 - s * y2)
        x0, x1, x2, z0, z1, z2 = (cb * x0 - lx * z0, cb * x1 - lx * z1, cb * x2 - lx * z2,
                                  lx * x0 + cb * z0, lx * x1 + cb * z1, lx * x2 + cb * z2)
    return ax, ay


def _quat(R):
    """Return the MuJoCo quaternion (w, x, y, z) of rotation matrix ``R``."""
    w = math.sqrt(max(0.0, 1.0 + R[0, 0] + R[1, 1] + R[2, 2])) / 2.0
    x = math.copysign(math.sqrt(max(0.0, 1.0 + R[0, 0] - R[1, 1] - R[2, 2])) / 2.0,
                      R[2, 1] - R[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1.0 - R[0, 0] + R[1, 1] - R[2, 2])) / 2.0,
                      R[0, 2] - R[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1.0 - R[0, 0] - R[1, 1] + R[2, 2])) / 2.0,
                      R[1, 0] - R[0, 1])
    return w, x, y, z


def _f(*values):
    return ' '.join(f'{v:.9g}' for v in values)


def _limb(k, L, tp):
    """Return the MJCF of limb ``k`` (1..4): base piece, then N jointed segments."""
    n, h, rad = tp.segments, L / tp.segments, tp.limb_diameter / 2.0
    density_mass = tp.limb_mass / L                       # kg per metre of limb
    geom = 'contype="1" conaffinity="2" condim="3"'
    parts = [f'<body name="limb{k}" quat="{_f(*_quat(limb_rotations()[k - 1]))}">',
             f'<geom type="capsule" fromto="0 0 0 0 0 {_f(h / 2)}" size="{_f(rad)}" '
             f'mass="{_f(density_mass * h / 2)}" {geom}/>']
    for i in range(1, n + 1):
        length = h if i < n else h / 2.0
        offset = h / 2.0 if i == 1 else h
        parts.append(f'<body name="limb{k}_seg{i}" pos="0 0 {_f(offset)}">')
        parts.append(f'<joint name="limb{k}_j{i}x" type="hinge" axis="1 0 0"/>')
        parts.append(f'<joint name="limb{k}_j{i}y" type="hinge" axis="0 1 0"/>')
        parts.append(f'<geom type="capsule" fromto="0 0 0 0 0 {_f(length)}" size="{_f(rad)}" '
                     f'mass="{_f(density_mass * length)}" {geom}/>')
    parts.append(f'<site name="limb{k}_tip" pos="0 0 {_f(h / 2.0)}" size="0.005"/>')
    if k == 1:      # the stereo camera on the top limb's tip, looking along +X
        for eye, y in (('left', STEREO_BASELINE / 2.0), ('right', -STEREO_BASELINE / 2.0)):
            parts.append(f'<camera name="stereo_{eye}" pos="0 {_f(y)} {_f(h / 2.0 + rad)}" '
                         'xyaxes="0 -1 0 0 0 1" fovy="60"/>')
    parts.extend('</body>' for _ in range(n + 1))
    return '\n'.join(parts)


def build_mjcf(limb_length, twin=None, scene=None, start_height=None):
    """
    Return the MJCF text of the robot (limb length ``limb_length``) in ``scene``.

    The hub starts at the scene's start point (default the world origin) raised by
    ``start_height`` (default: straight lower limbs just touching the ground) above the
    floor or the box top under it (``Scene.ground_under``), limb 2 along +X.
    """
    tp = twin or TwinParams()
    friction = tp.friction if scene is None or scene.friction is None else scene.friction
    L, rad = limb_length, tp.limb_diameter / 2.0
    if start_height is None:
        lowest = float(np.min(limb_rotations()[:, 2, 2])) * L   # straight limb tips, z
        start_height = -lowest + rad + 0.002
    x0, y0 = (0.0, 0.0) if scene is None else scene.start
    z0 = start_height + (0.0 if scene is None else scene.ground_under(x0, y0))
    hub_mass = tp.total_mass - 4.0 * tp.limb_mass
    world = f'friction="{_f(friction, 0.005, 0.0001)}" contype="2" conaffinity="1"'
    boxes = []
    for box in (scene.boxes if scene is not None else ()):
        half = [s / 2.0 for s in box.size]
        quat = (math.cos(box.yaw / 2.0), 0.0, 0.0, math.sin(box.yaw / 2.0))
        boxes.append(f'<geom name="{box.name}" type="box" size="{_f(*half)}" '
                     f'pos="{_f(*box.pos)}" quat="{_f(*quat)}" material="speckle" {world}/>')
    limbs = '\n'.join(_limb(k, L, tp) for k in (1, 2, 3, 4))
    actuated = [f'limb{k}_j{i}{axis}' for k in (1, 2, 3, 4)
                for i in range(1, tp.segments + 1) for axis in 'xy']
    actuators = '\n'.join(f'<position name="{j}" joint="{j}" kp="1" kv="{_f(tp.damping)}"/>'
                          for j in actuated)
    return f"""<mujoco model="tetrabot_twin">
<compiler angle="radian" autolimits="true"/>
<option timestep="{_f(tp.timestep)}" gravity="{_f(*gravity(tp))}" integrator="implicitfast"
  cone="elliptic" impratio="{_f(tp.impratio)}"/>
<visual><quality shadowsize="0" offsamples="0"/><global offwidth="640" offheight="480"/></visual>
<default>
  <joint armature="{_f(tp.armature)}" range="{_f(-tp.hinge_range, tp.hinge_range)}"/>
  <geom friction="{_f(friction, 0.005, 0.0001)}" rgba="0.85 0.85 0.9 1"/>
</default>
<asset>
  <texture name="grid" type="2d" builtin="checker" rgb1="0.3 0.35 0.4" rgb2="0.4 0.45 0.5"
    width="256" height="256"/>
  <material name="grid" texture="grid" texrepeat="10 10"/>
  <!-- random texture on scene boxes: stereo block matching needs texture -->
  <texture name="speckle" type="2d" builtin="flat" mark="random" random="0.5"
    rgb1="0.2 0.2 0.2" markrgb="0.9 0.9 0.9" width="512" height="512"/>
  <material name="speckle" texture="speckle"/>
</asset>
<worldbody>
<light pos="0 0 3" dir="0 0 -1" castshadow="false" directional="true"/>
<geom name="floor" type="plane" size="20 20 {_f(FLOOR_GRID)}" material="grid" {world}/>
{chr(10).join(boxes)}
<body name="hub" pos="{_f(x0, y0, z0)}">
<freejoint name="hub"/>
<geom name="hub" type="sphere" size="{_f(tp.hub_radius)}" mass="{_f(hub_mass)}"
  contype="1" conaffinity="2" condim="3"/>
<site name="imu" pos="0 0 0" size="0.01"/>
{limbs}
</body>
</worldbody>
<actuator>
{actuators}
</actuator>
<sensor>
<accelerometer name="imu_acc" site="imu"/>
<gyro name="imu_gyro" site="imu"/>
<framequat name="imu_quat" objtype="site" objname="imu"/>
</sensor>
</mujoco>
"""
