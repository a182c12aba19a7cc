"""A bank of SMC ITV3050 regulators: dead time, first-order lag, DAC/ADC quantisation."""

from collections import deque

import numpy as np


def quantise(volts, min_v=-10.0, max_v=10.0, bits=16):
    """Return ``volts`` as a converter of ``bits`` over [min_v, max_v] renders them."""
    steps = 2 ** bits - 1
    code = np.round((np.clip(volts, min_v, max_v) - min_v) / (max_v - min_v) * steps)
    return min_v + code * (max_v - min_v) / steps


class RegulatorBank:
    """
    Output pressures of ``n`` regulators following their setpoints.

    A setpoint acts after ``dead_time_s``; the output then approaches it with
    time constant ``tau_s`` (exact solution between setpoint changes), one for all
    regulators or one each (an array of ``n``).
    """

    def __init__(self, n, tau_s=0.1, dead_time_s=0.02, t0=0.0, p0_pa=0.0):
        if np.any(np.asarray(tau_s) <= 0) or dead_time_s < 0:
            raise ValueError('tau_s must be > 0 and dead_time_s >= 0')
        self.tau_s = tau_s
        self.dead_time_s = dead_time_s
        self._t = t0
        self._p = np.full(n, float(p0_pa))
        self._target = self._p.copy()
        self._pending = deque()

    def set_target(self, t, target_pa):
        """Give every regulator a new setpoint at time ``t``."""
        self._apply_until(t)
        self._pending.append((t + self.dead_time_s, np.array(target_pa, dtype=float)))

    def pressure(self, t):
        """Return the output pressures at time ``t`` (not earlier than the last call)."""
        self._apply_until(t)
        self._advance(t)
        return self._p.copy()

    def _apply_until(self, t):
        while self._pending and self._pending[0][0] <= t:
            t_act, target = self._pending.popleft()
            self._advance(t_act)
            self._target = target

    def _advance(self, t):
        dt = t - self._t
        if dt > 0:
            self._p += (self._target - self._p) * -np.expm1(-dt / self.tau_s)
            self._t = t
