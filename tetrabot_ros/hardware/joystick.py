"""
The teleoperation joystick: two trimpots (1..5 V) and a push switch, and its sources.

A source gives :class:`Sample` voltages at a time ``t`` (seconds since start):
``nidaqmx`` reads the card (PCI-6221 ``Dev1/ai0:1`` and a digital line), ``mock``
plays a scripted ``pattern`` or a CSV ``file`` of ``t,vx,vy,switch`` rows.
:class:`AxisCalibration` turns a voltage into a Joy axis in [-1, 1] and refuses a
voltage that no working trimpot gives (:func:`~tetrabot_ros.model.joystick.axis_from_voltage`).
No rclpy.
"""

import bisect
import csv
from dataclasses import dataclass
import math

from .base import BackendUnavailable, Option
from .ni import call, import_nidaqmx, open_task, physical_channels
from ..model.joystick import axis_from_voltage, VOLTAGE_MARGIN_V

PATTERNS = ('centre', 'circle', 'sweep', 'forward', 'press')


@dataclass(frozen=True)
class Sample:
    """Trimpot voltages and the switch state."""

    vx: float
    vy: float
    pressed: bool


@dataclass(frozen=True)
class AxisCalibration:
    """
    Voltage to axis: ``(v - centre_v) / span_v`` held in [-1, 1], negated if ``invert``.

    A voltage more than ``margin_v`` beyond the span, or not finite, raises ValueError.
    """

    centre_v: float = 3.0
    span_v: float = 2.0
    invert: bool = False
    margin_v: float = VOLTAGE_MARGIN_V

    def __post_init__(self):
        """Refuse a span that is not positive and a margin that is negative or not finite."""
        if not (math.isfinite(self.span_v) and self.span_v > 0):
            raise ValueError(f'span_v must be > 0, got {self.span_v}')
        if not (math.isfinite(self.margin_v) and self.margin_v >= 0):
            raise ValueError(f'margin_v must be >= 0, got {self.margin_v}')
        if not math.isfinite(self.centre_v):
            raise ValueError(f'centre_v must be finite, got {self.centre_v}')

    def axis(self, volts):
        """Return the axis value of ``volts``; raise ValueError if they are refused."""
        value = float(axis_from_voltage(volts, self.centre_v, self.span_v, self.margin_v))
        return -value if self.invert else value


class PatternSource:
    """Scripted trimpot voltages around the centre, repeating every ``period_s``."""

    options = {
        'pattern': Option('circle', f'scripted pattern: {", ".join(PATTERNS)}'),
        'file': Option('', 'CSV of t,vx,vy,switch rows to play instead (looped)'),
        'period_s': Option(4.0, 'pattern period', 's'),
        'centre_v': Option(3.0, 'pattern centre', 'V'),
        'amplitude_v': Option(2.0, 'pattern amplitude', 'V'),
    }

    def __init__(self, pattern='circle', period_s=4.0, centre_v=3.0, amplitude_v=2.0):
        if pattern not in PATTERNS:
            raise BackendUnavailable(f'mock.pattern must be one of {", ".join(PATTERNS)}')
        if not period_s > 0:
            raise BackendUnavailable('mock.period_s must be > 0')
        self.pattern, self.period, self.c, self.a = pattern, period_s, centre_v, amplitude_v

    def sample(self, t):
        """Return the sample at ``t``."""
        phase = (t % self.period) / self.period
        c, a = self.c, self.a
        if self.pattern == 'circle':
            angle = 2 * math.pi * phase
            return Sample(c + a * math.cos(angle), c + a * math.sin(angle), False)
        if self.pattern == 'sweep':  # x from -a to +a in the first half, then y
            ramp = c - a + 4 * a * (phase % 0.5)
            return Sample(ramp, c, False) if phase < 0.5 else Sample(c, ramp, False)
        if self.pattern == 'forward':
            return Sample(c, c + a, False)
        return Sample(c, c, self.pattern == 'press' and phase < 0.5)


def aligned_start(t, step):
    """Return the first multiple of ``step`` at or after ``t`` (``t`` itself if step is 0)."""
    if step <= 0:
        return t
    return math.ceil(t / step - 1e-9) * step


class FileSource:
    """Samples from a CSV file (``t,vx,vy,switch``, t ascending), held and looped."""

    def __init__(self, path):
        try:
            with open(path, newline='', encoding='utf-8') as stream:
                rows = [r for r in csv.reader(stream) if r and not r[0].lstrip().startswith('#')]
        except OSError as err:
            raise BackendUnavailable(f'cannot read joystick file {path}: {err.strerror}') from None
        if rows and rows[0][0].strip() == 't':
            rows = rows[1:]
        try:
            data = [(float(t), float(vx), float(vy), bool(int(sw))) for t, vx, vy, sw in rows]
        except ValueError:
            raise BackendUnavailable(
                f'{path}: rows must be t,vx,vy,switch (numbers, switch 0 or 1)') from None
        if not data or any(b[0] < a[0] for a, b in zip(data, data[1:])):
            raise BackendUnavailable(f'{path}: needs rows with ascending t')
        self.times = [row[0] for row in data]
        self.samples = [Sample(*row[1:]) for row in data]
        self.period = self.times[-1] if self.times[-1] > 0 else math.inf

    def sample(self, t):
        """Return the last row at or before ``t`` (wrapped into the file's duration)."""
        t = t % self.period if math.isfinite(self.period) else t
        return self.samples[max(0, bisect.bisect_right(self.times, t) - 1)]


class DaqSource:
    """The joystick on an NI card: two analog inputs and one digital line."""

    options = {
        'ai_channels': Option('Dev1/ai0:1', 'analog inputs of the x and y trimpots'),
        'di_line': Option('Dev1/port0/line0', 'digital line of the push switch'),
        'ai_terminal_config': Option('RSE', 'RSE, NRSE, DIFF, PSEUDO_DIFF or DEFAULT'),
        'switch_active_low': Option(True, 'the switch pulls the line low when pressed'),
    }

    def __init__(self, ai_channels='Dev1/ai0:1', di_line='Dev1/port0/line0',
                 ai_terminal_config='RSE', switch_active_low=True):
        self._daq = nidaqmx = import_nidaqmx()
        names = physical_channels(nidaqmx, ai_channels, 2, 'ai_channels')[:2]
        try:
            terminal = nidaqmx.constants.TerminalConfiguration[ai_terminal_config]
        except KeyError:
            raise BackendUnavailable(
                f'ai_terminal_config {ai_terminal_config!r} is not a terminal configuration'
            ) from None
        self._active_low = switch_active_low

        def add_ai(task):
            for name in names:
                task.ai_channels.add_ai_voltage_chan(name, terminal_config=terminal,
                                                     min_val=0.0, max_val=5.0)

        self._ai = open_task(nidaqmx, add_ai, ai_channels)
        try:
            self._di = open_task(nidaqmx, lambda task: task.di_channels.add_di_chan(di_line),
                                 di_line)
        except BackendUnavailable:
            self._ai.close()
            raise

    def sample(self, t):
        """Read the card now (``t`` is not used: the card is the clock)."""
        vx, vy = call(self._daq, 'joystick analog read', self._ai.read)
        level = bool(call(self._daq, 'joystick switch read', self._di.read))
        return Sample(float(vx), float(vy), level != self._active_low)

    def close(self):
        """Close the DAQmx tasks."""
        self._ai.close()
        self._di.close()


SOURCES = {'mock': PatternSource, 'nidaqmx': DaqSource}


def create_source(kind, **options):
    """Return the joystick source ``kind`` (mock or nidaqmx) built from ``options``."""
    if kind not in SOURCES:
        raise BackendUnavailable(f'unknown joystick source {kind!r}; choose mock or nidaqmx')
    if kind == 'mock':
        path = options.pop('file', '')
        if path:
            return FileSource(path)
    return SOURCES[kind](**options)
