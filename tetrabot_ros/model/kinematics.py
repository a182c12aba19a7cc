"""
Constant-curvature limb kinematics (eqs 1-8) and the tetrahedral robot (eqs 9-11).

Units: metres and radians. Every function takes scalars or numpy arrays and
broadcasts; a scalar in gives a numpy scalar (or a small array) out.

Conventions (the README's "Where we differ from the paper"):

* ``theta`` is the bending direction in [-pi, pi], ``phi`` the bending angle,
  ``phi = 0`` a straight limb. All formulas use ``sinc`` forms, which equal the
  paper's expressions for ``phi > 0`` and stay exact as ``phi -> 0``.
* Limb placement uses the corrected order of eq (9):
  ``T_limb(k) = R_Z(2 pi (k - 2) / 3) R_Y(pi/2 + delta) T_limb1`` for k = 2, 3, 4.
* Limbs are numbered 1..4 in names and documentation, indexed 0..3 in arrays.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from itertools import permutations
import math
from typing import cast, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

#: A float64 array; model functions return one (or a numpy scalar, see :data:`Floats`).
FloatArray = npt.NDArray[np.float64]

#: What a broadcasting model function returns: a numpy scalar for scalar input, else an array.
Floats = Union[float, FloatArray]

#: Tetrahedral tilt of the lower limbs below the horizontal, arccos(-1/3) - pi/2.
DELTA = math.acos(-1.0 / 3.0) - math.pi / 2.0

#: Maximum of g(phi) = (1 - cos phi) / phi and where it is reached: eq (8b) has one
#: solution only on (0, PHI_STAR] (README, "Where we differ from the paper").
PHI_STAR = 2.331122370414423
G_MAX = 0.7246113537767085


#: 2 pi (i - 1) / 3 for muscles i = 1, 2, 3 (eq 1).
_MUSCLE_ANGLES = 2.0 * np.pi * np.arange(3) / 3.0


def _out(a: FloatArray) -> Floats:
    """Return a 0-d array as a numpy scalar, anything else unchanged."""
    return cast(Floats, a[()] if isinstance(a, np.ndarray) and a.ndim == 0 else a)


def _sinc(u: npt.ArrayLike) -> FloatArray:
    """Return sin(u) / u, 1 at u = 0 (numpy's sinc is normalised by pi)."""
    out: FloatArray = np.sinc(np.asarray(u, dtype=float) / np.pi)
    return out


def wrap_angle(a: npt.ArrayLike) -> Floats:
    """Return ``a`` [rad] wrapped into [-pi, pi]; theta = pi and -pi are one bending plane."""
    return _out(np.remainder(np.asarray(a, dtype=float) + np.pi, 2.0 * np.pi) - np.pi)


def g(phi: npt.ArrayLike) -> Floats:
    """Return (1 - cos phi) / phi, the left side of eq (8b), exact at phi = 0."""
    phi = np.asarray(phi, dtype=float)
    return _out(np.sin(phi / 2.0) * _sinc(phi / 2.0))


def lengths_from_config(theta: npt.ArrayLike, phi: npt.ArrayLike, r: float) -> FloatArray:
    """
    Return muscle length changes l_i = -r phi cos(2 pi (i - 1) / 3 - theta), eq (1).

    The result has shape ``(..., 3)`` (muscles 1, 2, 3); the three sum to 0.
    """
    theta_ = np.asarray(theta, dtype=float)[..., None]
    phi_ = np.asarray(phi, dtype=float)[..., None]
    lengths: FloatArray = -r * phi_ * np.cos(_MUSCLE_ANGLES - theta_)
    return lengths


def config_from_lengths(l: npt.ArrayLike,  # noqa: E741 (the paper's symbol)
                        r: float) -> Tuple[Floats, Floats]:
    """
    Return (theta, phi) from muscle length changes ``l`` of shape (..., 3), eq (2).

    Only l_2 and l_3 are used: l_1 is fixed by the backbone constraint sum(l) = 0.
    A straight limb (all l = 0) gives theta = 0, phi = 0.
    """
    l = np.asarray(l, dtype=float)  # noqa: E741
    l2, l3 = l[..., 1], l[..., 2]
    phi = (2.0 / r) * np.sqrt((l2 * l2 + l3 * l3 + l2 * l3) / 3.0)
    theta = np.arctan2(l3 - l2, np.sqrt(3.0) * (l2 + l3))
    return _out(theta), _out(phi)


def limb_point(theta: npt.ArrayLike, phi: npt.ArrayLike, L: float,
               xi: npt.ArrayLike = 1.0) -> FloatArray:
    """
    Return the centre-line point at ``xi`` in the limb base frame, eqs (4)-(6).

    x = L xi^2 phi / 2 ... written as L xi sin(xi phi / 2) sinc(xi phi / 2) cos(theta),
    which is the paper's L (1 - cos(xi phi)) cos(theta) / phi for phi > 0; likewise
    z = L xi sinc(xi phi). Shape ``broadcast(theta, phi, xi) + (3,)``.
    """
    theta, phi, xi = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (theta, phi, xi)))
    half = xi * phi / 2.0
    radial = L * xi * np.sin(half) * _sinc(half)
    z = L * xi * _sinc(xi * phi)
    return np.stack((radial * np.cos(theta), radial * np.sin(theta), z), axis=-1)


def limb_transform(theta: npt.ArrayLike, phi: npt.ArrayLike, L: float,
                   xi: npt.ArrayLike = 1.0) -> FloatArray:
    """
    Return the homogeneous transform T_j(q, xi) of eq (3), shape (..., 4, 4).

    The rotation is R_Z(theta) R_Y(xi phi) R_Z(-theta); the translation is
    :func:`limb_point`.
    """
    theta, phi, xi = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (theta, phi, xi)))
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(xi * phi), np.sin(xi * phi)
    T = np.zeros(theta.shape + (4, 4))
    T[..., 0, 0] = ct * ct * ca + st * st
    T[..., 0, 1] = ct * st * (ca - 1.0)
    T[..., 0, 2] = ct * sa
    T[..., 1, 0] = ct * st * (ca - 1.0)
    T[..., 1, 1] = st * st * ca + ct * ct
    T[..., 1, 2] = st * sa
    T[..., 2, 0] = -ct * sa
    T[..., 2, 1] = -st * sa
    T[..., 2, 2] = ca
    T[..., :3, 3] = limb_point(theta, phi, L, xi)
    T[..., 3, 3] = 1.0
    return T


_TABLE_N = 4096
_C_SAFE = 0.9 * G_MAX   # below this, table + two Newton steps reach 1e-12 rad


def _newton(phi: FloatArray, c: FloatArray) -> Tuple[FloatArray, FloatArray]:
    """Return one Newton step of g(phi) = c from ``phi`` (phi > 0), and the step."""
    s, co = np.sin(0.5 * phi), np.cos(0.5 * phi)
    g_phi = 2.0 * s * s / phi
    step = (c - g_phi) * phi / (2.0 * s * co - g_phi)   # phi g'(phi) = sin(phi) - g(phi)
    return phi + step, step


@lru_cache(maxsize=None)
def _phi_table() -> FloatArray:
    """Return phi at c = k G_MAX / N, k = 0..N+1, on the branch (0, PHI_STAR], by bisection."""
    c = np.minimum(np.arange(_TABLE_N + 2) * (G_MAX / _TABLE_N), G_MAX)
    lo, hi = np.zeros_like(c), np.full_like(c, PHI_STAR)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        below = g(mid) < c
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    table: FloatArray = 0.5 * (lo + hi)
    return table


def phi_from_radius(radius: npt.ArrayLike, L: float, clamp: bool = False) -> Floats:
    """
    Return the bending angle phi on (0, PHI_STAR] whose tip lies ``radius`` off-axis.

    Solves eq (8b), g(phi) = radius / L, by a uniform table and Newton steps, to
    1e-12 rad. The branch beyond PHI_STAR would give a second, wrong solution, so
    a radius above G_MAX * L raises ``ValueError`` unless ``clamp`` is true, in
    which case it gives PHI_STAR (the farthest reachable radius).
    """
    shape = np.shape(radius)
    c = np.atleast_1d(np.asarray(radius, dtype=float) / L)
    if not np.isfinite(c).all() or (c < 0.0).any():
        raise ValueError('radius must be finite and non-negative')
    too_far = c > G_MAX
    if too_far.any():
        if not clamp:
            worst = float(np.max(c)) * L
            raise ValueError(
                f'{int(np.count_nonzero(too_far))} target(s) unreachable: radius up to '
                f'{worst:.6g} m exceeds {G_MAX * L:.6g} m (0.72461 L, L = {L} m)')
        c = np.minimum(c, G_MAX)
    table = _phi_table()
    u = c * (_TABLE_N / G_MAX)
    k = u.astype(np.intp)
    phi = table[k] + (u - k) * (table[k + 1] - table[k])
    tiny = phi < 1e-6                   # g(phi) = phi / 2 - phi^3 / 24: phi = 2c to 1e-19
    if tiny.any():
        phi = np.where(tiny, 1.0, phi)
    phi, _ = _newton(phi, c)
    phi, _ = _newton(phi, c)
    steep = c > _C_SAFE                 # near the top g' -> 0: iterate until converged
    if steep.any():
        p, cs = phi[steep], c[steep]
        for _ in range(100):
            p, step = _newton(np.minimum(p, PHI_STAR), cs)
            if np.all(np.abs(step) < 1e-13):
                break
        phi[steep] = np.minimum(p, PHI_STAR)
    if tiny.any():
        phi = np.where(tiny, 2.0 * c, phi)
    return _out(np.minimum(phi, PHI_STAR).reshape(shape))


def bending_direction(x: npt.ArrayLike, y: npt.ArrayLike) -> Floats:
    """Return the bending direction theta = atan2(y, x) [rad] of a tip over (x, y), eq (8a)."""
    return _out(np.arctan2(np.asarray(y, dtype=float), np.asarray(x, dtype=float)))


def limb_ik(x: npt.ArrayLike, y: npt.ArrayLike, L: float,
            clamp: bool = False) -> Tuple[Floats, Floats]:
    """
    Return (theta, phi) putting the limb tip over (x, y) in its base frame, eq (8).

    theta from :func:`bending_direction` (eq 8a); phi from :func:`phi_from_radius` (eq 8b).
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    return bending_direction(x, y), phi_from_radius(np.sqrt(x * x + y * y), L, clamp=clamp)


def rot_x(a: float) -> FloatArray:
    """Return the 3x3 rotation about X by ``a``."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> FloatArray:
    """Return the 3x3 rotation about Y by ``a``."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> FloatArray:
    """Return the 3x3 rotation about Z by ``a``."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@lru_cache(maxsize=None)
def _limb_rotations() -> FloatArray:
    """Return the read-only (4, 3, 3) limb placements of the corrected eq (9)."""
    base = [np.eye(3)] + [rot_z(2.0 * np.pi * (k - 2) / 3.0) @ rot_y(np.pi / 2.0 + DELTA)
                          for k in (2, 3, 4)]
    out: FloatArray = np.stack(base)
    out.setflags(write=False)
    return out


def limb_rotations() -> FloatArray:
    """
    Return the four limb base orientations in the robot frame {O_R}, shape (4, 3, 3).

    Corrected eq (9): limb 1 is the robot frame; limb k = 2, 3, 4 is
    R_Z(2 pi (k - 2) / 3) R_Y(pi/2 + delta). Every pair of limb axes is
    arccos(-1/3) = 109.47 degrees apart; limb 2 points along +X (forward),
    limb 3 to the left (+Y side), limb 4 to the right.
    """
    return _limb_rotations().copy()


def limb_axes() -> FloatArray:
    """Return the four limb axes (unit z of each base frame) in {O_R}, shape (4, 3)."""
    return _limb_rotations()[:, :, 2].copy()


def base_transform(alpha: float, beta: float, gamma: float,
                   x: float, y: float, z: float) -> FloatArray:
    """
    Return T_b(q_b) of eq (10): Z-Y-X Euler angles (yaw alpha, pitch beta, roll gamma).

    The paper leaves the Euler convention open; we use R = R_Z(alpha) R_Y(beta) R_X(gamma)
    (REP-103 yaw-pitch-roll) and translation (x, y, z).
    """
    T = np.eye(4)
    T[:3, :3] = rot_z(alpha) @ rot_y(beta) @ rot_x(gamma)
    T[:3, 3] = (x, y, z)
    return T


def robot_centrelines(theta: npt.ArrayLike, phi: npt.ArrayLike, L: float,
                      base: Optional[npt.ArrayLike] = None, n: int = 20) -> FloatArray:
    """
    Return the centre lines of all four limbs in the world frame, shape (4, n, 3), eq (11).

    ``theta`` and ``phi`` have four entries (physical limbs 1..4, each in its own base
    frame); ``base`` is T_b (4x4, default identity): world = T_b T_limb(k) T_k(q, xi).
    """
    theta = np.asarray(theta, dtype=float).reshape(4, 1)
    phi = np.asarray(phi, dtype=float).reshape(4, 1)
    xi = np.linspace(0.0, 1.0, n)
    local = limb_point(theta, phi, L, xi[None, :])               # (4, n, 3)
    in_robot: FloatArray = np.einsum('kij,knj->kni', _limb_rotations(), local)
    if base is None:
        return in_robot
    T_b = np.asarray(base, dtype=float)
    world: FloatArray = in_robot @ T_b[:3, :3].T + T_b[:3, 3]
    return world


@dataclass(frozen=True)
class Orientation:
    """
    One of the tetrahedron's 12 rotations, seen as a remap of limbs to gait roles.

    ``rotation`` takes the robot's physical frame to the canonical gait frame (it
    maps physical limb ``limb_of_role[j]``'s axis onto role j's axis).
    ``limb_of_role[j]`` is the physical limb (1..4) that plays role
    ``topology.ROLES[j]``;
    ``psi[j]`` is the turn about that limb's axis between its own base frame and the
    role's: a target (theta, phi) of role j is theta - psi[j], phi for the physical limb.
    """

    index: int
    rotation: FloatArray
    limb_of_role: Tuple[int, ...]
    psi: Tuple[float, ...]

    @property
    def top_limb(self) -> int:
        """Physical limb (1..4) on top, playing the body role."""
        return self.limb_of_role[0]

    @property
    def front_limb(self) -> int:
        """Physical limb (1..4) playing the front role (along +X, the travel direction)."""
        return self.limb_of_role[1]

    @property
    def role_of_limb(self) -> Tuple[int, ...]:
        """Role index (0..3) of each physical limb 1..4, as a tuple of four."""
        roles = [0] * 4
        for role, limb in enumerate(self.limb_of_role):
            roles[limb - 1] = role
        return tuple(roles)


@lru_cache(maxsize=None)
def _orientations() -> Tuple[Orientation, ...]:
    """Return the 12 orientations, computed once (see :func:`orientations`)."""
    axes = limb_axes()
    placements = _limb_rotations()
    found: list[Tuple[Tuple[int, ...], FloatArray, Tuple[float, ...]]] = []
    for perm in permutations(range(4)):
        # R takes physical limb perm[j]'s axis onto role j's axis: R A_perm = A_roles
        R = axes[:3].T @ np.linalg.inv(axes[list(perm[:3])].T)
        if not np.allclose(R @ R.T, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0.0:
            continue                    # odd permutations are reflections, not rotations
        if not np.allclose(R @ axes[perm[3]], axes[3], atol=1e-9):
            continue
        psi = []
        for role, limb in enumerate(perm):
            # R P_limb = P_role R_Z(psi): the limb frame after the topple vs the role frame
            M = placements[role].T @ R @ placements[limb]
            psi.append(math.atan2(M[1, 0], M[0, 0]))
        R = np.round(R, 15)
        R.setflags(write=False)
        found.append((tuple(p + 1 for p in perm), R, tuple(psi)))
    found.sort(key=lambda item: item[0])
    return tuple(Orientation(i, R, perm, psi) for i, (perm, R, psi) in enumerate(found))


def orientations() -> Tuple[Orientation, ...]:
    """
    Return the 12 orientations, the tetrahedron's rotations computed from the model.

    Index 0 is the canonical one (limb 1 on top, limb 2 in front). Each maps limb
    axes onto limb axes; see :class:`Orientation`. The paper defines the one remap of
    its topple by hand (Sec. V-E, Fig. 6); these are all 12.
    """
    return _orientations()


def orientation_for(top_limb: int, front_limb: Optional[int] = None) -> Orientation:
    """
    Return the orientation with ``top_limb`` on top and ``front_limb`` in front.

    ``front_limb`` defaults to the lowest-numbered other limb. Raises ``ValueError``
    for a limb outside 1..4 or a front limb equal to the top limb.
    """
    if top_limb not in (1, 2, 3, 4):
        raise ValueError(f'top_limb must be 1..4, got {top_limb!r}')
    if front_limb is None:
        front_limb = min(k for k in (1, 2, 3, 4) if k != top_limb)
    for o in _orientations():
        if o.top_limb == top_limb and o.front_limb == front_limb:
            return o
    raise ValueError(f'front_limb must be 1..4 and differ from top_limb {top_limb}, '
                     f'got {front_limb!r}')


def top_limb_from_up(up: npt.ArrayLike) -> Tuple[int, FloatArray]:
    """
    Return the physical limb (1..4) whose axis is nearest ``up`` (robot frame), and cosines.

    ``up`` is the direction opposite gravity in the robot's physical frame (an IMU's
    measured acceleration at rest points up). The cosines let callers add hysteresis.
    """
    up = np.asarray(up, dtype=float)
    norm = np.linalg.norm(up)
    if not np.isfinite(norm) or norm == 0.0:
        raise ValueError('up vector must be finite and non-zero')
    cos = limb_axes() @ (up / norm)
    return int(np.argmax(cos)) + 1, cos
