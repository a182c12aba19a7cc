"""The nidaqmx backend, with nidaqmx.Task replaced at its boundary."""

import numpy as np
import pytest

from tetrabot_ros.hardware import BackendError, BackendUnavailable, ChannelMap, create_backend
from tetrabot_ros.hardware.channels import channel_map_from_dict

nidaqmx = pytest.importorskip('nidaqmx')


class FakeChannels:
    """Records add_*_chan calls like a DAQmx channel collection."""

    def __init__(self, task, kind):
        self.task, self.kind = task, kind

    def _add(self, name, **kwargs):
        if self.task.fail_on == name:
            raise nidaqmx.errors.DaqError(f'Device identifier is invalid: {name}', -200220)
        self.task.channels.append((self.kind, name, kwargs))

    add_ao_voltage_chan = add_ai_voltage_chan = add_di_chan = _add


class FakeTask:
    """Stands in for nidaqmx.Task: keeps channels, writes and scripted reads."""

    created = []
    fail_on = None
    read_value = None
    write_error = False

    def __init__(self, new_task_name=''):
        self.channels, self.writes, self.closed = [], [], False
        self.ao_channels = FakeChannels(self, 'ao')
        self.ai_channels = FakeChannels(self, 'ai')
        self.di_channels = FakeChannels(self, 'di')
        FakeTask.created.append(self)

    def write(self, data, auto_start=False, timeout=10.0):
        if FakeTask.write_error:
            raise nidaqmx.errors.DaqError('Device has been removed', -88709)
        self.writes.append((list(data), auto_start))
        return len(data)

    def read(self, number_of_samples_per_channel=None, timeout=10.0):
        return FakeTask.read_value

    def close(self):
        self.closed = True


@pytest.fixture
def fake_task(monkeypatch):
    monkeypatch.setattr(FakeTask, 'created', [])
    monkeypatch.setattr(nidaqmx, 'Task', FakeTask)
    return FakeTask


def swapped_map():
    """Identity map except L1M1 on backend channel 11 and L4M3 on 0, L4M3 at 0..5 V."""
    channels = [{'limb': i // 3 + 1, 'muscle': i % 3 + 1, 'channel': i} for i in range(12)]
    channels[0]['channel'], channels[11]['channel'] = 11, 0
    channels[11]['input_max_v'] = 5.0
    return channel_map_from_dict({'channels': channels})


def test_channels_added_in_backend_order_with_their_ranges(fake_task):
    create_backend('nidaqmx', swapped_map(), ao_channels='Dev3/ao0:11')
    (task,) = fake_task.created
    names = [name for _, name, _ in task.channels]
    assert names == [f'Dev3/ao{k}' for k in range(12)]
    kind, name, first = task.channels[0]                    # ao0 drives L4M3 (0..5 V)
    assert (kind, first) == ('ao', {'min_val': 0.0, 'max_val': 5.0})
    assert task.channels[1][2] == {'min_val': 0.0, 'max_val': 10.0}


def test_one_on_demand_write_of_scaled_voltages(fake_task):
    backend = create_backend('nidaqmx', swapped_map())
    pressures = np.array([3e5] + [0.9e5] * 10 + [4.5e5])
    backend.write(pressures)
    (task,) = fake_task.created
    ((volts, auto_start),) = task.writes
    assert auto_start is True
    assert volts[0] == pytest.approx(4.5 / 9 * 5.0)         # L4M3 on ao0, 0..5 V
    assert volts[11] == pytest.approx(3.0 / 9 * 10.0)       # L1M1 on ao11
    assert volts[1:11] == pytest.approx([1.0] * 10)


def test_monitor_read_back_on_analog_inputs(fake_task, monkeypatch):
    cmap = ChannelMap.default()
    backend = create_backend('nidaqmx', cmap, ai_channels='Dev2/ai0:11',
                             ai_terminal_config='DIFF')
    ao, ai = fake_task.created
    assert [name for _, name, _ in ai.channels] == [f'Dev2/ai{k}' for k in range(12)]
    assert ai.channels[0][2]['terminal_config'] == nidaqmx.constants.TerminalConfiguration.DIFF
    monkeypatch.setattr(FakeTask, 'read_value', [1.0 + 4.0 * k / 11 for k in range(12)])
    assert backend.read() == pytest.approx(np.linspace(0.0, 0.9e6, 12))
    backend.close()
    assert ao.closed and ai.closed


def test_without_read_back_read_returns_none(fake_task):
    assert create_backend('nidaqmx', ChannelMap.default()).read() is None


def test_write_failure_is_a_backend_error(fake_task, monkeypatch):
    backend = create_backend('nidaqmx', ChannelMap.default())
    monkeypatch.setattr(FakeTask, 'write_error', True)
    with pytest.raises(BackendError, match='Device has been removed'):
        backend.write(np.zeros(12))


def test_missing_card_fails_at_start_with_the_reason(fake_task, monkeypatch):
    monkeypatch.setattr(FakeTask, 'fail_on', 'Dev1/ao3')
    with pytest.raises(BackendUnavailable, match='is the card installed.*Device identifier'):
        create_backend('nidaqmx', ChannelMap.default())
    assert fake_task.created[0].closed


def test_bad_channel_options_fail_at_start(fake_task):
    with pytest.raises(BackendUnavailable, match='names 8 channels, need 12'):
        create_backend('nidaqmx', ChannelMap.default(), ao_channels='Dev1/ao0:7')
    with pytest.raises(BackendUnavailable, match='ai_terminal_config'):
        create_backend('nidaqmx', ChannelMap.default(), ai_channels='Dev2/ai0:11',
                       ai_terminal_config='SINGLE')
    assert all(task.closed for task in fake_task.created)


def test_without_ni_driver_the_message_says_so():
    try:
        nidaqmx.system.System.local().driver_version
    except nidaqmx.errors.DaqNotFoundError:
        pass
    else:  # pragma: no cover - a machine with NI-DAQmx installed
        pytest.skip('NI-DAQmx is installed here')
    with pytest.raises(BackendUnavailable, match='NI-DAQmx driver not found'):
        create_backend('nidaqmx', ChannelMap.default())
