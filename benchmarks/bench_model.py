"""
Model speed: vectorised IK over 10^6 targets vs scipy brentq per point; one control tick.

Run: ``python benchmarks/bench_model.py [--targets N]``. Prints the figures and the
ratios to the baselines measured in the same run; goals from issue 2: IK under
0.15 s and 50x or more faster than brentq per point, a tick's median under 30 us.
"""

import argparse
import os
import time

os.environ.setdefault('OMP_NUM_THREADS', '1')
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

import numpy as np  # noqa: E402
from scipy.optimize import brentq  # noqa: E402

from tetrabot_ros.model.gait import Gait, GaitCommand, Mode  # noqa: E402
from tetrabot_ros.model.kinematics import g, limb_ik, PHI_STAR  # noqa: E402
from tetrabot_ros.model.params import load_params  # noqa: E402


def best_of(fn, repeat):
    """Return the shortest wall time of ``repeat`` calls of ``fn``."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def brentq_ik(x, y, L):
    """Baseline: theta analytic, phi by scipy's brentq one point at a time."""
    theta = np.arctan2(y, x)
    c = np.hypot(x, y) / L
    phi = np.array([brentq(lambda p, ci=ci: g(p) - ci, 0.0, PHI_STAR, xtol=1e-13) if ci > 0
                    else 0.0 for ci in c])
    return theta, phi


def main():
    """Run the benchmarks and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--targets', type=int, default=1_000_000)
    ap.add_argument('--baseline-points', type=int, default=3000)
    args = ap.parse_args()
    params = load_params()
    L = params.limb_length
    rng = np.random.default_rng(0)
    radius = rng.uniform(0.0, params.rho_max, args.targets)
    angle = rng.uniform(-np.pi, np.pi, args.targets)
    x, y = radius * np.cos(angle), radius * np.sin(angle)

    t_ik = best_of(lambda: limb_ik(x, y, L), 5)
    n_base = args.baseline_points
    t_base = best_of(lambda: brentq_ik(x[:n_base], y[:n_base], L), 3) * args.targets / n_base
    theta, phi = limb_ik(x[:n_base], y[:n_base], L)
    _, phi_ref = brentq_ik(x[:n_base], y[:n_base], L)
    print(f'IK, {args.targets} targets (rho <= {params.rho_max} m): {t_ik:.4f} s '
          f'(goal < 0.15 s)')
    print(f'  baseline brentq per point: {t_base:.2f} s (extrapolated from {n_base} points)')
    print(f'  ratio: {t_base / t_ik:.0f}x faster (goal >= 50x); '
          f'max |phi - brentq| = {np.max(np.abs(phi - phi_ref)):.2e} rad')

    gait = Gait(params)
    command = GaitCommand(Mode.FORWARD, 0.1, 0.08)
    ticks = []
    for k in range(20000):
        t0 = time.perf_counter()
        gait.step(k * params.tick, command)
        ticks.append(time.perf_counter() - t0)
    ticks = np.array(ticks[1000:]) * 1e6
    print(f'control tick (12 muscles from a command): median {np.median(ticks):.1f} us, '
          f'p99 {np.percentile(ticks, 99):.1f} us (goal: median < 30 us)')


if __name__ == '__main__':
    main()
