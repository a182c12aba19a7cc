"""The twin's model: PCC geometry of the hinge chains, pressure input checks, sensors, scenes."""

import sys

import numpy as np
import pytest

from tetrabot_ros.model import kinematics
from tetrabot_ros.model.params import load_params
from tetrabot_ros.sim.mjcf import hinge_angles, TwinParams
from tetrabot_ros.sim.scene import load_scene, parse_scene, SceneError

mujoco = pytest.importorskip('mujoco')

from tetrabot_ros.sim.twin import import_mujoco, Twin  # noqa: E402

PARAMS = load_params()


@pytest.fixture(scope='module')
def twin():
    t = Twin(PARAMS)
    yield t
    t.close()


def test_a_constant_bend_puts_every_tip_on_the_pcc_arc(twin):
    """Every (theta, phi) the gait uses: phi up to rho_max's, theta all round; 3 mm."""
    m, d = twin.model, mujoco.MjData(twin.model)
    phi_max = float(kinematics.phi_from_radius(PARAMS.rho_max, PARAMS.limb_length))
    n = twin.twin.segments
    worst = 0.0
    for theta in np.linspace(-np.pi, np.pi, 25):
        for phi in np.linspace(0.0, phi_max, 7):
            ax, ay = hinge_angles(theta, phi, n)
            d.qpos[:] = 0.0
            d.qpos[3] = 1.0
            for k in range(4):
                d.qpos[7 + 2 * n * k:7 + 2 * n * (k + 1):2] = ax
                d.qpos[8 + 2 * n * k:7 + 2 * n * (k + 1):2] = ay
            mujoco.mj_kinematics(m, d)
            hub = d.xpos[m.body('hub').id]
            for k in range(4):
                tip = d.site(f'limb{k + 1}_tip').xpos - hub
                want = kinematics.limb_rotations()[k] @ kinematics.limb_point(
                    theta, phi, PARAMS.limb_length)
                worst = max(worst, float(np.linalg.norm(tip - want)))
    assert worst < 0.003, f'tip {worst * 1e3:.2f} mm off the PCC arc'


def _rot(axis, a):
    c, s = np.cos(a), np.sin(a)
    i, j = [(1, 2), (2, 0)][axis]
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


def test_each_hinge_pair_turns_its_segment_onto_the_arc_axis():
    """Joint i's frame, composed from the returned angles, has J^i's z axis; shapes broadcast."""
    n = 8
    theta = np.linspace(-3.0, 3.0, 4)
    phi = np.linspace(0.0, 1.4, 3)[:, None]
    ax, ay = hinge_angles(theta, phi, n)
    assert ax.shape == ay.shape == (3, 4, n)
    for r in range(3):
        for c in range(4):
            frame = np.eye(3)
            for i in range(n):
                frame = frame @ _rot(0, ax[r, c, i]) @ _rot(1, ay[r, c, i])
                a, th = (i + 1) * phi[r, 0] / n, theta[c]
                want = [np.cos(th) * np.sin(a), np.sin(th) * np.sin(a), np.cos(a)]
                np.testing.assert_allclose(frame[:, 2], want, atol=1e-12)


def test_servo_targets_and_stiffness_follow_every_limb():
    """A limb whose shape holds keeps its targets; each limb's targets are its own (theta, phi)."""
    t = Twin(PARAMS)
    n = t.twin.segments
    bent = kinematics.lengths_from_config(0.7, 0.6, PARAMS.muscle_radius)
    p = np.tile(bent * PARAMS.pressure_gain_bar_per_m + 1.0, 4)
    for step in range(3):              # limb 2's bend turns by 120 deg a step
        p[3:6] = np.roll(bent, step) * PARAMS.pressure_gain_bar_per_m + 1.0 + 0.1 * step
        t.command(p)
        t.advance(1.0)                 # the regulators settle: stiffness is that of p
        ax, ay = hinge_angles(t.theta, t.phi, n)
        want = np.clip(np.stack((ax, ay), axis=-1), -t.twin.hinge_range, t.twin.hinge_range)
        np.testing.assert_allclose(t.data.ctrl, want.reshape(-1), atol=1e-12)
        mean = t.bank.pressure(t.t).reshape(4, 3).mean(axis=1)
        kp = t.twin.stiffness_vented + t.twin.stiffness_per_bar * mean
        np.testing.assert_allclose(t.model.actuator_gainprm[:, 0], np.repeat(kp, 2 * n),
                                   rtol=1e-3)
        np.testing.assert_array_equal(t.model.actuator_biasprm[:, 1],
                                      -t.model.actuator_gainprm[:, 0])
    assert np.ptp(t.theta) > 0.1, 'limb 2 turned its bend round: the limbs differ'


def test_the_shape_follows_the_differential_pressure(twin):
    """Pressures of a gait tick, lagged and settled: the limb takes eq (2)'s (theta, phi)."""
    l = kinematics.lengths_from_config(0.7, 0.6, PARAMS.muscle_radius)  # noqa: E741
    p = np.tile(l * PARAMS.pressure_gain_bar_per_m + 1.0, 4)
    t = Twin(PARAMS)
    t.command(p)
    t.advance(0.01)
    assert t.phi[0] < 0.1, 'the regulators lag: the shape cannot follow at once'
    t.advance(1.5)
    np.testing.assert_allclose(t.theta, 0.7, atol=1e-3)
    np.testing.assert_allclose(t.phi, 0.6, atol=1e-3)


@pytest.mark.parametrize('bad, words', [
    ([float('nan')] + [0.5] * 11, 'not finite'),
    ([0.5] * 11 + [3.5], 'channel 11 = 3.5 bar is outside'),
    ([-0.1] + [0.5] * 11, 'channel 0 = -0.1 bar is outside'),
    ([0.5] * 4, 'takes 12 pressures'),
])
def test_bad_pressures_are_refused_and_nothing_is_applied(twin, bad, words):
    before = twin.bank._target.copy()
    with pytest.raises(ValueError, match=words):
        twin.command(bad)
    np.testing.assert_array_equal(twin.bank._target, before)


def test_the_imu_reads_gravity_up_at_rest_and_the_robot_stands():
    t = Twin(PARAMS)
    t.advance(1.0)
    acc, gyro, quat = t.imu()
    np.testing.assert_allclose(acc, [0.0, 0.0, 9.81], atol=0.05)
    assert np.abs(gyro).max() < 0.01
    assert abs(abs(quat[0]) - 1.0) < 1e-3
    assert t.upright() > 0.999
    assert kinematics.top_limb_from_up(t.up_in_robot())[0] == 1
    assert t.pose()[0][2] > 0.03


def test_a_vented_robot_is_floppy_and_slumps():
    """Common mode sets stiffness: at 0 bar the same (straight) shape cannot hold the hub up."""
    heights = {}
    for p in (0.0, PARAMS.pressure_offset_bar):
        t = Twin(PARAMS)
        t.command(np.full(12, p))
        t.advance(1.5)
        heights[p] = t.pose()[0][2]
    assert heights[0.0] < heights[PARAMS.pressure_offset_bar] - 0.01, heights


def test_a_robot_at_rest_holds_on_a_3_deg_floor_as_coulomb_friction_does():
    """A slope of tan 3 deg = 0.05, far under friction 1, must not creep (at impratio 1 it did)."""
    crept = {}
    for impratio in (1.0, TwinParams().impratio):
        stiff = TwinParams(stiffness_vented=0.075, stiffness_per_bar=12.0,  # x1.5
                           floor_tilt=np.radians(3.0), impratio=impratio)
        t = Twin(PARAMS, stiff)
        t.command(np.full(12, PARAMS.pressure_offset_bar))
        t.advance(1.0)
        start = np.array(t.pose()[0][:2])
        t.advance(5.0)
        crept[impratio] = 1e3 * float(np.hypot(*(np.array(t.pose()[0][:2]) - start)))
    assert crept[TwinParams().impratio] < 1.0, crept      # measured 0.41 mm in 5 s
    assert crept[1.0] > 2.0, crept                         # measured 5.8 mm: the soft creep


def test_a_missing_mujoco_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, 'mujoco', None)
    with pytest.raises(ImportError, match=r'tetrabot_ros\[sim\]|rosdep'):
        import_mujoco()


def test_twin_parameters_are_checked():
    with pytest.raises(ValueError, match='segments must be an integer >= 8'):
        TwinParams(segments=4)
    with pytest.raises(ValueError, match='friction'):
        TwinParams(friction=float('nan'))


def test_a_scene_puts_boxes_in_the_world(tmp_path):
    path = tmp_path / 'ledge.yaml'
    path.write_text('friction: 0.8\nboxes:\n  - name: ledge\n    size: [1, 1, 0.1]\n'
                    '    pos: [0.6, 0, 0.05]\n')
    scene = load_scene(path)
    assert scene.friction == 0.8 and scene.boxes[0].name == 'ledge'
    t = Twin(PARAMS, scene=scene)
    geom = t.model.geom('ledge')
    np.testing.assert_allclose(geom.size, [0.5, 0.5, 0.05])
    assert t.model.geom('floor').friction[0] == pytest.approx(0.8)


@pytest.mark.parametrize('data, words', [
    ([1, 2], 'expected a mapping'),
    ({'boxs': []}, 'unknown key'),
    ({'boxes': [{'size': [1, 1, 1]}]}, r'boxes\[0\]: missing pos'),
    ({'boxes': [{'size': [1, 0, 1], 'pos': [0, 0, 0]}]}, r'boxes\[0\].size must be > 0'),
    ({'boxes': [{'size': [1, 1], 'pos': [0, 0, 0]}]}, 'three numbers'),
    ({'boxes': [{'size': [1, 1, 1], 'pos': [0, 'x', 0]}]}, 'finite numbers'),
    ({'friction': -1}, 'friction must be'),
])
def test_scene_errors_say_what_to_fix(data, words):
    with pytest.raises(SceneError, match=words):
        parse_scene(data, 'scene.yaml')


def test_an_unreadable_scene_file_is_named(tmp_path):
    with pytest.raises(SceneError, match='cannot read scene file'):
        load_scene(tmp_path / 'missing.yaml')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('boxes: [\n')
    with pytest.raises(SceneError, match='invalid YAML at line'):
        load_scene(bad)
