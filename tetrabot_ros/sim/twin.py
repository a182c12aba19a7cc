"""
The twin: 12 regulator pressures in, the robot's motion and its sensors out.

Pressure path, one control tick at a time (:meth:`Twin.command`, :meth:`Twin.advance`):

1. the 12 setpoints (physical channel order = limbs 1..4 x muscles 1..3, bar) are
   checked (finite, inside [pressure_min_bar, pressure_max_bar]) and go into the
   ITV3050 model the mock backend uses (:class:`~tetrabot_ros.hardware.itv3050.RegulatorBank`,
   with the mock's default lag and dead time);
2. the backbone fixes each limb's length, so its shape follows the differential
   pressure: l_i = (P_i - mean_i P) / gain, and eq (2) gives (theta, phi);
3. (theta, phi) become hinge targets (:func:`~tetrabot_ros.sim.mjcf.hinge_angles`)
   held by position servos whose stiffness grows with the limb's mean pressure
   (``TwinParams``: a vented limb is floppy).

A :class:`~tetrabot_ros.hardware.channel_faults.ChannelFault` (``fault``) miswires,
kills, slows or leaks one channel as the mock's ``mock.fault`` does; a swapped output
or tube bends the other muscle, a swapped monitor only misreads. :meth:`Twin.measured` is
what the regulators' monitor outputs read.

Sensors: a hub IMU (acceleration including gravity, angular rate, orientation) and the
ground-truth hub pose. Needs the ``mujoco`` package (:func:`import_mujoco` says how to
install it).
"""

import contextlib
import math
import os

import numpy as np

from .mjcf import build_mjcf, hinge_angles, TwinParams
from ..hardware.itv3050 import RegulatorBank
from ..hardware.mock import MockBackend
from ..install_hint import install_line
from ..model.kinematics import config_from_lengths, limb_axes
from ..model.pressure import PA_PER_BAR

LIMBS, MUSCLES = 4, 3
#: The side-by-side stereo frame (width, height) of :meth:`Twin.stereo_frame`: two 320x240 eyes.
FRAME_SIZE = (640, 240)
_LIMB1_AXIS = limb_axes()[0]


def import_mujoco():
    """
    Return the ``mujoco`` module, or raise ImportError saying how to install it.

    Offscreen rendering defaults to ``MUJOCO_GL=egl`` (headless, Mesa's EGL), set
    before the first import since MuJoCo reads it then.
    """
    os.environ.setdefault('MUJOCO_GL', 'egl')
    try:
        import mujoco
    except ImportError:
        raise ImportError('the digital twin needs the mujoco package: '
                          f'{install_line("sim", "python3-mujoco-pip")}') from None
    return mujoco


def quat_to_matrix(q):
    """Return the rotation matrix of the unit quaternion ``q`` = (w, x, y, z)."""
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


class Twin:
    """
    The MuJoCo twin of one robot with ``params`` (:class:`ModelParams`) in ``scene``.

    Time ``t`` is simulated seconds from 0. ``twin`` holds the physical parameters
    (:class:`TwinParams`); ``tau_s`` and ``dead_time_s`` the regulator lag (default:
    the mock backend's); ``fault`` a ChannelFault or None.
    """

    def __init__(self, params, twin=None, scene=None, tau_s=None, dead_time_s=None,
                 fault=None):
        """Build the model, start at rest with every muscle at the pre-pressure."""
        mujoco = import_mujoco()
        self._mj = mujoco
        self.params = params
        self.twin = twin or TwinParams()
        self.model = mujoco.MjModel.from_xml_string(
            build_mjcf(params.limb_length, self.twin, scene))
        self.data = mujoco.MjData(self.model)
        lag = MockBackend.options
        tau_s = lag['tau_s'].default if tau_s is None else tau_s
        self.fault = fault
        self.bank = RegulatorBank(
            LIMBS * MUSCLES, tau_s if fault is None else fault.regulator_tau(tau_s),
            lag['dead_time_s'].default if dead_time_s is None else dead_time_s,
            t0=0.0, p0_pa=params.pressure_offset_bar)
        self._hub = self.model.body('hub').id
        self._imu = [self.model.sensor(name) for name in ('imu_acc', 'imu_gyro', 'imu_quat')]
        self._renderers = {}
        n = self.twin.segments
        # views into MuJoCo's buffers, written in place every servo period (no copies)
        self._ctrl = self.data.ctrl.reshape(LIMBS, n, 2)                 # limb, joint, x/y
        self._kp = self.model.actuator_gainprm[:, 0].reshape(LIMBS, 2 * n)
        self._kp_bias = self.model.actuator_biasprm[:, 1].reshape(LIMBS, 2 * n)
        self._xpos, self._xmat = self.data.xpos[self._hub], self.data.xmat[self._hub]
        self._hinges = [None] * LIMBS        # per limb: the (theta, phi) last solved
        self.theta = np.zeros(LIMBS)
        self.phi = np.zeros(LIMBS)
        self._apply(self.muscles())
        self._mj.mj_forward(self.model, self.data)

    @property
    def t(self):
        """Return the simulated time [s]."""
        return float(self.data.time)

    def command(self, pressures_bar):
        """
        Give the 12 regulators new setpoints [bar] now; they act after the regulator lag.

        Raises ValueError for a wrong shape, a non-finite value or a value outside
        [pressure_min_bar, pressure_max_bar]; nothing is applied then.
        """
        p = np.asarray(pressures_bar, dtype=float)
        if p.shape != (LIMBS * MUSCLES,):
            raise ValueError(f'the twin takes 12 pressures, got shape {p.shape}')
        bad = ~np.isfinite(p)
        if bad.any():
            raise ValueError(f'twin: pressure channel(s) {np.flatnonzero(bad).tolist()} are '
                             'not finite (NaN or inf); nothing was applied')
        lo, hi = self.params.pressure_min_bar, self.params.pressure_max_bar
        out = (p < lo) | (p > hi)
        if out.any():
            i = int(np.flatnonzero(out)[0])
            raise ValueError(f'twin: pressure channel {i} = {p[i]:.6g} bar is outside '
                             f'[{lo}, {hi}] bar; nothing was applied')
        if self.fault is not None:
            p = self.fault.to_regulators(self.t, p * PA_PER_BAR,
                                         self.bank.dead_time_s) / PA_PER_BAR
        self.bank.set_target(self.t, p)

    def _outlets(self):
        """Return the 12 regulator outlet pressures now [bar] (less a leak)."""
        p = self.bank.pressure(self.t)
        if self.fault is None:
            return p
        return self.fault.at_outlets(self.t, p * PA_PER_BAR) / PA_PER_BAR

    def muscles(self):
        """Return the 12 muscle pressures now [bar], physical order."""
        if self.fault is None:
            return self._outlets()
        return self.fault.in_muscles(self._outlets())

    def measured(self):
        """Return what the 12 monitor outputs read now [bar]."""
        if self.fault is None:
            return self._outlets()
        return self.fault.to_monitors(self._outlets() * PA_PER_BAR) / PA_PER_BAR

    def advance(self, dt, guard=None):
        """
        Simulate ``dt`` seconds; servo targets follow the regulators every ``servo_period``.

        ``guard``: a lock held while the regulators are read and the targets set, and
        released while MuJoCo steps, so another thread may command the regulators
        (:meth:`command`) meanwhile; default none.
        """
        steps = max(1, int(round(dt / self.model.opt.timestep)))
        chunk = max(1, int(round(self.twin.servo_period / self.model.opt.timestep)))
        guard = contextlib.nullcontext() if guard is None else guard
        while steps > 0:
            n = min(chunk, steps)
            with guard:
                self._apply(self.muscles())
            self._mj.mj_step(self.model, self.data, nstep=n)
            steps -= n

    def _apply(self, p):
        """Set servo targets and stiffness from regulator output pressures ``p`` [bar]."""
        per_limb = p.reshape(LIMBS, MUSCLES)
        mean = per_limb.mean(axis=1)
        lengths = (per_limb - mean[:, None]) / self.params.pressure_gain_bar_per_m
        self.theta, self.phi = config_from_lengths(lengths, self.params.muscle_radius)
        limit = self.twin.hinge_range
        for k, (theta, phi) in enumerate(zip(self.theta.tolist(), self.phi.tolist())):
            last = self._hinges[k]
            if last is None or last[0] != theta or last[1] != phi:  # else: targets hold
                ax, ay = hinge_angles(theta, phi, self.twin.segments)
                self._hinges[k] = (theta, phi)
                self._ctrl[k, :, 0] = ax
                self._ctrl[k, :, 1] = ay
                np.clip(self._ctrl[k], -limit, limit, out=self._ctrl[k])
        kp = self.twin.stiffness_vented + self.twin.stiffness_per_bar * np.maximum(mean, 0.0)
        self._kp[:] = kp[:, None]
        self._kp_bias[:] = -kp[:, None]

    # --- sensors ---------------------------------------------------------------
    def pose(self):
        """Return the hub's ground-truth (position (3,), rotation (3, 3)) in the world."""
        return self._xpos.copy(), self._xmat.reshape(3, 3).copy()

    def imu(self):
        """Return acceleration (with gravity), angular velocity and quaternion, hub frame."""
        acc, gyro, quat = (self.data.sensordata[s.adr[0]:s.adr[0] + s.dim[0]].copy()
                           for s in self._imu)
        return acc, gyro, quat

    def velocity(self):
        """Return the hub's (linear velocity world frame, angular velocity hub frame)."""
        return self.data.qvel[0:3].copy(), self.data.qvel[3:6].copy()

    def upright(self):
        """Return cos of the angle between limb 1 (the body limb at start) and world up."""
        return float(self._xmat[6:9] @ _LIMB1_AXIS)

    def up_in_robot(self):
        """Return the world's up direction in the robot frame, as the IMU sees it at rest."""
        acc = self.imu()[0]
        norm = np.linalg.norm(acc)
        return acc / norm if norm > 0 else np.array([0.0, 0.0, 1.0])

    def tip_positions(self):
        """Return the four limb tips in the world frame, shape (4, 3)."""
        return np.stack([self.data.site(f'limb{k}_tip').xpos.copy() for k in (1, 2, 3, 4)])

    def yaw(self):
        """Return the heading of the robot's +X axis projected on the floor [rad]."""
        return math.atan2(self._xmat[3], self._xmat[0])

    # --- rendering ---------------------------------------------------------------
    def renderer(self, width, height):
        """Return an offscreen renderer of that size; a clear error if none can start."""
        key = (width, height)
        if key not in self._renderers:
            try:
                self._renderers[key] = self._mj.Renderer(self.model, height, width)
            except Exception as err:
                raise RuntimeError(
                    f'twin: cannot render offscreen with MUJOCO_GL={os.environ["MUJOCO_GL"]} '
                    f'({err}); install Mesa EGL (apt install libegl1 libgl1-mesa-dri) or set '
                    'MUJOCO_GL=osmesa') from None
        return self._renderers[key]

    def stereo_frame(self, width=FRAME_SIZE[0], height=FRAME_SIZE[1]):
        """Return one side-by-side RGB frame (left eye in the left half), ``height x width``."""
        r = self.renderer(width // 2, height)
        halves = []
        for eye in ('stereo_left', 'stereo_right'):
            r.update_scene(self.data, camera=eye)
            halves.append(r.render())
        return np.concatenate(halves, axis=1)

    def close(self):
        """Free the renderers."""
        for r in self._renderers.values():
            r.close()
        self._renderers.clear()
