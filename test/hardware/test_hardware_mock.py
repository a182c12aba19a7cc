"""The mock backend: regulator model, quantisation, recording and faults."""

import math

import numpy as np
import pytest

from tetrabot_ros.hardware import (BackendError, BackendUnavailable, ChannelMap, create_backend,
                                   LinkLost)
from tetrabot_ros.hardware.itv3050 import quantise, RegulatorBank
from tetrabot_ros.hardware.mock import MockBackend, read_record


class Clock:
    """A clock the test advances."""

    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def mock(**options):
    clock = Clock()
    return MockBackend(ChannelMap.default(), clock=clock, **options), clock


def test_regulator_bank_dead_time_then_first_order_lag():
    bank = RegulatorBank(2, tau_s=0.1, dead_time_s=0.02, t0=0.0)
    bank.set_target(0.0, [1.0, 2.0])
    assert bank.pressure(0.019) == pytest.approx([0.0, 0.0])
    assert bank.pressure(0.12) == pytest.approx([1 - math.exp(-1), 2 * (1 - math.exp(-1))])
    bank.set_target(0.12, [0.0, 0.0])
    p_before = bank.pressure(0.139)
    assert p_before[0] > 1 - math.exp(-1)        # still rising during the dead time
    assert bank.pressure(10.0) == pytest.approx([0.0, 0.0], abs=1e-9)


def test_quantise_is_on_the_16_bit_grid_and_clipped():
    volts = np.linspace(-12, 12, 1001)
    q = quantise(volts)
    lsb = 20.0 / 65535
    codes = (q + 10.0) / lsb
    assert np.allclose(codes, np.round(codes), atol=1e-6)
    inside = np.abs(volts) <= 10
    assert np.max(np.abs(q[inside] - volts[inside])) <= lsb / 2 + 1e-12
    assert q.min() == -10.0 and q.max() == 10.0


def test_measured_follows_the_lag_model_and_is_quantised():
    backend, clock = mock(tau_s=0.1, dead_time_s=0.02)
    start = backend.read()
    assert start == pytest.approx(np.zeros(12), abs=30)
    target = np.linspace(0.5e5, 3e5, 12)
    backend.write(target)
    clock.t += 0.12
    measured = backend.read()
    assert measured == pytest.approx(target * (1 - math.exp(-1)), abs=60)
    clock.t += 2.0
    settled = backend.read()
    assert settled == pytest.approx(target, abs=60)       # about 2 LSB of 16 bits
    assert not np.allclose(settled, target, atol=1e-6, rtol=0)


def test_record_holds_every_write_and_the_close(tmp_path):
    path = tmp_path / 'rec.csv'
    backend, clock = mock(record_path=str(path))
    rows = [np.full(12, 1e5), np.linspace(0, 3e5, 12) + 1 / 3]
    for row in rows:
        backend.write(row)
        clock.t += 0.01
    record = read_record(path)
    assert not record.closed
    assert record.pa.tolist() == [r.tolist() for r in rows]     # exact, 17 digits
    assert record.t.tolist() == pytest.approx([100.0, 100.01])
    backend.close()
    assert read_record(path).closed
    with open(path, 'a') as stream:
        stream.write('1.0,2.0')                                 # a write in progress
    assert len(read_record(path).pa) == 2


def test_write_error_fault_fails_the_counted_writes(tmp_path):
    path = tmp_path / 'rec.csv'
    backend, _ = mock(fault='write_error', fault_after=2, fault_count=3, record_path=str(path))
    results = []
    for i in range(7):
        try:
            backend.write(np.full(12, 1e4 * i))
            results.append('ok')
        except BackendError:
            results.append('error')
    assert results == ['ok', 'ok', 'error', 'error', 'error', 'ok', 'ok']
    assert read_record(path).pa[:, 0].tolist() == [0.0, 1e4, 5e4, 6e4]


def test_stuck_channel_stops_following():
    backend, clock = mock(fault='stuck', fault_after=1, stuck_channel=4)
    backend.write(np.full(12, 1e5))
    clock.t += 1.0
    backend.write(np.full(12, 2.5e5))
    clock.t += 1.0
    measured = backend.read()
    assert measured[4] == pytest.approx(1e5, abs=60)
    assert np.delete(measured, 4) == pytest.approx(np.full(11, 2.5e5), abs=60)


def test_link_lost_fault_stops_read_back_only(tmp_path):
    path = tmp_path / 'rec.csv'
    backend, _ = mock(fault='link_lost', fault_after=1, record_path=str(path))
    assert backend.read() is not None
    backend.write(np.full(12, 1e5))
    with pytest.raises(LinkLost):
        backend.read()
    backend.write(np.full(12, 0.5e5))
    assert len(read_record(path).pa) == 2


def test_registry_checks_names_and_option_types():
    cmap = ChannelMap.default()
    assert create_backend('mock', cmap, tau_s=1).bank.tau_s == 1.0     # int taken as float
    with pytest.raises(BackendUnavailable, match='unknown backend'):
        create_backend('serial', cmap)
    with pytest.raises(BackendUnavailable, match='no option'):
        create_backend('mock', cmap, tau=0.1)
    with pytest.raises(BackendUnavailable, match='must be float'):
        create_backend('mock', cmap, tau_s='fast')
    with pytest.raises(BackendUnavailable, match='mock.fault'):
        create_backend('mock', cmap, fault='fire')
    with pytest.raises(BackendUnavailable, match='tau_s'):
        create_backend('mock', cmap, tau_s=0.0)
    for option in ('tau_s', 'dead_time_s'):
        with pytest.raises(BackendUnavailable, match=option):
            create_backend('mock', cmap, **{option: math.nan})


def test_a_non_finite_setpoint_is_not_written(tmp_path):
    path = tmp_path / 'rec.csv'
    backend, _ = mock(record_path=str(path))
    backend.write(np.full(12, 1e5))
    with pytest.raises(ValueError, match='non-finite'):
        backend.write([math.nan] + [1e5] * 11)
    assert len(read_record(path).pa) == 1
    assert backend.read() == pytest.approx(np.zeros(12), abs=60)   # nothing reached the bank
