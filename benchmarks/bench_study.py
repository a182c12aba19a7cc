"""
The robustness study's cost: one run against bare ``mj_step``, and the study's wall time.

Run: ``python benchmarks/bench_study.py [--n N] [--seconds S] [--repeat R] [--jobs J]``.

1. One run of the study (sample 0 of ``--seed``, forward at rho 0.08 m, ``--seconds``
   after the 1 s settle) as the study runs it (``study._timed_case``: the twin built for
   the sample, the gait through the pressure path, the twin closed), in CPU seconds per
   simulated second. The same run's gait alone (bench_twin.py's ``twin_run``, the twin
   built outside the timing), and the baseline in the same run: bare ``mj_step`` of the
   same model replaying the servo targets the twin set, which must end in the same state
   (bench_twin.py's ``bare_run``). Ratios are against that baseline.
2. The study of ``--n`` samples (every mode at rho 0.08 m and rho_max, ``--seconds``
   each) with jobs 1 and with ``--jobs``, wall seconds, and their ratio; then, as an
   extrapolation (the runs are independent, so the wall time grows with their number),
   the study at N = 64 against the goal: under 10 minutes on this 2-core machine.

The load average is printed before and after: other jobs on a shared machine lengthen
the wall times, not the CPU ones.
"""

import argparse
import os
import statistics
import sys
import time

from bench_twin import bare_run, twin_run

GOAL_N = 64
GOAL_WALL_S = 600.0


def study_run(physics, case, params, seconds):
    """Return the CPU seconds per simulated second of one run as the study runs it."""
    from tetrabot_ros.sim.study import _timed_case

    _, _, motion, cpu_s, _ = _timed_case((0, 0, physics, case, params, seconds, 1.0))
    return cpu_s / (1.0 + seconds)


def per_sim_s(rtfs):
    """Return the best (least) CPU seconds per simulated second of per-CPU-second rtfs."""
    return 1.0 / max(r[0] for r in rtfs)


def study_wall(n, seed, params, seconds, jobs):
    """Return (wall s, runs, CPU s of the runs) of the study of ``n`` samples in ``jobs``."""
    from tetrabot_ros.sim.study import run_study

    start = time.perf_counter()
    study = run_study(n, seed, params, 0.08, seconds, jobs=jobs)
    return (time.perf_counter() - start, len(study.cases) * n,
            sum(sum(row) for row in study.cpu_s))


def main():
    """Print one run's cost against bare mj_step, and the study's wall time by jobs."""
    from tetrabot_ros.model.params import load_params
    from tetrabot_ros.sim.study import cases, sample_physics
    from tetrabot_ros.sim.twin import Twin

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--n', type=int, default=4, help='samples of the timed study')
    ap.add_argument('--seconds', type=float, default=5.0, help='simulated seconds per run')
    ap.add_argument('--repeat', type=int, default=3, help='repeats of the one-run figures')
    ap.add_argument('--jobs', type=int, default=2, help='processes of the parallel study')
    ap.add_argument('--seed', type=int, default=0, help='seed of the samples')
    args = ap.parse_args()
    params = load_params()
    physics = sample_physics(1, args.seed)[0]
    case = cases(0.08, params.rho_max)[0]

    def make_twin():
        return Twin(params, physics.twin_params(), tau_s=physics.regulator_tau_s)

    print(f'{os.cpu_count()} cores; load average {os.getloadavg()[0]:.2f}; one run: '
          f'{case.label}, sample 0 of seed {args.seed}, {args.seconds:g} s + 1 s settle')
    make_twin().close()               # import and load MuJoCo outside the timing
    whole, gait, bare = [], [], []
    for _ in range(max(1, args.repeat)):
        whole.append(study_run(physics, case, params, args.seconds))
        rtf, _, log, qpos = twin_run(args.seconds, False, make_twin, case.command())
        gait.append(rtf)
        bare.append(bare_run(log, qpos, make_twin))
    base = per_sim_s(bare)
    run_s, gait_s = min(whole), per_sim_s(gait)
    print(f'  bare mj_step, same model and trajectory: {1e3 * base:.1f} ms CPU per '
          f'simulated second ({1 / base:.1f}x real time)')
    print(f'  the gait in the twin:                    {1e3 * gait_s:.1f} ms CPU per '
          f'simulated second, {gait_s / base:.2f}x bare')
    print(f'  the study run (build, gait, close):      {1e3 * run_s:.1f} ms CPU per '
          f'simulated second, {run_s / base:.2f}x bare (median '
          f'{statistics.median(whole) / base:.2f}x); building and closing the twin '
          f'{(run_s - gait_s) * (1.0 + args.seconds):.2f} s CPU a run')

    walls, cpus = {}, {}
    for jobs in (1, args.jobs):
        walls[jobs], runs, cpus[jobs] = study_wall(args.n, args.seed, params, args.seconds,
                                                   jobs)
        print(f'study N={args.n} ({runs} runs of {args.seconds:g} s), jobs {jobs}: '
              f'{walls[jobs]:.1f} s wall, {walls[jobs] / runs:.2f} s per run, '
              f'{cpus[jobs]:.1f} s CPU in the runs '
              f'({cpus[jobs] / runs / (1 + args.seconds) / base:.2f}x the bare run above); load '
              f'average {os.getloadavg()[0]:.2f}')
    best = min(walls.values())
    print(f'  jobs 1 / jobs {args.jobs}: {walls[1] / walls[args.jobs]:.2f}x')
    scale = GOAL_N / args.n
    guess = best * scale
    free = min(cpus.values()) * scale / min(args.jobs, os.cpu_count() or 1)
    print(f'extrapolation (not measured): N={GOAL_N} over all modes ~ {guess:.0f} s wall at '
          f'the faster setting and this load; goal under {GOAL_WALL_S:.0f} s: '
          f'{"met" if guess < GOAL_WALL_S else "NOT met"}. From the CPU time, on '
          f'{args.jobs} free cores: ~ {free:.0f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
