"""The channel faults the mock injects: each one does to the pressures what its name says."""

import numpy as np
import pytest
from tetrabot_ros.hardware import BackendUnavailable, ChannelMap, create_backend
from tetrabot_ros.hardware.channel_faults import ChannelFault
from tetrabot_ros.hardware.mock import MockBackend

BAR = 1e5


class Clock:
    """A clock the test advances."""

    def __init__(self):
        self.t = 10.0

    def __call__(self):
        return self.t


def settle(fault, setpoints, seconds=1.0, **options):
    clock = Clock()
    backend = MockBackend(ChannelMap.default(), fault=fault, clock=clock, tau_s=0.05,
                          dead_time_s=0.0, **options)
    backend.write(setpoints)
    clock.t += seconds
    return backend, clock


def test_swapped_outputs_drive_each_others_regulator():
    setpoints = np.full(12, 0.5 * BAR)
    setpoints[7] = 1.0 * BAR
    backend, _ = settle('swapped_outputs', setpoints, fault_channel=7, fault_other_channel=8)
    measured = backend.read()
    assert measured[8] == pytest.approx(1.0 * BAR, abs=50)
    assert measured[7] == pytest.approx(0.5 * BAR, abs=50)


def test_swapped_monitors_read_each_others_regulator():
    setpoints = np.full(12, 0.5 * BAR)
    setpoints[2] = 1.0 * BAR
    backend, _ = settle('swapped_monitors', setpoints, fault_channel=2, fault_other_channel=5)
    assert backend.read()[5] == pytest.approx(1.0 * BAR, abs=50)
    assert backend.bank.pressure(backend._clock())[2] == pytest.approx(1.0 * BAR, abs=50)


def test_dead_channel_gives_no_pressure():
    backend, _ = settle('dead', np.full(12, 1.0 * BAR), fault_channel=3)
    measured = backend.read()
    assert measured[3] == pytest.approx(0.0, abs=50)
    assert np.delete(measured, 3) == pytest.approx(np.full(11, 1.0 * BAR), abs=50)


def test_slow_channel_has_a_larger_time_constant():
    backend, _ = settle('slow', np.zeros(12), fault_channel=11, fault_size=2.4)
    assert backend.bank.tau_s[11] == pytest.approx(0.12)
    assert np.delete(backend.bank.tau_s, 11) == pytest.approx(np.full(11, 0.05))


def test_leak_sags_while_the_setpoint_is_held_and_refills_on_a_new_one():
    backend, clock = settle('leak', np.full(12, 1.0 * BAR), fault_channel=5, fault_size=0.2)
    first = backend.read()[5]
    clock.t += 0.5
    assert first - backend.read()[5] == pytest.approx(0.1 * BAR, abs=100)
    backend.write(np.full(12, 1.5 * BAR))
    clock.t += 1.0
    assert backend.read()[5] == pytest.approx(1.3 * BAR, abs=200)   # 1 s of sag since


def test_noisy_monitor_has_the_asked_rms():
    backend, _ = settle('noisy', np.full(12, 1.0 * BAR), fault_channel=4, fault_size=0.05)
    reads = np.array([backend.read() for _ in range(2000)])
    assert reads[:, 4].std() == pytest.approx(0.05 * BAR, rel=0.1)
    assert reads[:, 3].std() < 0.001 * BAR


@pytest.mark.parametrize('options, match', [
    ({'fault': 'dead', 'fault_channel': 12}, 'channels are 0..11'),
    ({'fault': 'swapped_outputs', 'fault_channel': 4, 'fault_other_channel': 4}, 'twice'),
    ({'fault': 'slow', 'fault_size': 0.5}, 'exceed 1'),
    ({'fault': 'leak', 'fault_size': -1.0}, '>= 0'),
])
def test_bad_fault_options_fail_at_start_saying_what_to_fix(options, match):
    with pytest.raises(BackendUnavailable, match=match):
        create_backend('mock', ChannelMap.default(), **options)


def test_unknown_channel_fault_is_refused():
    with pytest.raises(ValueError, match='swapped_outputs'):
        ChannelFault('unplugged', 0)
