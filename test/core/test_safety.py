"""Command validation, slew limiting, staleness and e-stop (tetrabot_ros.core.safety)."""

import math

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

from tetrabot_ros.core.safety import (DropCounter, Limits, Refused, SafetyClock, SlewLimiter,
                                      State, Supervisor, TrackingMonitor, validate)

LIMITS = Limits(min_pa=0.0, max_pa=3e5, slew_pa_per_s=10e5, command_timeout_s=0.5,
                safe_pa=0.5e5)
SAFE = np.full(12, 0.5e5)


@pytest.mark.parametrize('values, kind, message', [
    ([1e5] * 11, 'length', 'wrong length: 11 values'),
    ([1e5] * 13, 'length', 'wrong length: 13 values'),
    ([], 'length', 'wrong length: 0 values'),
    ([[1e5] * 12], 'length', 'wrong length'),
    ([1e5] * 5 + [math.nan] + [1e5] * 6, 'finite', 'non-finite value at L2M3'),
    ([math.inf] + [1e5] * 11, 'finite', 'L1M1'),
    ([1e5] * 11 + [-math.inf], 'finite', 'L4M3'),
    ([1e5] * 3 + [3.0001e5] + [1e5] * 8, 'range', 'L2M1 = 3.0001 bar outside'),
    ([-1.0] + [1e5] * 11, 'range', 'L1M1'),
    (['a'] * 12, 'type', 'not numbers'),
    ([None] * 12, 'finite', 'non-finite'),
])
def test_validate_refuses_with_the_reason(values, kind, message):
    with pytest.raises(Refused, match=message) as info:
        validate(values, LIMITS)
    assert info.value.kind == kind


def test_range_refusal_prints_enough_digits_to_see_the_excess():
    with pytest.raises(Refused) as info:
        validate([300001.0] + [1e5] * 11, LIMITS)
    assert str(info.value) == 'L1M1 = 3.00001 bar outside [0, 3] bar'
    with pytest.raises(Refused) as info:
        validate([1e5] * 11 + [-0.1], LIMITS)
    assert str(info.value) == 'L4M3 = -1e-06 bar outside [0, 3] bar'


def test_validate_accepts_the_limits_themselves():
    values = [0.0, 3e5] * 6
    assert validate(values, LIMITS).tolist() == values


@pytest.mark.parametrize('kwargs', [
    {'min_pa': 2e5, 'max_pa': 1e5}, {'safe_pa': 4e5}, {'min_pa': 1e5, 'safe_pa': 0.0},
    {'slew_pa_per_s': 0.0}, {'command_timeout_s': -1.0}, {'max_pa': math.inf},
    {'min_pa': -1.0},
])
def test_inconsistent_limits_are_refused(kwargs):
    with pytest.raises(ValueError):
        Limits(**kwargs)


def test_slew_limiter_reaches_exactly_or_limits():
    slew = SlewLimiter(10.0, [0.0, 0.0, 5.0])
    value, limited = slew.step(np.array([0.5, 3.0, 4.9]), 0.1)
    assert value.tolist() == [0.5, 1.0, 4.9]
    assert limited.tolist() == [False, True, False]
    value, limited = slew.step(np.array([0.5, 3.0, 4.9]), 1.0)
    assert value.tolist() == [0.5, 3.0, 4.9] and not limited.any()


def test_commands_are_slew_limited_and_refusals_change_nothing():
    sup = Supervisor(LIMITS, now=0.0)
    assert sup.state is State.WAITING and sup.step(0.0).tolist() == SAFE.tolist()
    assert sup.command([2.5e5] * 12, now=0.0)
    assert sup.step(0.1) == pytest.approx(np.full(12, 1.5e5))      # 0.5 + 10 bar/s * 0.1 s
    assert sup.saturations.tolist() == [1] * 12
    assert not sup.command([2.5e5] * 11, now=0.1)
    assert not sup.command([math.nan] * 12, now=0.1)
    assert (sup.refused, sup.accepted) == (2, 1)
    assert sup.last_refusal.kind == 'finite'
    assert sup.target.tolist() == [2.5e5] * 12
    assert sup.step(0.2) == pytest.approx(np.full(12, 2.5e5))
    assert sup.state is State.ACTIVE


def test_stale_commands_ramp_to_safe_and_refusals_do_not_refresh():
    sup = Supervisor(Limits(slew_pa_per_s=1e5, command_timeout_s=0.5, safe_pa=0.5e5), now=0.0)
    sup.command([2.5e5] * 12, now=0.0)
    assert sup.step(0.3) == pytest.approx(np.full(12, 0.8e5))
    assert sup.state is State.ACTIVE
    sup.command([math.inf] * 12, now=0.45)             # refused: no refresh
    out = sup.step(0.51)
    assert sup.state is State.STALE
    assert out == pytest.approx(np.full(12, 0.8e5 - 1e5 * 0.21))    # back through the slew
    assert sup.step(1.0).tolist() == SAFE.tolist()
    assert sup.command_age(1.0) == pytest.approx(1.0)
    assert sup.command([0.6e5] * 12, now=1.0)
    assert sup.state is State.ACTIVE
    assert sup.step(1.1).tolist() == [0.6e5] * 12


def test_estop_latches_safe_at_once_until_reset_and_a_fresh_command():
    sup = Supervisor(LIMITS, now=0.0)
    sup.command([3e5] * 12, now=0.0)
    sup.step(1.0)
    assert sup.estop().tolist() == SAFE.tolist()            # immediate, no slew
    assert sup.state is State.ESTOP
    assert not sup.command([3e5] * 12, now=1.1)
    assert sup.ignored == 1
    assert sup.step(2.0).tolist() == SAFE.tolist()
    assert sup.reset()
    assert sup.state is State.WAITING and sup.target is None
    assert sup.step(3.0).tolist() == SAFE.tolist()           # old command not resumed
    assert sup.command([1e5] * 12, now=3.0)
    assert sup.step(3.01) == pytest.approx(np.full(12, 0.6e5))


def test_fault_is_for_good():
    sup = Supervisor(LIMITS, now=0.0)
    sup.command([3e5] * 12, now=0.0)
    sup.step(1.0)
    assert sup.fault().tolist() == SAFE.tolist()
    assert not sup.reset()
    sup.estop()
    assert sup.state is State.FAULT
    assert not sup.command([1e5] * 12, now=1.1)
    assert sup.step(1.2).tolist() == SAFE.tolist()


def test_reset_without_estop_changes_nothing():
    sup = Supervisor(LIMITS, now=0.0)
    sup.command([1e5] * 12, now=0.0)
    assert sup.reset() and sup.state is State.ACTIVE


def test_tracking_monitor_flags_only_persistent_errors():
    mon = TrackingMonitor(tolerance_pa=0.3e5, timeout_s=1.0)
    set_, meas = np.full(12, 2e5), np.full(12, 2e5)
    meas[4] = 0.5e5
    assert not mon.update(set_, meas, 0.0).any()
    assert not mon.update(set_, meas, 0.9).any()
    assert np.flatnonzero(mon.update(set_, meas, 1.1)).tolist() == [4]
    meas[4] = 2e5
    assert not mon.update(set_, meas, 1.2).any()
    meas[4] = 0.0
    assert not mon.update(set_, meas, 1.3).any()           # the clock starts again


@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf])
def test_tracking_monitor_counts_a_non_finite_measurement_as_off(bad):
    mon = TrackingMonitor(tolerance_pa=0.3e5, timeout_s=1.0)
    set_, meas = np.full(12, 2e5), np.full(12, 2e5)
    meas[7] = bad
    assert not mon.update(set_, meas, 0.0).any()
    assert np.flatnonzero(mon.update(set_, meas, 1.1)).tolist() == [7]


@pytest.mark.parametrize('tolerance, timeout', [
    (math.nan, 1.0), (0.3e5, math.nan), (-1.0, 1.0), (0.3e5, -1.0), (math.inf, 1.0)])
def test_tracking_monitor_refuses_unusable_settings(tolerance, timeout):
    with pytest.raises(ValueError, match='tracking'):
        TrackingMonitor(tolerance, timeout)


def test_drop_counter_counts_the_gaps_of_one_publisher():
    drops = DropCounter()
    for seq in [5, 6, 7, 10, 11, 20]:       # the first number only starts the count
        drops.update(seq)
    assert drops.dropped == 2 + 8 and drops.uncounted == 0
    for seq in [1, 2, 4]:                   # a new (restarted) publisher numbers from 1
        drops.update(seq)
    assert drops.dropped == 11
    drops.update(None)                      # a middleware that does not number
    drops.update(6)
    assert drops.dropped == 12


def test_drop_counter_does_not_guess_while_publishers_interleave():
    drops = DropCounter()
    asked = []

    def publishers():
        asked.append(1)
        return 2

    for seq in [1, 2, 3]:
        drops.update(seq, publishers)
    assert not asked                        # only a gap asks how many publish
    for seq in [100, 4, 101]:
        drops.update(seq, publishers)
    assert drops.dropped == 0 and drops.uncounted == 2 and len(asked) == 2


floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
commands = st.one_of(
    st.lists(floats, min_size=12, max_size=12),
    st.lists(st.floats(-1e5, 4e5), min_size=12, max_size=12),
    st.lists(floats, min_size=0, max_size=14))
ops = st.lists(st.one_of(
    st.tuples(st.just('command'), commands),
    st.tuples(st.just('step'), st.floats(0.0, 1.0)),
    st.tuples(st.just('estop'), st.none()),
    st.tuples(st.just('reset'), st.none()),
    st.tuples(st.just('fault'), st.none())), max_size=40)


@settings(max_examples=300, deadline=None)
@given(ops)
def test_fuzz_outputs_stay_finite_in_range_and_slew_limited(sequence):
    now = 0.0
    sup = Supervisor(LIMITS, now)
    last, last_t = sup.output, now
    for op, arg in sequence:
        jumped = False
        if op == 'command':
            if sup.command(arg, now):
                out = sup.step(now)
            else:
                out = sup.output
        elif op == 'step':
            now += arg
            out = sup.step(now)
        elif op in ('estop', 'fault'):
            out = getattr(sup, op)()
            jumped = True
        else:
            sup.reset()
            out = sup.output
        assert out.shape == (12,) and np.isfinite(out).all()
        assert (out >= LIMITS.min_pa).all() and (out <= LIMITS.max_pa).all()
        if jumped or sup.latched:
            assert out.tolist() == SAFE.tolist()
        else:
            assert (np.abs(out - last) <= LIMITS.slew_pa_per_s * (now - last_t) + 1e-6).all()
        last, last_t = out, now


def test_safety_clock_follows_a_slow_sim_clock_not_the_wall():
    clock = SafetyClock(stall_s=1.0)
    assert clock.now(5.0, 100.0) == 5.0
    for k in range(1, 101):                      # sim time at 0.5x real time, 10 ms steps
        t = clock.now(5.0 + 0.005 * k, 100.0 + 0.01 * k)
    assert t == pytest.approx(5.5) and not clock.stalled(101.0)


def test_a_stalled_clock_lets_the_wall_clock_expire_the_command():
    clock, sup = SafetyClock(stall_s=1.0), Supervisor(LIMITS, 0.0)
    now = clock.now(10.0, 0.0)
    assert sup.command(np.full(12, 2e5), now) and not clock.started
    assert clock.now(10.0, 0.9) == 10.0 and not clock.stalled(0.9)   # within the grace
    assert clock.now(10.0, 1.2) == pytest.approx(10.2) and clock.stalled(1.2)
    now = clock.now(10.0, 1.6)
    assert now == pytest.approx(10.6)
    sup.step(now)
    assert sup.state is State.STALE                                 # 0.6 s > the 0.5 s timeout
    assert clock.still_for(1.6) == pytest.approx(1.6)
    assert clock.now(10.01, 1.7) == pytest.approx(10.61)            # moving again: follows it
    assert not clock.stalled(1.7) and clock.started


def test_the_safety_clock_never_goes_back():
    clock = SafetyClock(stall_s=0.5)
    clock.now(30.0, 0.0)
    assert clock.now(0.0, 0.1) == 30.0                              # the twin restarted at 0
    assert clock.now(0.2, 0.2) == pytest.approx(30.2)
    assert clock.now(0.2, 0.1) == pytest.approx(30.2)               # an older wall reading
    with pytest.raises(ValueError):
        SafetyClock(stall_s=0.0)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(st.floats(0, 100), st.floats(0, 1)), min_size=1, max_size=30))
def test_the_safety_clock_is_monotonic(readings):
    clock, wall, times = SafetyClock(stall_s=0.3), 0.0, []
    for c, dw in readings:
        wall += dw
        times.append(clock.now(c, wall))
    assert all(b >= a for a, b in zip(times, times[1:]))
