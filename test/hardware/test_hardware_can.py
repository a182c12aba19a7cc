"""The can backend against a python-can virtual bus with a simulated regulator board."""

import uuid

from conftest import wait_for
import numpy as np
import pytest
from tetrabot_ros.hardware import (BackendError, BackendUnavailable, ChannelMap, create_backend,
                                   LinkLost)
from tetrabot_ros.hardware import canframes as cf
from tetrabot_ros.hardware.can_board import SimulatedBoard

can = pytest.importorskip('can')


@pytest.fixture
def channel():
    return f'tetrabot-{uuid.uuid4().hex[:8]}'


@pytest.fixture
def board(channel):
    board = SimulatedBoard('virtual', channel, tau_s=0.05, dead_time_s=0.0, watchdog_s=0.3)
    yield board
    board.close()


@pytest.fixture
def backend(channel, board):
    backend = create_backend('can', ChannelMap.default(), interface='virtual', channel=channel,
                             status_timeout_s=0.2)
    yield backend
    backend.close()


def test_setpoint_frames_follow_the_documented_layout(channel, backend):
    with can.Bus(interface='virtual', channel=channel) as sniffer:
        pressures = np.array([k * 0.75e5 for k in range(12)])
        backend.write(pressures)
        backend.write(pressures)
        frames = [sniffer.recv(timeout=1.0) for _ in range(8)]
    assert [f.arbitration_id for f in frames] == [0x200, 0x201, 0x202, 0x203] * 2
    assert all(not f.is_extended_id and f.dlc == 8 for f in frames)
    decoded = [cf.unpack(f.data) for f in frames]
    counters = [d[0] for d in decoded]
    assert counters[:4] == [counters[0]] * 4 and counters[4:] == [counters[0] + 1] * 4
    assert [d[1] for d in decoded[:4]] == [0, 1, 2, 3]
    codes = [code for d in decoded[:4] for code in d[2]]
    assert codes == [round(k * 0.75 / 9 * 65535) for k in range(12)]


def test_board_answers_with_measured_pressures(backend, board):
    target = np.linspace(0.5e5, 3e5, 12)

    def settled():
        backend.write(target)
        measured = backend.read()
        return measured is not None and np.allclose(measured, target, atol=100)

    assert wait_for(settled)
    assert board.updates[-1][1] == [round(p / 9e5 * 65535) for p in target]


def test_alive_counter_wraps_and_every_update_arrives(backend, board):
    for _ in range(300):
        backend.write(np.full(12, 1e5))
    assert wait_for(lambda: len(board.updates) == 300)
    counters = [c for c, _ in board.updates]
    assert counters == [(k + 1) % 256 for k in range(300)]


def read_error(backend):
    """Write once and return the error read() raises (None if it reads)."""
    backend.write(np.full(12, 1e5))
    try:
        backend.read()
    except BackendError as err:
        return err
    return None


def test_silent_board_means_link_lost(backend, board):
    backend.write(np.full(12, 1e5))
    assert wait_for(lambda: backend.read() is not None)
    board.silent = True
    err = wait_for(lambda: read_error(backend))
    assert isinstance(err, LinkLost) and 'no status frame' in str(err)


def test_board_fault_flag_is_a_read_error(backend, board):
    board.flags = cf.FAULT
    err = wait_for(lambda: read_error(backend))
    assert type(err) is BackendError and 'fault' in str(err)


def test_board_watchdog_vents_when_updates_stop(backend, board):
    assert wait_for(lambda: (backend.write(np.full(12, 2e5)), board.pressures()[0] > 0.2)[1])
    assert wait_for(lambda: board.flags & cf.WATCHDOG)
    assert wait_for(lambda: board.pressures().max() < 0.01)


def test_simulated_board_option_and_open_errors(channel):
    backend = create_backend('can', ChannelMap.default(), interface='virtual',
                             channel=channel, simulate_board=True)
    try:
        backend.write(np.full(12, 1e5))
        assert wait_for(lambda: backend.board.updates)
    finally:
        backend.close()
    with pytest.raises(BackendUnavailable, match='cannot open CAN'):
        create_backend('can', ChannelMap.default(), interface='socketcan',
                       channel='tetrabot-none0')


@pytest.mark.parametrize('timeout', [float('nan'), float('inf'), 0.0, -1.0])
def test_status_timeout_must_be_a_positive_finite_time(channel, timeout):
    with pytest.raises(BackendUnavailable, match='can.status_timeout_s'):
        create_backend('can', ChannelMap.default(), interface='virtual', channel=channel,
                       status_timeout_s=timeout)
