"""
``tetrabot commission`` on the mock (simulated time) and the CAN board: each fault named.

The mock runs on a simulated clock, so the 12-channel run at the datasheet lag takes
its 43 s of rig time in well under a second; the CAN backend runs in real time over a
python-can virtual bus with the simulated board.
"""

import json
import uuid

import numpy as np
import pytest
from tetrabot_ros.core.safety import Limits, Supervisor
from tetrabot_ros.hardware import ChannelMap, create_backend, load_channel_map
from tetrabot_ros.hardware.commission import identify, judge, Protocol
from tetrabot_ros.hardware.mock import MockBackend, read_record
from tetrabot_ros.model.params import load_params, params_file_sections
from tetrabot_ros.ros.parameters import TWIN
from tetrabot_ros.tools.commission import (check_protocol, commission, driver_setup,
                                           run_protocol, Setup)
import yaml

BAR = 1e5
DATASHEET = MockBackend.options['tau_s'].default, MockBackend.options['dead_time_s'].default


class SimClock:
    """Simulated seconds: ``sleep`` moves the clock on at once."""

    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t

    def sleep(self, seconds):
        self.t += seconds


def setup(channel_map=None):
    return Setup('mock', {}, Limits(), channel_map or ChannelMap.default())


def run_mock(tmp_path, channel_map=None, protocol=Protocol(), **options):
    clock = SimClock()
    backend = MockBackend(channel_map or ChannelMap.default(), clock=clock,
                          regulator_map=ChannelMap.default(), **options)
    ident, paths, run_s = commission(backend, setup(channel_map), protocol, tmp_path, clock,
                                     clock.sleep)
    backend.close()
    return ident, paths, run_s


def test_a_healthy_mock_passes_with_the_datasheet_lag_in_under_two_minutes(tmp_path):
    ident, paths, run_s = run_mock(tmp_path, record_path=str(tmp_path / 'writes.csv'))
    assert ident.findings == []
    assert run_s == pytest.approx(Protocol().duration_s, abs=0.05) and run_s < 120.0
    for res in ident.channels:
        assert res.tau_s == pytest.approx(DATASHEET[0], rel=0.03)
        assert res.dead_time_s == pytest.approx(DATASHEET[1], abs=0.003)
        assert res.gain == pytest.approx(1.0, abs=0.01)
    assert np.allclose(ident.response, np.eye(12), atol=0.02)
    result = json.loads((tmp_path / 'commission.json').read_text())
    assert result['passed'] and result['findings'] == [] and len(result['channels']) == 12
    assert 'PASSED' in (tmp_path / 'commission.txt').read_text()
    assert (tmp_path / 'commission.png').stat().st_size > 10000
    record = read_record(tmp_path / 'writes.csv')
    assert record.closed
    assert record.pa.max() <= 1.0 * BAR and np.all(record.pa[-1] == Limits().safe_pa)
    steps = np.abs(np.diff(record.pa, axis=0)).max(axis=1)
    allowed = Limits().slew_pa_per_s * np.diff(record.t) + 1e-6
    assert np.all(steps[:-1] <= allowed[:-1])    # the last write (safe state) may jump


FAULTS = [
    ('swapped_outputs', {'fault_channel': 7, 'fault_other_channel': 8}, 'swapped', (7, 8),
     'outputs or monitors swapped'),
    ('swapped_monitors', {'fault_channel': 2, 'fault_other_channel': 5}, 'swapped', (2, 5),
     'outputs or monitors swapped'),
    ('dead', {'fault_channel': 3}, 'dead', (3,), 'no response (regulator unpowered'),
    ('slow', {'fault_channel': 11, 'fault_size': 2.4}, 'slow', (11,), '2.4x slower'),
    ('leak', {'fault_channel': 5, 'fault_size': 0.2}, 'leak', (5,), 'leaks 0.20 bar/s'),
    ('noisy', {'fault_channel': 4, 'fault_size': 0.05}, 'noisy', (4,), 'noisy monitor'),
    ('stuck', {'stuck_channel': 9, 'fault_after': 40}, 'stuck', (9,), 'stuck at 0.50 bar'),
]


@pytest.mark.parametrize('fault, options, kind, channels, words', FAULTS,
                         ids=[f[0] for f in FAULTS])
def test_each_injected_fault_is_named_with_its_channels_and_nothing_else(
        tmp_path, fault, options, kind, channels, words):
    ident, _, _ = run_mock(tmp_path, fault=fault, **options)
    assert [(f.kind, f.channels) for f in ident.findings] == [(kind, channels)]
    text = (tmp_path / 'commission.txt').read_text()
    assert words in text and f'channel {channels[0]} (' in text
    result = json.loads((tmp_path / 'commission.json').read_text())
    assert not result['passed'] and result['findings'][0]['channels'] == list(channels)


def test_identified_slow_time_constant_and_leak_are_the_injected_ones(tmp_path):
    slow, _, _ = run_mock(tmp_path, fault='slow', fault_channel=11, fault_size=2.4)
    assert slow.channels[11].tau_s == pytest.approx(2.4 * DATASHEET[0], rel=0.03)
    leak, _, _ = run_mock(tmp_path, fault='leak', fault_channel=5, fault_size=0.3)
    assert leak.channels[5].leak_bar_per_s == pytest.approx(0.3, rel=0.03)


def test_monitor_scaling_off_is_found_and_the_written_map_corrects_it(tmp_path):
    fault = {'fault': 'monitor_gain', 'fault_channel': 6, 'fault_size': 1.15}   # the rig's
    ident, paths, _ = run_mock(tmp_path / 'first', **fault)
    assert [(f.kind, f.channels) for f in ident.findings] == [('scaling', (6,))]
    assert ident.channels[6].gain == pytest.approx(1.15, abs=0.005)
    measured = load_channel_map(tmp_path / 'first' / 'channels.yaml')
    assert measured.scaling[6].monitor_min_v == pytest.approx(1.0, abs=0.002)
    assert measured.scaling[6].monitor_max_v == pytest.approx(1.0 + 1.15 * 4, abs=0.005)
    assert measured.scaling[0] == ChannelMap.default().scaling[0]
    again, _, _ = run_mock(tmp_path / 'again', channel_map=measured, **fault)
    assert again.findings == [] and again.channels[6].gain == pytest.approx(1.0, abs=0.005)


def test_the_written_lag_loads_into_mock_twin_and_gait(tmp_path):
    tau, dead = 0.17, 0.03
    run_mock(tmp_path, tau_s=tau, dead_time_s=dead)
    sections = dict(params_file_sections(tmp_path / 'regulators.yaml'))
    driver = sections['/**/pressure_driver']
    assert driver['mock.tau_s'] == pytest.approx(tau, rel=0.03)
    assert driver['mock.dead_time_s'] == pytest.approx(dead, abs=0.003)
    backend = create_backend('mock', load_channel_map(driver['channels_file']),
                             tau_s=driver['mock.tau_s'], dead_time_s=driver['mock.dead_time_s'])
    backend.close()
    setup_ = driver_setup([tmp_path / 'regulators.yaml'])
    assert setup_.options['tau_s'] == driver['mock.tau_s']
    twin = sections['/**/twin']
    rows = {row.name: row for row in TWIN}
    for name, value in twin.items():
        low, high, _ = rows[name].bounds()
        assert low <= value <= high and value == pytest.approx(driver[f'mock.{name[10:]}'])
    lag = sections['/**/gait_generator']['shaped_lag_s']
    assert load_params(None, shaped_lag_s=lag).shaped_lag_s == pytest.approx(tau, rel=0.03)


def test_an_interrupt_mid_run_leaves_every_channel_at_the_safe_pressure(tmp_path):
    clock = SimClock()
    backend = MockBackend(ChannelMap.default(), clock=clock,
                          record_path=str(tmp_path / 'writes.csv'))

    def sleep(seconds):
        clock.sleep(seconds)
        if clock.t > Protocol().step_times(5)[0] + 0.5:     # channel 5 is up at 1 bar
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_protocol(backend, Supervisor(Limits(), 0.0), Protocol(), clock, sleep)
    backend.close()
    record = read_record(tmp_path / 'writes.csv')
    assert record.pa[-2, 5] == 1.0 * BAR and np.all(record.pa[-1] == Limits().safe_pa)


def test_pressures_beyond_the_limits_are_refused_before_anything_moves(tmp_path):
    driver = tmp_path / 'driver.yaml'
    driver.write_text(yaml.safe_dump({'/**/pressure_driver': {'ros__parameters': {
        'max_pressure_bar': 0.8}}}))
    limits = driver_setup([driver]).limits
    with pytest.raises(ValueError, match='--step-bar 1 is outside the pressure limits 0..0.8'):
        check_protocol(Protocol(), limits)
    model = tmp_path / 'model.yaml'
    model.write_text(yaml.safe_dump({'/**': {'ros__parameters': {'max_step_bar': 0.05}}}))
    assert driver_setup([model]).limits.slew_pa_per_s == pytest.approx(5 * BAR)  # 0.05 / 0.01 s
    with pytest.raises(ValueError, match='no pressure_driver parameter mock.tau'):
        driver_setup([], {'mock.tau': 0.1})


def test_can_backend_over_the_virtual_bus_with_the_simulated_board(tmp_path):
    pytest.importorskip('can')
    backend = create_backend('can', ChannelMap.default(), interface='virtual',
                             channel=f'tetrabot-{uuid.uuid4().hex[:8]}', simulate_board=True)
    protocol = Protocol(up_s=0.8, down_s=0.6)
    try:
        ident, paths, run_s = commission(backend, setup(), protocol, tmp_path)
        sent = np.array([codes for _, codes in backend.board.updates])
    finally:
        backend.close()
    assert ident.findings == [], [f.text for f in ident.findings]
    assert run_s == pytest.approx(protocol.duration_s, abs=0.5)
    for res in ident.channels:
        assert res.tau_s == pytest.approx(0.1, rel=0.2)
    assert sent.max() <= round(1.0 / 9 * 65535) and np.all(sent[-1] == round(0.5 / 9 * 65535))


def test_a_monitor_that_also_sees_another_channel_is_named_crossed(tmp_path):
    clock = SimClock()
    backend = MockBackend(ChannelMap.default(), clock=clock)
    record = run_protocol(backend, Supervisor(Limits(), 0.0), Protocol(), clock, clock.sleep)
    shared = record.measured.copy()
    shared[:, 5] += 0.5 * (record.measured[:, 4] - 0.5 * BAR)    # 4's regulator on 5's wire
    ident = identify(record.t, record.commanded, shared, Protocol())
    judge(ident)
    assert [(f.kind, f.channels) for f in ident.findings] == [('crossed', (4, 5))]
    assert 'a step on 4 moves 5 by 50% of the step' in ident.findings[0].text
