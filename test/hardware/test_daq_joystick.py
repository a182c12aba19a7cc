"""The joystick core: calibration, mock sources and the DAQ source at its nidaqmx boundary."""

import math

import pytest

from tetrabot_ros.hardware import BackendError, BackendUnavailable
from tetrabot_ros.hardware.joystick import (aligned_start, AxisCalibration, create_source,
                                            DaqSource, FileSource, PatternSource, Sample)


def test_calibration_maps_1_to_5_volts_onto_minus_one_to_one():
    cal = AxisCalibration()
    assert [cal.axis(v) for v in (1.0, 2.0, 3.0, 4.5, 5.0)] == [-1.0, -0.5, 0.0, 0.75, 1.0]
    assert cal.axis(0.8) == -1.0 and cal.axis(5.25) == 1.0      # within the 0.25 V margin
    shifted = AxisCalibration(centre_v=2.9, span_v=1.9, invert=True)
    assert shifted.axis(4.8) == -1.0 and shifted.axis(2.9) == 0.0
    with pytest.raises(ValueError):
        AxisCalibration(span_v=0.0)
    with pytest.raises(ValueError, match='margin_v'):
        AxisCalibration(margin_v=-0.1)


@pytest.mark.parametrize('volts', [math.nan, math.inf, -math.inf, 0.0, 0.74, 5.26, 7.0])
def test_calibration_refuses_a_voltage_no_trimpot_gives(volts):
    """A NaN (broken wire) or a voltage beyond the span + margin is refused, not clamped."""
    with pytest.raises(ValueError, match=r'outside 0\.75\.\.5\.25 V'):
        AxisCalibration().axis(volts)
    with pytest.raises(ValueError, match='outside'):
        AxisCalibration(invert=True).axis(volts)
    assert AxisCalibration(margin_v=5.0).axis(0.0) == -1.0           # a wider margin admits it


def test_patterns():
    circle = PatternSource('circle', period_s=4.0)
    assert circle.sample(0.0) == Sample(5.0, 3.0, False)
    s = circle.sample(1.0)
    assert (s.vx, s.vy) == pytest.approx((3.0, 5.0))
    sweep = PatternSource('sweep', period_s=2.0)
    assert sweep.sample(0.0) == Sample(1.0, 3.0, False)
    assert sweep.sample(0.5).vx == pytest.approx(3.0)
    assert sweep.sample(1.5).vy == pytest.approx(3.0) and sweep.sample(1.5).vx == 3.0
    assert PatternSource('forward').sample(7.0) == Sample(3.0, 5.0, False)
    press = PatternSource('press', period_s=1.0)
    assert [press.sample(t).pressed for t in (0.1, 0.6, 1.1)] == [True, False, True]
    with pytest.raises(BackendUnavailable, match='pattern'):
        PatternSource('zigzag')


def test_file_source_holds_and_loops(tmp_path):
    path = tmp_path / 'joy.csv'
    path.write_text('t,vx,vy,switch\n0.0,3.0,3.0,0\n0.5,5.0,1.0,1\n# a comment\n1.0,1.0,5.0,0\n')
    src = create_source('mock', file=str(path), pattern='circle', period_s=4.0)
    assert isinstance(src, FileSource)
    assert src.sample(0.2) == Sample(3.0, 3.0, False)
    assert src.sample(0.7) == Sample(5.0, 1.0, True)
    assert src.sample(1.6) == Sample(5.0, 1.0, True)             # looped: 1.6 s -> 0.6 s
    bad = tmp_path / 'bad.csv'
    bad.write_text('0.0,3.0,x,0\n')
    with pytest.raises(BackendUnavailable, match='t,vx,vy,switch'):
        FileSource(bad)
    bad.write_text('1.0,3,3,0\n0.5,3,3,0\n')
    with pytest.raises(BackendUnavailable, match='ascending'):
        FileSource(bad)
    with pytest.raises(BackendUnavailable, match='cannot read'):
        FileSource(tmp_path / 'none.csv')


def test_single_row_file_holds_forever(tmp_path):
    path = tmp_path / 'one.csv'
    path.write_text('0,4,2,1\n')
    assert FileSource(path).sample(100.0) == Sample(4.0, 2.0, True)
    assert math.isinf(FileSource(path).period)


class FakeTask:
    """nidaqmx.Task stand-in: records channels, returns scripted reads."""

    created = []
    reads = {'ai': [1.5, 4.0], 'di': False}
    fail = False

    def __init__(self, new_task_name=''):
        self.kind, self.channels, self.closed = None, [], False
        owner = self

        class Collection:
            def __init__(self, kind):
                self.kind = kind

            def _add(self, name, **kwargs):
                owner.kind = self.kind
                owner.channels.append((name, kwargs))

            add_ai_voltage_chan = add_di_chan = _add

        self.ai_channels, self.di_channels = Collection('ai'), Collection('di')
        FakeTask.created.append(self)

    def read(self, number_of_samples_per_channel=None, timeout=10.0):
        if FakeTask.fail:
            from nidaqmx.errors import DaqError
            raise DaqError('Onboard device memory overflow', -200361)
        return FakeTask.reads[self.kind]

    def close(self):
        self.closed = True


@pytest.fixture
def fake_task(monkeypatch):
    nidaqmx = pytest.importorskip('nidaqmx')
    monkeypatch.setattr(FakeTask, 'created', [])
    monkeypatch.setattr(nidaqmx, 'Task', FakeTask)
    return FakeTask


def test_daq_source_reads_two_trimpots_and_an_active_low_switch(fake_task, monkeypatch):
    src = create_source('nidaqmx', ai_channels='Dev1/ai0:1', di_line='Dev1/port0/line3')
    ai, di = fake_task.created
    assert [name for name, _ in ai.channels] == ['Dev1/ai0', 'Dev1/ai1']
    assert ai.channels[0][1]['min_val'] == 0.0 and ai.channels[0][1]['max_val'] == 5.0
    assert di.channels == [('Dev1/port0/line3', {})]
    assert src.sample(0.0) == Sample(1.5, 4.0, True)         # line low = pressed
    monkeypatch.setitem(FakeTask.reads, 'di', True)
    assert src.sample(0.0).pressed is False
    monkeypatch.setattr(FakeTask, 'fail', True)
    with pytest.raises(BackendError, match='overflow'):
        src.sample(0.0)
    src.close()
    assert ai.closed and di.closed


def test_daq_source_needs_two_inputs(fake_task):
    with pytest.raises(BackendUnavailable, match='need 2'):
        DaqSource(ai_channels='Dev1/ai0')


def test_a_session_starts_on_the_next_whole_gait_period():
    assert aligned_start(3.2, 1.0) == 4.0 and aligned_start(5.0, 1.0) == 5.0
    assert aligned_start(2.9999999999, 1.0) == pytest.approx(3.0)   # float noise: at once
    assert aligned_start(3.2, 0.0) == 3.2                            # 0: no alignment
