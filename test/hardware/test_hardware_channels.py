"""Channel map loading and scaling (tetrabot_ros.hardware.channels)."""

from pathlib import Path

import numpy as np
import pytest
from tetrabot_ros.hardware.channels import (channel_map_from_dict, ChannelConfigError, ChannelMap,
                                            load_channel_map, Scaling)
from tetrabot_ros.model.topology import channel_index, channel_name
import yaml

CONFIG = Path(__file__).resolve().parents[2] / 'config'


def entries(**override):
    """Return the 12 identity entries, some replaced by ``override`` (name -> entry)."""
    out = []
    for limb in range(1, 5):
        for muscle in range(1, 4):
            name = f'L{limb}M{muscle}'
            out.append(override.get(name, {'limb': limb, 'muscle': muscle,
                                           'channel': channel_index(limb, muscle)}))
    return [e for e in out if e is not None]


def test_index_and_name_follow_the_physical_order():
    assert channel_index(1, 1) == 0
    assert channel_index(2, 3) == 5
    assert channel_index(4, 3) == 11
    assert [channel_name(i) for i in (0, 5, 11)] == ['L1M1', 'L2M3', 'L4M3']


def test_shipped_file_is_the_built_in_default():
    assert load_channel_map(CONFIG / 'channels.yaml') == ChannelMap.default()


def test_itv3050_scaling_volts_and_monitor():
    cmap = ChannelMap.default()
    volts = cmap.to_volts(np.array([0.0, 0.9e6, 3e5, 2e6, -1e5] + [1e5] * 7))
    assert volts[:5] == pytest.approx([0.0, 10.0, 10.0 / 3, 10.0, 0.0])
    assert cmap.from_volts(volts)[2] == pytest.approx(3e5)
    monitor = cmap.to_monitor_volts(np.full(12, 4.5e5))
    assert monitor == pytest.approx(np.full(12, 3.0))
    assert cmap.from_monitor_volts(monitor) == pytest.approx(np.full(12, 4.5e5))


def test_per_channel_scaling_and_remapping(tmp_path):
    doc = {'defaults': {'full_scale_pa': 5e5},
           'channels': entries(L1M1={'limb': 1, 'muscle': 1, 'channel': 11},
                               L4M3={'limb': 4, 'muscle': 3, 'channel': 0,
                                     'input_max_v': 5.0, 'full_scale_pa': 9e5})}
    path = tmp_path / 'c.yaml'
    path.write_text(yaml.safe_dump(doc))
    cmap = load_channel_map(path)
    assert cmap.backend_channel[0] == 11 and cmap.backend_channel[11] == 0
    volts = cmap.to_volts(np.full(12, 2.5e5))
    assert volts[0] == pytest.approx(5.0)       # 2.5 of 5 bar on 0..10 V
    assert volts[11] == pytest.approx(2.5 / 9 * 5.0)
    by_channel = np.arange(12.0)
    assert cmap.from_backend(by_channel)[[0, 1, 11]] == pytest.approx([11.0, 1.0, 0.0])


@pytest.mark.parametrize('doc, message', [
    ({'channels': entries(L2M2=None)}, 'no entry for L2M2'),
    ({'channels': entries(L2M2={'limb': 1, 'muscle': 1, 'channel': 4})}, 'mapped twice'),
    ({'channels': entries(L2M2={'limb': 2, 'muscle': 2, 'channel': 0})}, 'distinct'),
    ({'channels': entries(L2M2={'limb': 5, 'muscle': 2, 'channel': 4})}, 'limb must be'),
    ({'channels': entries(L2M2={'limb': 2, 'muscle': 2})}, 'needs integer'),
    ({'channels': entries(L2M2={'limb': 2, 'muscle': 2, 'channel': 4, 'gain': 2})},
     'unknown key'),
    ({'channels': entries(L2M2={'limb': 2, 'muscle': 2, 'channel': 4,
                                'input_max_v': -1.0})}, 'input_max_v'),
    ({'defaults': {'full_scale_pa': 'lots'}, 'channels': entries()}, 'must be numbers'),
    ({'chanels': []}, '"channels" list'),
])
def test_bad_maps_say_what_is_wrong(doc, message):
    with pytest.raises(ChannelConfigError, match=message):
        channel_map_from_dict(doc)


def test_unreadable_or_invalid_files(tmp_path):
    with pytest.raises(ChannelConfigError, match='cannot read'):
        load_channel_map(tmp_path / 'missing.yaml')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('channels: [unclosed')
    with pytest.raises(ChannelConfigError, match='not valid YAML'):
        load_channel_map(bad)


def test_scaling_rejects_zero_full_scale():
    with pytest.raises(ChannelConfigError, match='full_scale_pa'):
        ChannelMap(tuple(range(12)), (Scaling(full_scale_pa=0.0),) * 12)


@pytest.mark.parametrize('field', ['full_scale_pa', 'input_max_v', 'monitor_min_v'])
@pytest.mark.parametrize('bad', [float('nan'), float('inf')])
def test_scaling_must_be_finite(field, bad):
    doc = {'defaults': {field: bad}, 'channels': entries()}
    with pytest.raises(ChannelConfigError, match=f'{field}'):
        channel_map_from_dict(doc)


@pytest.mark.parametrize('bad', [float('nan'), float('inf'), float('-inf')])
def test_a_non_finite_setpoint_is_never_turned_into_volts(bad):
    pressures = np.full(12, 1e5)
    pressures[5] = bad
    cmap = ChannelMap.default()
    for convert in (cmap.input_fraction, cmap.to_volts):
        with pytest.raises(ValueError, match='non-finite setpoint for L2M3'):
            convert(pressures)
