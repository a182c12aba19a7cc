"""Limb (eqs 1-8) and robot (eqs 9-11) kinematics, and the 12 orientations."""

import math

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest
from scipy.optimize import brentq

from tetrabot_ros.model import kinematics as k

L, R = 0.24, 0.013
thetas = st.floats(-math.pi, math.pi)
phis = st.floats(1e-9, math.pi)


@given(thetas, phis)
def test_eq1_and_eq2_invert_each_other(theta, phi):
    l = k.lengths_from_config(theta, phi, R)  # noqa: E741 (the paper's symbol)
    assert abs(l.sum()) < 1e-15
    theta2, phi2 = k.config_from_lengths(l, R)
    assert phi2 == pytest.approx(phi, rel=1e-9, abs=1e-12)
    assert math.cos(theta2 - theta) == pytest.approx(1.0, abs=1e-9) or phi < 1e-6


@given(st.floats(-1e3, 1e3))
def test_wrap_angle_keeps_the_direction_in_minus_pi_to_pi(a):
    w = k.wrap_angle(a)
    assert -math.pi <= w <= math.pi
    assert math.cos(w) == pytest.approx(math.cos(a), abs=1e-9)
    assert math.sin(w) == pytest.approx(math.sin(a), abs=1e-9)


def test_wrap_angle_is_vectorised():
    assert np.allclose(k.wrap_angle([math.pi, -math.pi, 3 * math.pi / 2]),
                       [-math.pi, -math.pi, -math.pi / 2])


@given(st.floats(-0.1, 0.1), st.floats(-0.1, 0.1))
@settings(max_examples=300)
def test_fk_of_ik_hits_the_target(x, y):
    theta, phi = k.limb_ik(x, y, L)
    assert 0.0 <= phi <= k.PHI_STAR
    tip = k.limb_point(theta, phi, L)
    assert np.hypot(tip[0] - x, tip[1] - y) < 1e-9


def test_eq_8a_is_one_function_that_limb_ik_uses():
    x = np.array([1.0, 0.0, -1.0, 0.0, 0.03])
    y = np.array([0.0, 1.0, 0.0, -1.0, -0.04])
    theta = k.bending_direction(x, y)
    assert np.array_equal(theta, np.arctan2(y, x))
    x, y = 0.01 * x, 0.01 * y
    assert np.array_equal(k.limb_ik(x, y, L)[0], k.bending_direction(x, y))
    assert k.bending_direction(0.0, 1.0) == math.pi / 2 and np.ndim(k.bending_direction(1, 1)) == 0


def test_ik_solves_phi_to_1e_12_against_brentq():
    radii = np.linspace(1e-4, 0.9 * k.G_MAX * L, 200)
    phi = k.phi_from_radius(radii, L)
    ref = [brentq(lambda p, c=c: k.g(p) - c / L, 1e-12, k.PHI_STAR, xtol=1e-15) for c in radii]
    assert np.max(np.abs(phi - ref)) < 1e-12


def test_ik_is_vectorised_and_keeps_shape():
    x = np.random.default_rng(1).uniform(-0.1, 0.1, (5, 7))
    theta, phi = k.limb_ik(x, x.T[:1].T * 0 + 0.01, L)
    assert theta.shape == phi.shape == (5, 7)
    assert k.limb_point(theta, phi, L).shape == (5, 7, 3)


def test_known_value_rho_012():
    assert k.phi_from_radius(0.12, 0.24) == pytest.approx(1.10914, abs=5e-6)


def test_branch_constants():
    assert k.g(k.PHI_STAR) == pytest.approx(0.72461, abs=5e-6)
    # PHI_STAR is the stationary point: phi sin(phi) = 1 - cos(phi)
    assert k.PHI_STAR * math.sin(k.PHI_STAR) == pytest.approx(1 - math.cos(k.PHI_STAR), abs=1e-14)
    assert k.g(math.pi) == pytest.approx(2 / math.pi)
    assert k.DELTA == pytest.approx(0.3398369, abs=1e-7)


def test_unreachable_radius_is_refused_or_clamped():
    far = 0.7247 * L
    with pytest.raises(ValueError, match='unreachable'):
        k.limb_ik(far, 0.0, L)
    with pytest.raises(ValueError, match='unreachable'):
        k.phi_from_radius(np.array([0.01, far]), L)
    assert k.phi_from_radius(far, L, clamp=True) == pytest.approx(k.PHI_STAR)
    # the wrong branch would give pi for radius 2L/pi; we never return beyond PHI_STAR
    assert k.phi_from_radius(2 * L / math.pi, L) < k.PHI_STAR
    with pytest.raises(ValueError):
        k.phi_from_radius(float('nan'), L)


@given(st.floats(0.0, 1e-3), thetas, st.floats(0.0, 1.0))
def test_near_zero_phi_is_finite_and_matches_the_series(phi, theta, xi):
    p = k.limb_point(theta, phi, L, xi)
    assert np.all(np.isfinite(p))
    radial = L * (xi ** 2 * phi / 2 - xi ** 4 * phi ** 3 / 24)
    z = L * (xi - xi ** 3 * phi ** 2 / 6)
    assert p[0] == pytest.approx(radial * math.cos(theta), abs=1e-15)
    assert p[1] == pytest.approx(radial * math.sin(theta), abs=1e-15)
    assert p[2] == pytest.approx(z, rel=1e-14)


def test_straight_limb_and_ik_at_zero():
    assert np.array_equal(k.limb_point(0.3, 0.0, L), [0.0, 0.0, L])
    theta, phi = k.limb_ik(0.0, 0.0, L)
    assert phi == 0.0 and theta == 0.0
    assert k.phi_from_radius(1e-15, L) == pytest.approx(2e-15 / L, rel=1e-9)


@given(thetas, phis, st.floats(0.0, 1.0))
def test_limb_transform_matches_eq3_product(theta, phi, xi):
    def trans_x(d):
        T = np.eye(4)
        T[0, 3] = d
        return T

    def rot(R3):
        T = np.eye(4)
        T[:3, :3] = R3
        return T

    expected = (rot(k.rot_z(theta)) @ trans_x(L / phi) @ rot(k.rot_y(xi * phi)) @
                trans_x(-L / phi) @ rot(k.rot_z(-theta)))
    assert np.allclose(k.limb_transform(theta, phi, L, xi), expected, atol=1e-9)


def test_limb_axes_are_tetrahedral():
    axes = k.limb_axes()
    cos = axes @ axes.T
    off = cos[~np.eye(4, dtype=bool)]
    assert np.allclose(off, -1.0 / 3.0, atol=1e-12)
    assert np.degrees(np.arccos(off[0])) == pytest.approx(109.4712, abs=1e-4)
    assert axes[1][0] > 0.9 and axes[2][1] > 0.8 and axes[3][1] < -0.8  # front, left, right
    for Rk in k.limb_rotations():
        assert np.allclose(Rk @ Rk.T, np.eye(3)) and np.linalg.det(Rk) == pytest.approx(1.0)


def test_printed_eq9_order_is_degenerate():
    """The paper's R_Y R_Z order puts limbs 2, 3, 4 on one axis (design 2.1)."""
    printed = [k.rot_y(math.pi / 2 + k.DELTA) @ k.rot_z(a) for a in (0, 2 * math.pi / 3)]
    assert np.allclose(printed[0][:, 2], printed[1][:, 2])


def test_base_transform_and_world_centrelines():
    Tb = k.base_transform(0.3, -0.2, 0.1, 1.0, 2.0, 3.0)
    assert np.allclose(Tb[:3, :3] @ Tb[:3, :3].T, np.eye(3))
    theta = np.array([0.1, 1.0, -2.0, 3.0])
    phi = np.array([0.0, 0.5, 1.0, 1.5])
    lines = k.robot_centrelines(theta, phi, L, Tb, n=11)
    assert lines.shape == (4, 11, 3)
    assert np.allclose(lines[:, 0], [1.0, 2.0, 3.0])          # every limb starts at the centre
    for j in range(4):
        T = Tb.copy()
        T[:3, :3] = Tb[:3, :3] @ k.limb_rotations()[j]
        tip = T @ k.limb_transform(theta[j], phi[j], L)[:, 3]
        assert np.allclose(lines[j, -1], tip[:3])
        seg = np.linalg.norm(np.diff(lines[j], axis=0), axis=1).sum()
        assert seg == pytest.approx(L, rel=2e-3)               # arc length is L


def test_twelve_orientations_form_a_group():
    os_ = k.orientations()
    assert len(os_) == 12
    mats = [o.rotation for o in os_]
    assert len({tuple(np.round(m, 9).ravel()) for m in mats}) == 12
    for a in mats:
        assert np.allclose(a @ a.T, np.eye(3), atol=1e-12) and np.linalg.det(a) > 0
        for b in mats:
            ab = a @ b
            assert any(np.allclose(ab, m, atol=1e-9) for m in mats)
    assert np.allclose(os_[0].rotation, np.eye(3))
    assert {(o.top_limb, o.front_limb) for o in os_} == {
        (t, f) for t in range(1, 5) for f in range(1, 5) if t != f}


def test_orientation_maps_limb_frames_onto_role_frames():
    P = k.limb_rotations()
    axes = k.limb_axes()
    for o in k.orientations():
        assert sorted(o.limb_of_role) == [1, 2, 3, 4]
        for role, limb in enumerate(o.limb_of_role):
            assert np.allclose(o.rotation @ axes[limb - 1], axes[role], atol=1e-12)
            # R P_limb = P_role R_Z(psi): a pure turn about the limb's axis
            assert np.allclose(o.rotation @ P[limb - 1], P[role] @ k.rot_z(o.psi[role]),
                               atol=1e-12)
        assert o.role_of_limb[o.top_limb - 1] == 0


def test_orientation_for_and_top_limb_from_up():
    o = k.orientation_for(4, 3)
    assert (o.top_limb, o.front_limb) == (4, 3)
    assert k.orientation_for(2).front_limb == 1
    with pytest.raises(ValueError):
        k.orientation_for(2, 2)
    with pytest.raises(ValueError):
        k.orientation_for(5)
    for limb, axis in enumerate(k.limb_axes(), start=1):
        top, cos = k.top_limb_from_up(axis + 0.2 * np.array([0.1, -0.3, 0.2]))
        assert top == limb and cos[limb - 1] == cos.max()
    with pytest.raises(ValueError):
        k.top_limb_from_up([0.0, 0.0, 0.0])


def test_ik_near_the_top_of_the_branch_converges():
    c = np.linspace(0.85 * k.G_MAX, k.G_MAX, 300)
    phi = k.phi_from_radius(c * L, L)
    assert np.all(phi <= k.PHI_STAR) and np.all(np.diff(phi) > 0)
    assert np.max(np.abs(k.g(phi) - c)) < 1e-14
    ref = [brentq(lambda p, ci=ci: k.g(p) - ci, 1e-12, k.PHI_STAR, xtol=1e-15)
           for ci in c[:-1]]
    # g' -> 0 at the top: phi is only determined to about sqrt(eps) there
    assert np.max(np.abs(phi[:-1] - ref)) < 1e-7
