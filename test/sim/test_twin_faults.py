"""
The twin's channel faults, and ``tetrabot commission`` on the sim backend against the twin.

A swapped output bends the other muscle's side; a swapped monitor bends the right one
and only misreads (what pressure alone cannot tell apart, a motion sensor can).
"""

import json
import threading
import time
import uuid

import numpy as np
import pytest
from tetrabot_ros.core.safety import Limits
from tetrabot_ros.hardware import ChannelMap, create_backend
from tetrabot_ros.hardware.channel_faults import ChannelFault
from tetrabot_ros.hardware.commission import Protocol
from tetrabot_ros.hardware.sim import SET, TwinServer
from tetrabot_ros.model.params import load_params

pytest.importorskip('mujoco')

from tetrabot_ros.sim.twin import Twin  # noqa: E402
from tetrabot_ros.tools.commission import commission, Setup  # noqa: E402

PARAMS = load_params()


def bend(fault, channel):
    """Return (limb 1's theta, phi, the measured bar) after 1 s with ``channel`` at 1.5 bar."""
    twin = Twin(PARAMS, fault=fault)
    try:
        p = np.full(12, 0.5)
        p[channel] = 1.5
        twin.command(p)
        twin.advance(1.0)
        return twin.theta[0], twin.phi[0], twin.measured()
    finally:
        twin.close()


def test_swapped_outputs_bend_the_other_side_swapped_monitors_only_misread():
    theta0, phi0, _ = bend(None, 0)
    theta1, _, _ = bend(None, 1)
    assert phi0 > 0.1 and abs(np.angle(np.exp(1j * (theta0 - theta1)))) > 1.0
    out_theta, _, out_read = bend(ChannelFault('swapped_outputs', 0, 1), 0)
    mon_theta, _, mon_read = bend(ChannelFault('swapped_monitors', 0, 1), 0)
    assert out_theta == pytest.approx(theta1, abs=1e-6)       # muscle 2 was inflated
    assert mon_theta == pytest.approx(theta0, abs=1e-6)       # muscle 1 was inflated
    for read in (out_read, mon_read):                          # the same to the monitors
        assert read[1] == pytest.approx(1.5, abs=0.01) and read[0] == pytest.approx(0.5, abs=0.01)


def test_a_leak_lowers_the_muscle_pressure_the_twin_bends_with():
    twin = Twin(PARAMS, fault=ChannelFault('leak', 4, size=0.2))
    try:
        twin.command(np.full(12, 1.0))
        twin.advance(1.5)
        assert twin.muscles()[4] == pytest.approx(1.0 - 0.2 * 1.48, abs=0.02)
        assert twin.measured()[4] == twin.muscles()[4]
    finally:
        twin.close()


def commission_on_twin(tmp_path, fault, motion):
    """Return the Identification of the sim backend against a twin with ``fault``."""
    twin = Twin(PARAMS, fault=fault)
    name = f'tetrabot-test-{uuid.uuid4().hex[:8]}'
    server, lock, stop = TwinServer(name), threading.Lock(), threading.Event()

    def handle(kind, values_pa):
        with lock:
            if kind == SET:
                twin.command(values_pa / 1e5)
            return twin.measured() * 1e5

    def serve():
        while not stop.is_set():
            server.serve_once(handle, timeout_s=0.05)

    def step():
        start = time.monotonic()
        while not stop.is_set():
            if twin.t < time.monotonic() - start:
                twin.advance(0.01, guard=lock)
            else:
                time.sleep(0.002)

    threads = [threading.Thread(target=f, daemon=True) for f in (serve, step)]
    for thread in threads:
        thread.start()

    def up():
        with lock:
            return twin.up_in_robot()

    try:
        backend = create_backend('sim', ChannelMap.default(), socket=name)
        try:
            ident, _, _ = commission(backend, Setup('sim', {}, Limits(), ChannelMap.default()),
                                     Protocol(up_s=0.8, down_s=0.6), tmp_path,
                                     probe=up if motion else None)
        finally:
            backend.close()
    finally:
        stop.set()
        for thread in threads:
            thread.join()
        server.close()
        twin.close()
    return ident


def test_commission_on_the_sim_backend_names_a_swapped_pair_and_the_motion_which(tmp_path):
    ident = commission_on_twin(tmp_path, ChannelFault('swapped_outputs', 6, 7), motion=True)
    assert [(f.kind, f.channels) for f in ident.findings] == [
        ('swapped', (6, 7)), ('swapped_outputs', (6, 7))], [f.text for f in ident.findings]
    motion = json.loads((tmp_path / 'commission.json').read_text())['motion']
    assert [7, 8] in motion['not_told_apart'] and len(motion['measured']) == 12


def test_swapped_tubes_are_seen_by_the_motion_pass_only(tmp_path):
    ident = commission_on_twin(tmp_path, ChannelFault('swapped_tubes', 3, 4), motion=True)
    assert [(f.kind, f.channels) for f in ident.findings] == [('swapped_tubes', (3, 4))], [
        f.text for f in ident.findings]


def test_a_stuck_valve_holds_its_first_setpoint():
    twin = Twin(PARAMS, fault=ChannelFault('stuck', 9))
    try:
        twin.command(np.full(12, 0.5))
        twin.advance(0.5)
        twin.command(np.full(12, 1.5))
        twin.advance(1.0)
        assert twin.measured()[9] == pytest.approx(0.5, abs=0.01)
        assert twin.measured()[8] == pytest.approx(1.5, abs=0.01)
    finally:
        twin.close()


def tilt(channel):
    """Return the change of up in the hub frame after 2 s with ``channel`` at 1 bar, else 0.5."""
    twin = Twin(PARAMS)
    try:
        twin.command(np.full(12, 0.5))
        twin.advance(1.5)
        before = twin.up_in_robot()
        p = np.full(12, 0.5)
        p[channel] = 1.0
        twin.command(p)
        twin.advance(2.0)
        return twin.up_in_robot() - before
    finally:
        twin.close()


def test_the_hub_imu_cannot_tell_a_stance_limbs_muscles_2_and_3_apart():
    """What a motion pass on the IMU alone would miss (docs/commissioning.md)."""
    from tetrabot_ros.hardware.commission import blind_pairs, MotionThresholds

    changes = np.array([tilt(k) for k in range(12)])
    m1, m2, m3 = changes[3:6]                           # limb 2, a stance limb
    cos = [a @ b / np.linalg.norm(a) / np.linalg.norm(b) for a, b in ((m2, m3), (m1, m2))]
    assert MotionThresholds().same < cos[0] < 0.99 and cos[1] < -0.95   # 0.94 and -0.98
    assert min(np.degrees(np.linalg.norm(v)) for v in (m1, m2, m3)) > 1.0
    # each stance limb's muscles 2 and 3, and nothing else (the top limb's tilt 13x less)
    assert blind_pairs(changes) == [(4, 5), (7, 8), (10, 11)]
