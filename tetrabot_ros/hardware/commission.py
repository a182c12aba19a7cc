"""
Commissioning the 12 pressure channels: the step protocol and what its record shows.

:class:`Protocol` steps one channel at a time from the rest pressure to the step
pressure and back, the others held at rest. :func:`identify` takes the record
(commanded and measured pressure of all 12 channels) and measures, per channel, the
monitor's gain and offset against the command, the regulator's time constant and dead
time (the ITV3050 model of :mod:`.itv3050` fitted with scipy's least squares), the
steady-state error, the leak (the measured pressure's slope while the setpoint is
held), the noise, and which channels move when it steps (cross-talk).
:func:`judge` names the faults in words. No rclpy; the run itself, through the
driver's safety checks, is :mod:`tetrabot_ros.tools.commission`.
"""

from dataclasses import dataclass, field, replace
import math

import numpy as np
from scipy.optimize import least_squares

from .channels import ChannelMap
from .itv3050 import RegulatorBank
from ..model.pressure import PA_PER_BAR
from ..model.topology import channel_name, CHANNELS


@dataclass(frozen=True)
class Protocol:
    """The steps: pressures [bar], phase lengths [s] and the write rate [Hz]."""

    rest_bar: float = 0.5
    step_bar: float = 1.0
    settle_s: float = 1.0
    up_s: float = 2.0
    down_s: float = 1.5
    rate_hz: float = 50.0

    def __post_init__(self):
        """Raise ValueError unless the protocol can run."""
        values = (self.rest_bar, self.step_bar, self.settle_s, self.up_s, self.down_s,
                  self.rate_hz)
        if not all(math.isfinite(v) for v in values):
            raise ValueError('the commissioning pressures and times must be finite numbers')
        if not 0 <= self.rest_bar < self.step_bar:
            raise ValueError(f'the step pressure ({self.step_bar} bar) must exceed the rest '
                             f'pressure ({self.rest_bar} bar), which must be >= 0')
        if min(self.settle_s, self.up_s, self.down_s) < 10 / self.rate_hz or self.rate_hz <= 0:
            raise ValueError('every phase needs at least 10 writes: lengthen it or raise '
                             'the rate')

    @property
    def duration_s(self):
        """Return the length of the whole run [s]."""
        return self.settle_s + CHANNELS * (self.up_s + self.down_s)

    def step_times(self, channel):
        """Return (up, down, end) of ``channel``'s step [s from the start]."""
        up = self.settle_s + channel * (self.up_s + self.down_s)
        return up, up + self.up_s, up + self.up_s + self.down_s

    def setpoints_pa(self, t):
        """Return the 12 setpoints [Pa] the protocol asks for ``t`` seconds after the start."""
        bar = np.full(CHANNELS, self.rest_bar)
        if t >= self.settle_s:
            k = int((t - self.settle_s) // (self.up_s + self.down_s))
            if k < CHANNELS and t < self.step_times(k)[1]:
                bar[k] = self.step_bar
        return bar * PA_PER_BAR


@dataclass(frozen=True)
class Thresholds:
    """Where a measured value becomes a fault (fractions of the step, bar, bar/s)."""

    response: float = 0.5        # a channel follows at least this much of its own step
    crosstalk: float = 0.2       # another channel moving this much of the step: wiring
    slower: float = 1.5          # tau this many times the others' median: slow
    leak_bar_per_s: float = 0.05
    noise_bar: float = 0.02
    gain: float = 0.1            # |gain - 1|
    offset_bar: float = 0.05
    steady_bar: float = 0.05
    vented_bar: float = 0.1      # a channel that never reads above this gives no pressure


@dataclass
class ChannelResult:
    """What the run measured of one channel (bar, s; NaN where it did not respond)."""

    channel: int
    response: float
    gain: float = math.nan
    offset_bar: float = math.nan
    tau_s: float = math.nan
    dead_time_s: float = math.nan
    steady_error_bar: float = math.nan
    leak_bar_per_s: float = math.nan
    noise_bar: float = math.nan
    level_bar: float = math.nan

    @property
    def name(self):
        """Return the channel's name, e.g. L3M2."""
        return channel_name(self.channel)


@dataclass(frozen=True)
class Finding:
    """A fault: its kind, the channels it concerns and the sentence that names it."""

    kind: str
    channels: tuple
    text: str


@dataclass
class Identification:
    """The results of every channel, the response matrix and the faults found."""

    channels: list
    response: np.ndarray        # [k, j]: channel j's move on channel k's step, in steps
    findings: list = field(default_factory=list)


def _mean(t, values, window):
    mask = (t >= window[0]) & (t < window[1])
    return values[mask].mean(axis=0)


def _windows(protocol, k):
    """Return the (base, high, low) windows of channel ``k``'s step: late parts of phases."""
    up, down, end = protocol.step_times(k)
    before = protocol.settle_s if k == 0 else protocol.down_s
    return ((up - 0.4 * before, up), (down - 0.5 * protocol.up_s, down),
            (end - 0.5 * protocol.down_s, end))


def regulator_response(t, t_writes, setpoints, tau_s, dead_time_s):
    """Return the ITV3050 model's output at ``t`` to ``setpoints`` written at ``t_writes``."""
    bank = RegulatorBank(1, tau_s, dead_time_s, t0=t_writes[0], p0_pa=setpoints[0])
    out = np.empty(len(t))
    i = 0
    for n, ti in enumerate(t):
        while i < len(t_writes) and t_writes[i] <= ti:
            bank.set_target(t_writes[i], setpoints[i:i + 1])
            i += 1
        out[n] = bank.pressure(ti)[0]
    return out


def fit_step(t, commanded, measured):
    """
    Fit the regulator model to one step; return (gain, y0, tau_s, dead_time_s) in Pa and s.

    ``measured = y0 + gain * model(commanded - commanded[0])``, ``model`` the ITV3050
    model's response with time constant ``tau_s`` and dead time ``dead_time_s``.
    """
    rel = commanded - commanded[0]

    def residual(x):
        y0, gain, log_tau, dead = x
        return y0 + gain * regulator_response(t, t, rel, math.exp(log_tau), dead) - measured

    span = max(rel.max(), 1.0)
    x0 = (measured[0], (measured[-1] - measured[0]) / span, math.log(0.1), 0.02)
    low = (-np.inf, -np.inf, math.log(1e-3), 0.0)
    high = (np.inf, np.inf, math.log(20.0), 0.5)
    y0, gain, log_tau, dead = least_squares(residual, x0, bounds=(low, high),
                                            x_scale='jac').x
    return gain, y0, math.exp(log_tau), dead


def hold_slope(t, measured, windows):
    """Return (slope in the first window [Pa/s], rms about each window's line [Pa])."""
    slope, residuals = None, []
    for window in windows:
        mask = (t >= window[0]) & (t < window[1])
        line = np.polyfit(t[mask], measured[mask], 1)
        slope = line[0] if slope is None else slope
        residuals.append(measured[mask] - np.polyval(line, t[mask]))
    return slope, float(np.sqrt(np.mean(np.concatenate(residuals) ** 2)))


def identify(t, commanded, measured, protocol):
    """Return the :class:`Identification` of a run: ``t`` [s], (n, 12) arrays [Pa]."""
    t, commanded, measured = (np.asarray(a, dtype=float) for a in (t, commanded, measured))
    response = np.zeros((CHANNELS, CHANNELS))
    results = []
    for k in range(CHANNELS):
        base, high, low = _windows(protocol, k)
        step = _mean(t, commanded[:, k], high) - _mean(t, commanded[:, k], base)
        response[k] = (_mean(t, measured, high) - _mean(t, measured, base)) / step
        result = ChannelResult(k, response[k, k], level_bar=np.nanmax(measured[:, k]) /
                               PA_PER_BAR)
        steady = [_mean(t, measured[:, k] - commanded[:, k], w) for w in (base, high, low)]
        result.steady_error_bar = max(steady, key=abs) / PA_PER_BAR
        up, down, _ = protocol.step_times(k)
        mask = (t >= up - 0.1) & (t < down)
        gain, y0, tau, dead = fit_step(t[mask], commanded[mask, k], measured[mask, k])
        result.gain, result.tau_s, result.dead_time_s = gain, tau, dead
        result.offset_bar = (y0 - gain * commanded[mask, k][0]) / PA_PER_BAR
        slope, noise = hold_slope(t, measured[:, k], (high, base, low))
        result.leak_bar_per_s, result.noise_bar = -slope / PA_PER_BAR, noise / PA_PER_BAR
        results.append(result)
    return Identification(results, response)


def _names(channels):
    return ' and '.join(f'{k} ({channel_name(k)})' for k in channels)


def judge(ident, limits=Thresholds()):
    """Set and return ``ident.findings``: every fault the run shows, in words."""
    r, found = ident.response, []
    responds = np.diag(r) >= limits.response
    crossed = set()
    for k in range(CHANNELS):
        movers = [j for j in range(CHANNELS) if j != k and r[k, j] >= limits.crosstalk]
        for j in movers:
            if (min(k, j), max(k, j)) in crossed:
                continue
            crossed.add((min(k, j), max(k, j)))
            if not responds[k] and not responds[j] and r[j, k] >= limits.crosstalk:
                found.append(Finding('swapped', (k, j),
                                     f'channel {_names((k, j))}: outputs or monitors swapped'))
            else:
                found.append(Finding('crossed', (k, j), (
                    f'channel {_names((k, j))}: a step on {k} moves {j} by {r[k, j]:.0%} of '
                    'the step: an output or monitor wire is crossed or shared')))
    wired = {k for pair in crossed for k in pair}
    for res in ident.channels:
        k = res.channel
        if not responds[k] and k not in wired:
            if res.level_bar < limits.vented_bar:
                found.append(Finding('dead', (k,), f'channel {_names((k,))}: no response '
                                     '(regulator unpowered, tube off or wire open)'))
            else:
                found.append(Finding('stuck', (k,), (
                    f'channel {_names((k,))}: stuck at {res.level_bar:.2f} bar whatever it is '
                    'commanded (valve stuck or regulator frozen)')))
    clean = [res for res in ident.channels if responds[res.channel] and
             res.channel not in wired]
    for res in clean:
        found.extend(_channel_findings(res, clean, limits))
    ident.findings = found
    return found


def _channel_findings(res, clean, limits):
    """Return the findings of a channel that follows its own step."""
    name = f'channel {_names((res.channel,))}'
    out = []
    if res.noise_bar > limits.noise_bar:
        out.append(Finding('noisy', (res.channel,),
                           f'{name}: noisy monitor ({res.noise_bar:.3f} bar rms)'))
    if res.leak_bar_per_s > limits.leak_bar_per_s:
        out.append(Finding('leak', (res.channel,), (
            f'{name}: leaks {res.leak_bar_per_s:.2f} bar/s while the setpoint is held')))
        return out     # a leak spoils the fit and the levels: no more findings then
    others = np.median([o.tau_s for o in clean if o is not res] or [res.tau_s])
    if res.tau_s > limits.slower * others:
        out.append(Finding('slow', (res.channel,), (
            f'{name}: {res.tau_s / others:.1f}x slower than the others (time constant '
            f'{res.tau_s:.3f} s against {others:.3f} s)')))
    if abs(res.gain - 1) > limits.gain or abs(res.offset_bar) > limits.offset_bar:
        out.append(Finding('scaling', (res.channel,), (
            f'{name}: monitor reads gain {res.gain:.3f}, offset {res.offset_bar:+.3f} bar '
            'against the command (write the measured scaling back)')))
    elif abs(res.steady_error_bar) > limits.steady_bar:
        out.append(Finding('steady', (res.channel,), (
            f'{name}: steady-state error {res.steady_error_bar:+.3f} bar')))
    return out


def trusted(ident):
    """Return the results of the channels with no finding (their values can be written back)."""
    faulty = {k for f in ident.findings if f.kind != 'scaling' for k in f.channels}
    return [res for res in ident.channels if res.channel not in faulty]


def regulator_lag(ident):
    """Return (tau_s, dead_time_s): the medians over the trusted channels."""
    good = trusted(ident)
    if not good:
        raise ValueError('no channel passed: there is no regulator lag to write back')
    return (float(np.median([r.tau_s for r in good])),
            float(np.median([r.dead_time_s for r in good])))


def measured_scaling(channel_map, ident):
    """
    Return ``channel_map`` with the monitor range of each channel found off corrected.

    A monitor that reads ``offset + gain * p`` of a pressure ``p`` gets the range in
    which it reads ``p`` (to 0.1 mV); a channel within the thresholds, or with another
    fault, keeps its range.
    """
    scaling = list(channel_map.scaling)
    off = {k for f in ident.findings if f.kind == 'scaling' for k in f.channels}
    for res in trusted(ident):
        if res.channel not in off:
            continue
        s = scaling[res.channel]
        span = s.monitor_max_v - s.monitor_min_v
        low = s.monitor_min_v + res.offset_bar * PA_PER_BAR / s.full_scale_pa * span
        scaling[res.channel] = replace(s, monitor_min_v=round(low, 4),
                                       monitor_max_v=round(low + res.gain * span, 4))
    return ChannelMap(channel_map.backend_channel, tuple(scaling))


# --- the motion pass -------------------------------------------------------------------
@dataclass(frozen=True)
class MotionThresholds:
    """When a step's motion counts, and when it is its own muscle's (unit-vector changes)."""

    seen: float = 0.005          # the sensor's change on the expected step (0.3 degrees)
    moved: float = 0.3           # the measured change, a fraction of the expected one
    same: float = 0.8            # direction cosine of a change like the expected one


def motion_responses(t, motion, protocol):
    """Return each channel's step change of the motion sensor (12, 3): late hold - rest."""
    t, motion = np.asarray(t, dtype=float), np.asarray(motion, dtype=float)
    return np.array([_mean(t, motion, high) - _mean(t, motion, base)
                     for base, high, _ in (_windows(protocol, k) for k in range(CHANNELS))])


def _cos(a, b):
    return float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)))


def _passes(measured, expected, limits):
    """Return whether a step's ``measured`` change counts as its ``expected`` one."""
    return (np.linalg.norm(measured) >= limits.moved * np.linalg.norm(expected) and
            _cos(measured, expected) >= limits.same)


def blind_pairs(expected, limits=MotionThresholds()):
    """
    Return the channel pairs whose steps the motion pass does not tell apart.

    Those whose expected changes would each pass :func:`judge_motion`'s check for the
    other (alike in direction and size): their tubes swapped move the robot as expected.
    """
    return [(k, j) for k in range(CHANNELS) for j in range(k + 1, CHANNELS)
            if min(np.linalg.norm(expected[k]), np.linalg.norm(expected[j])) >= limits.seen
            and _passes(expected[j], expected[k], limits)
            and _passes(expected[k], expected[j], limits)]


def judge_motion(measured, expected, findings=(), limits=MotionThresholds()):
    """
    Return the motion pass's findings: steps that do not move the robot as their muscle should.

    ``measured`` and ``expected`` are :func:`motion_responses` of the run and of a healthy
    twin through the same protocol. A pair the pressure pass found swapped is told
    apart here: moving as each other's muscle, the outputs are swapped; as their own,
    the monitors.
    """
    out, wrong = [], {}
    for k in range(CHANNELS):
        e, m = expected[k], measured[k]
        if np.linalg.norm(e) < limits.seen or _passes(m, e, limits):
            continue
        like = [j for j in range(CHANNELS) if j != k and
                np.linalg.norm(expected[j]) >= limits.seen and _cos(m, expected[j]) >= limits.same]
        wrong[k] = like
    swapped = {f.channels for f in findings if f.kind == 'swapped'}
    for pair in sorted(swapped):
        k, j = pair
        if pair in blind_pairs(expected, limits):
            continue
        outputs = j in wrong.get(k, ()) and k in wrong.get(j, ())
        own = k not in wrong and j not in wrong
        if outputs or own:
            whose, which = ('the other', 'outputs') if outputs else ('its own', 'monitors')
            out.append(Finding(f'swapped_{which}', pair, (
                f'channel {_names(pair)}: each moves the robot as {whose} muscle should: the '
                f'{which} are swapped')))
        wrong.pop(k, None)
        wrong.pop(j, None)
    done = set()
    for k, like in sorted(wrong.items()):
        if k in done:
            continue
        partner = next((j for j in like if k in wrong.get(j, ())), None)
        if partner is not None:
            done.add(partner)
            out.append(Finding('swapped_tubes', (k, partner), (
                f"channel {_names((k, partner))}: each moves the robot as the other's muscle "
                'should: tubes swapped')))
        else:
            out.append(Finding('motion', (k,), (
                f'channel {_names((k,))}: the robot does not move as its muscle should (tube '
                'off, blocked or on another muscle)')))
    return out
