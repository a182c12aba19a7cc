"""
The mock backend: twelve simulated ITV3050s, a write record, fault injection.

Setpoints go through the channel map to volts, are quantised like a 16-bit
analog output, drive a :class:`RegulatorBank`, and come back through the
monitor output (quantised like a 16-bit analog input) as measured pressure.

``record_path`` appends every write that reached the regulators to a CSV file
(``t_s`` monotonic, then the 12 pressures in Pa as received) and ``# closed`` on
close, flushed line by line so another process can follow it; read it with
:func:`read_record`. Faults, counted in writes so tests are deterministic:
``write_error`` (writes after ``fault_after`` fail, ``fault_count`` of them or all
if 0), ``stuck`` (``stuck_channel`` keeps its setpoint), ``link_lost`` (read-back
stops: ``read`` raises LinkLost; writes still arrive). The channel faults of
:mod:`.channel_faults` (``swapped_outputs``, ``swapped_monitors``, ``dead``, ``slow``,
``leak``, ``noisy``, ``monitor_gain``) act from the first write on ``fault_channel`` (and
``fault_other_channel``), with ``fault_size``. ``regulator_map`` (default: the channel
map) is the regulators' own monitor scaling, for a channel map that is not the rig's.
"""

from dataclasses import dataclass
import math
import time

import numpy as np

from .base import Backend, BackendError, BackendUnavailable, LinkLost, Option
from .channel_faults import CHANNEL_FAULTS, ChannelFault
from .itv3050 import quantise, RegulatorBank
from ..model.topology import channel_name, CHANNELS

#: The channel faults the mock takes from :mod:`.channel_faults`; its ``stuck`` is its own
#: (after ``fault_after`` writes, on ``stuck_channel``); it has no muscles to swap tubes of.
MOCK_CHANNEL_FAULTS = tuple(f for f in CHANNEL_FAULTS if f not in ('stuck', 'swapped_tubes'))
FAULTS = ('', 'write_error', 'stuck', 'link_lost') + MOCK_CHANNEL_FAULTS
CLOSED_MARK = '# closed'


class MockBackend(Backend):
    """Simulated regulators with optional recording and fault injection."""

    name = 'mock'
    options = {
        'tau_s': Option(0.1, 'regulator time constant', 's'),
        'dead_time_s': Option(0.02, 'regulator dead time', 's'),
        'output_min_v': Option(-10.0, 'analog output and input range, low end', 'V'),
        'output_max_v': Option(10.0, 'analog output and input range, high end', 'V'),
        'bits': Option(16, 'converter resolution', 'bits'),
        'record_path': Option('', 'append every write to this CSV file (empty: off)'),
        'fault': Option('', 'inject a fault: write_error, stuck, link_lost, or a channel '
                            'fault: swapped_outputs, swapped_monitors, dead, slow, leak, noisy, '
                            'monitor_gain (empty: none)'),
        'fault_after': Option(0, 'number of good writes before the fault starts'),
        'fault_count': Option(0, 'write_error: number of failing writes (0: all)'),
        'stuck_channel': Option(0, 'stuck: physical channel index that stops following'),
        'fault_channel': Option(0, 'channel fault: its physical channel index (of a swapped '
                                   'pair, the first)'),
        'fault_other_channel': Option(1, 'swapped_outputs, swapped_monitors: the second '
                                         'channel of the pair'),
        'fault_size': Option(0.0, 'slow: time-constant factor (3), leak: loss in bar/s (0.2), '
                                  'noisy: rms in bar (0.05), monitor_gain: the gain (1.2); 0: '
                                  'the default in brackets'),
    }

    def __init__(self, channel_map, tau_s=0.1, dead_time_s=0.02, output_min_v=-10.0,
                 output_max_v=10.0, bits=16, record_path='', fault='', fault_after=0,
                 fault_count=0, stuck_channel=0, fault_channel=0, fault_other_channel=1,
                 fault_size=0.0, clock=time.monotonic, regulator_map=None):
        super().__init__(channel_map)
        if fault not in FAULTS:
            raise BackendUnavailable(f'mock.fault must be one of {FAULTS}, got {fault!r}')
        self.channel_fault = None
        if fault in MOCK_CHANNEL_FAULTS:
            try:
                self.channel_fault = ChannelFault(fault, fault_channel, fault_other_channel,
                                                  fault_size)
            except ValueError as err:
                raise BackendUnavailable(f'mock.fault {err}') from None
            tau_s = self.channel_fault.regulator_tau(tau_s)
        if not 0 <= stuck_channel < CHANNELS:
            raise BackendUnavailable(f'mock.stuck_channel must be 0..{CHANNELS - 1}')
        for key, value in (('tau_s', np.max(tau_s)), ('dead_time_s', dead_time_s)):
            if not math.isfinite(value):
                raise BackendUnavailable(f'mock.{key} must be a finite number, not {value}')
        if not (output_max_v > output_min_v and 1 <= bits <= 32):
            raise BackendUnavailable('mock output range or bits are not usable')
        try:
            self.bank = RegulatorBank(CHANNELS, tau_s, dead_time_s, t0=clock())
        except ValueError as err:
            raise BackendUnavailable(f'mock: {err}') from None
        self._range = (output_min_v, output_max_v, bits)
        self._fault, self._fault_after, self._fault_count = fault, fault_after, fault_count
        self._stuck = stuck_channel
        self._clock = clock
        self._regulator_map = regulator_map or channel_map   # the monitors' own scaling
        self._good_writes = 0
        self._failed_writes = 0
        self._stuck_value = None
        self._record = None
        if record_path:
            try:
                self._record = open(record_path, 'a', buffering=1, encoding='ascii')
            except OSError as err:
                raise BackendUnavailable(
                    f'mock: cannot open record_path {record_path}: {err.strerror}') from None
            names = ','.join(f'{channel_name(i)}_pa' for i in range(CHANNELS))
            self._record.write(f'# t_s,{names}\n')

    def _faulty(self):
        return self._fault and self._good_writes >= self._fault_after

    def write(self, pressures_pa):
        """Quantise the setpoints, feed the regulator model and record them."""
        if self._fault == 'write_error' and self._faulty() and (
                not self._fault_count or self._failed_writes < self._fault_count):
            self._failed_writes += 1
            raise BackendError('mock: injected write error')
        t = self._clock()
        volts = quantise(self.channel_map.to_volts(pressures_pa), *self._range)
        target = self.channel_map.from_volts(volts)
        if self.channel_fault is not None:
            target = self.channel_fault.to_regulators(t, target, self.bank.dead_time_s)
        if self._fault == 'stuck' and self._faulty():
            if self._stuck_value is None:
                self._stuck_value = self.bank.pressure(t)[self._stuck]
            target[self._stuck] = self._stuck_value
        self.bank.set_target(t, target)
        self._good_writes += 1
        if self._record is not None:
            row = ','.join(map(repr, np.asarray(pressures_pa, dtype=float).tolist()))
            self._record.write(f'{t:.6f},{row}\n')

    def read(self):
        """Return the pressures the monitor outputs show now."""
        if self._fault == 'link_lost' and self._faulty():
            raise LinkLost('mock: injected link loss, no read-back from the regulators')
        t = self._clock()
        pressures = self.bank.pressure(t)
        fault = self.channel_fault
        if fault is not None:
            pressures = fault.to_monitors(fault.at_outlets(t, pressures))
        monitor = self._regulator_map.to_monitor_volts(pressures)
        return self.channel_map.from_monitor_volts(quantise(monitor, *self._range))

    def close(self):
        """Mark the record closed."""
        if self._record is not None:
            self._record.write(CLOSED_MARK + '\n')
            self._record.close()
            self._record = None


@dataclass
class Record:
    """A mock write record: times (s), pressures (n x 12, Pa), whether it ends closed."""

    t: np.ndarray
    pa: np.ndarray
    closed: bool


def read_record(path):
    """
    Return the Record in ``path``; a partly written last line is left out.

    ``closed`` is true when the close mark follows the last write.
    """
    t, rows, closed = [], [], False
    with open(path, encoding='ascii') as stream:
        for line in stream:
            if line.startswith(CLOSED_MARK):
                closed = True
            if line.startswith('#') or not line.endswith('\n'):
                continue
            fields = [float(f) for f in line.split(',')]
            if len(fields) != CHANNELS + 1:
                raise ValueError(f'{path}: a row of {len(fields)} fields: {line!r}')
            closed = False
            t.append(fields[0])
            rows.append(fields[1:])
    return Record(np.array(t), np.array(rows).reshape(-1, CHANNELS), closed)
