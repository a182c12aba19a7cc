"""
``tetrabot tune``: search the shaped gait's parameters in the randomised twin (CMA-ES).

Each evaluation is the robustness study (docs/twin_study.md) of a candidate on the same
``--n`` samples of ``--seed``; the score is the least, over the moving modes at --rho
and rho_max, of the 10th percentile of the named-way rate (:mod:`tetrabot_ros.sim.tune`,
docs/gait_search.md). Every evaluation goes to the JSON-lines ``--log``; the same
command given the log resumes. Writes the best as a gait file.
"""

import sys

from . import add_scheduler_argument, positive_float, positive_int


def add_arguments(p):
    """Add the options of ``tune``."""
    p.add_argument('-o', '--output', default='gait.yaml',
                   help='gait file of the best candidate (default %(default)s)')
    p.add_argument('--log', default='tune_log.jsonl',
                   help='JSON-lines log of every evaluation; an existing one is resumed '
                        '(default %(default)s)')
    p.add_argument('--config', help='model parameter file (default: config/tetrabot.yaml)')
    p.add_argument('--gait', metavar='YAML', help='gait file of the starting point')
    p.add_argument('--n', type=positive_int, default=8,
                   help='physics samples per evaluation (default %(default)s)')
    p.add_argument('--seed', type=int, default=0,
                   help='seed of the samples and of CMA-ES (default %(default)s)')
    p.add_argument('--rho', type=positive_float, default=0.08,
                   help='the study radius [m] (and rho_max; default %(default)s)')
    p.add_argument('--seconds', type=positive_float, default=5.0,
                   help='simulated seconds per run (default %(default)s)')
    p.add_argument('--evaluations', type=positive_int, default=100,
                   help='budget of evaluations, the start included (default %(default)s)')
    p.add_argument('--sigma0', type=positive_float, default=0.25,
                   help='CMA-ES initial step in the unit cube of the bounds (default '
                        '%(default)s)')
    p.add_argument('--popsize', type=positive_int,
                   help="CMA-ES population (default: cma's, 4 + 3 ln(dimension))")
    p.add_argument('--params', metavar='NAME', nargs='+',
                   help='the parameters to search (default: every one of '
                        'tetrabot_ros.sim.tune.SPACE; HOLD_SPACE adds the heading '
                        "hold's gains)")
    p.add_argument('--modes', metavar='MODE', nargs='+',
                   help="score only these of the study's modes (default: every mode; e.g. "
                        'backward, with --params of its own, to tune it apart)')
    p.add_argument('--jobs', type=positive_int, default=1,
                   help='processes per study (default %(default)s)')
    add_scheduler_argument(p, "every evaluation's runs")


def run(args):
    """Run the tuner; progress on stderr, the result on stdout; return the exit status."""
    from ...model.params import load_params, read_gait_file, write_gait_file
    from ...sim.study import cases, MODES
    from ...sim.tune import HOLD_SPACE, SPACE, tune, TuneConfig

    base = load_params(args.config, **(read_gait_file(args.gait) if args.gait else {}))
    searchable = {**SPACE, **HOLD_SPACE}
    unknown = sorted(set(args.params or ()) - set(searchable))
    if unknown:
        raise ValueError(f'--params: {", ".join(unknown)} not searchable; choose from '
                         f'{", ".join(searchable)}')
    space = {name: searchable[name] for name in (args.params or SPACE)}
    modes = tuple(args.modes or MODES)
    cases(args.rho, base.rho_max, modes)     # a ValueError names an unknown mode
    config = TuneConfig(n=args.n, seed=args.seed, rho=args.rho, seconds=args.seconds,
                        evaluations=args.evaluations, sigma0=args.sigma0,
                        popsize=args.popsize or 0, space=space, jobs=args.jobs,
                        scheduler=args.scheduler, modes=modes)
    best = [None]

    def progress(record, resumed):
        if best[0] is None or record['score'] > best[0]:
            best[0] = record['score']
        worst = min(record['cases'], key=record['cases'].get)
        how = 'from the log' if resumed else f'{record["wall_s"]:.0f} s'
        print(f'[{record["i"] + 1}/{config.evaluations}] score {record["score"]:+.3f} '
              f'(best {best[0]:+.3f}; worst case {worst}) {how}',
              file=sys.stderr, flush=True)

    which = 'every mode' if config.modes == MODES else ', '.join(config.modes)
    print(f'# {config.evaluations} evaluations of {config.n} samples (seed {config.seed}) x '
          f'{which}, {config.seconds:g} s each; searching {", ".join(space)}; log '
          f'{args.log}' + (f'; on the Dask scheduler {args.scheduler}' if args.scheduler
                           else ''), file=sys.stderr, flush=True)
    try:
        result = tune(base, config, args.log, on_eval=progress)
    except KeyboardInterrupt:
        print(f'interrupted: the evaluations so far are in {args.log}; the same command '
              'resumes from it', file=sys.stderr)
        return 130
    command = ' '.join(['tetrabot tune', *sys.argv[2:]]) if len(sys.argv) > 2 else \
        'tetrabot tune'
    write_gait_file(args.output, result.best_params,
                    f'tetrabot tune: best of {result.evaluations} evaluations (seed '
                    f'{config.seed}, {config.n} samples, {config.seconds:g} s): score '
                    f'{result.best["score"]:.4f}, start {result.start["score"]:.4f}\n'
                    f'{command}')
    print(f'score {result.best["score"]:.4f} (evaluation {result.best["i"]}; start '
          f'{result.start["score"]:.4f}), {result.ran} run now, '
          f'{result.evaluations - result.ran} from the log -> {args.output}')
    return 0
