"""
``tetrabot twin``: run a gait in the MuJoCo digital twin, without ROS.

The canonical gait (the gait generator's) makes 12 pressures each tick; they go
through the regulator model into the twin, which runs faster than real time. Prints
the net motion in the start frame (or ``--json``), and can write a video and a
top view of the path. ``--randomize N`` runs the robustness study instead
(docs/twin_study.md): every mode in N twins of sampled physics.
"""

import json
import math
import os
import sys

from . import add_gait_command, add_scheduler_argument, positive_int

FIELDS = ('dx_m', 'dy_m', 'yaw_rad', 'speed_m_s', 'upright', 'saturated_ticks', 'rtf')


def add_arguments(p):
    """Add the options of ``twin``."""
    add_gait_command(p, rho=0.08)
    p.add_argument('--tau', type=float, help="gait period in ticks (default: the config's)")
    p.add_argument('--seconds', type=float,
                   help='simulated time of the command [s] (default 10; 5 with --randomize)')
    p.add_argument('--scene', help='scene file (YAML boxes at poses; default: flat floor)')
    p.add_argument('--friction', type=float, help='sliding friction (default 1.0)')
    p.add_argument('--config', help='model parameter file (default: config/tetrabot.yaml)')
    p.add_argument('--gait', metavar='YAML',
                   help='gait file loaded over the model file (gait_profile and the shaped_* '
                        'parameters, as `tetrabot tune` writes it)')
    p.add_argument('--json', action='store_true', help='print the numbers as one JSON object')
    p.add_argument('--video', metavar='MP4', help='write a video of the run (OpenCV)')
    p.add_argument('--path', metavar='PNG', help='write the hub path seen from above')
    p.add_argument('--topple', choices=('remap', 'self-correct'),
                   help='the topple story on a ledge --scene: crawl off at --rho, then remap '
                        'from the IMU and go forward, or self-correct (README)')
    p.add_argument('--tumble', choices=('front', 'left', 'right', 'self-correct'),
                   help='tumble so that the limb in this role comes up (or self-correct onto '
                        "limb 1), closed on the twin's IMU; with --randomize N: the "
                        'tumble on N samples of the physics (docs/tumble.md)')
    p.add_argument('--away', action='store_true',
                   help='with --topple remap: set the front limb facing +X, away from the ledge')
    from ...model.params import PRESSURE_MAPS
    p.add_argument('--pressure-map', choices=PRESSURE_MAPS,
                   help="pressure map (default: the config's, common_mode; README, \"The model\")")
    p.add_argument('--sweep', metavar='PNG',
                   help='run forward, backward, turn_left and turn_right at rho 0.02 ... 0.12 m '
                        '(both pressure maps unless --pressure-map) and plot speed vs rho')
    p.add_argument('--randomize', type=positive_int, metavar='N',
                   help='the robustness study (docs/twin_study.md): sample the physics N '
                        'times and run every mode at --rho and at rho_max on each sample')
    p.add_argument('--seed', type=int, default=0,
                   help='with --randomize: the seed of the samples (default 0)')
    p.add_argument('--jobs', type=positive_int, default=os.cpu_count() or 1,
                   help='with --randomize: processes to run the samples in (default: the '
                        'CPU count); the results do not depend on it')
    p.add_argument('--modes', metavar='MODE', nargs='+',
                   help="with --randomize: only these of the study's modes (default: every "
                        'mode, stop included)')
    add_scheduler_argument(p, "--randomize's runs")
    p.add_argument('--plot', metavar='PNG', default='twin_study.png',
                   help='with --randomize: the picture of the speed and yaw rate '
                        'distributions per mode (default twin_study.png)')


def _setup(args):
    from ...model.gait import GaitCommand, Mode
    from ...model.params import load_params, read_gait_file
    from ...sim.mjcf import TwinParams
    from ...sim.scene import load_scene

    params = load_params(args.config, **(read_gait_file(args.gait) if args.gait else {}))
    if args.tau is not None:
        params = params.replace(gait_period_ticks=args.tau)
    if args.pressure_map is not None:
        params = params.replace(pressure_map=args.pressure_map)
    rho_left = args.rho if args.rho_left is None else args.rho_left
    rho_right = args.rho if args.rho_right is None else args.rho_right
    for name, value in (('rho-left', rho_left), ('rho-right', rho_right)):
        if not 0.0 <= value <= params.rho_max:
            raise ValueError(f'--{name} {value} is outside [0, rho_max = {params.rho_max}] m')
    if args.seconds is None:
        args.seconds = 5.0 if args.randomize else 10.0
    if not (math.isfinite(args.seconds) and args.seconds > 0.0):
        raise ValueError(f'--seconds must be > 0, got {args.seconds}')
    twin = TwinParams() if args.friction is None else TwinParams(friction=args.friction)
    scene = load_scene(args.scene) if args.scene else None
    return params, twin, scene, GaitCommand(Mode(args.mode), rho_left, rho_right)


def plot_path(runs, path, title=''):
    """Write the top view of one or more runs' hub paths, ``runs`` as {label: Run}."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 5))
    for label, run in runs.items():
        ax.plot(run.xy[:, 0], run.xy[:, 1], label=label)
        ax.plot(*run.xy[-1], 'o', color=ax.lines[-1].get_color())
    ax.plot(0.0, 0.0, 'k+', markersize=12)
    ax.set_aspect('equal', adjustable='datalim')
    ax.set_xlabel('x [m] (start heading)')
    ax.set_ylabel('y [m] (left)')
    ax.set_title(title or 'twin: hub path from above')
    ax.grid(True, alpha=0.3)
    ax.legend(loc='best', fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def run(args):
    """Run the gait in the twin and report."""
    from ...sim.drive import run_gait, summary
    from ...sim.twin import Twin
    from ...sim.video import VideoWriter

    params, twin_params, scene, command = _setup(args)
    if args.scheduler and not args.randomize:
        raise ValueError('--scheduler runs the study: give --randomize N too')
    if args.modes and not args.randomize:
        raise ValueError("--modes selects the study's modes: give --randomize N too "
                         '(one run takes --mode)')
    if args.tumble:
        return _tumble(args, params, twin_params, scene)
    if args.randomize:
        return _study(args, params)
    if args.topple:
        return _topple(args, params, twin_params, scene)
    if args.sweep:
        return _sweep(args, params, twin_params, scene)
    twin = Twin(params, twin_params, scene)
    video = None
    try:
        if args.video:
            video = VideoWriter(twin, args.video, fps=30.0)
        result = run_gait(twin, command, args.seconds, on_tick=video)
    finally:
        if video is not None:
            video.close()
        twin.close()
    numbers = summary(result)
    if args.path:
        plot_path({args.mode: result}, args.path,
                  f'{args.mode}, rho {command.rho_left:g}/{command.rho_right:g} m, '
                  f'tau {params.gait_period_ticks:g}')
    if args.json:
        print(json.dumps(numbers))
    else:
        for name in FIELDS:
            print(f'{name:16s} {numbers[name]:.6g}')
    return 0


def _topple(args, params, twin_params, scene):
    """Run the topple story (``--topple``) through the gait generator's core and report."""
    from ..topple import default_config, run_self_correction, run_topple

    if scene is None:
        raise ValueError('--topple needs a --scene with a ledge, e.g. config/scenes/ledge.yaml')
    config = default_config()

    def story_of(twin, video):
        if args.topple == 'remap':
            return run_topple(twin, config, args.rho,
                              toward=(1.0, 0.0) if args.away else None, on_tick=video)
        return run_self_correction(twin, config, args.rho, on_tick=video)

    story = _in_twin(args, params, twin_params, scene, story_of)
    if not args.json:
        for message in story.messages:
            print(f'# {message}')
    _print_numbers(args, story.numbers())
    return 0


def _in_twin(args, params, twin_params, scene, story_of):
    """Return ``story_of(twin, video)`` in a new twin (with the ``--video`` writer or None)."""
    from ...sim.twin import Twin
    from ...sim.video import VideoWriter

    twin = Twin(params, twin_params, scene)
    video = None
    try:
        if args.video:
            video = VideoWriter(twin, args.video, fps=30.0)
        return story_of(twin, video)
    finally:
        if video is not None:
            video.close()
        twin.close()


def _print_numbers(args, numbers):
    """Print a story's numbers: one JSON object (``--json``) or a line per number."""
    if args.json:
        print(json.dumps(numbers))
        return
    for name, value in numbers.items():
        print(f'{name:16s} {value:.6g}' if isinstance(value, float) else f'{name:16s} {value}')


def _tumble(args, params, twin_params, scene):
    """Run a tumble (``--tumble``), or its study with ``--randomize``, and report."""
    from ..tumble import run_tumble, run_tumble_study, study_numbers

    if args.topple or args.sweep or args.modes:
        raise ValueError('--tumble runs alone: drop --topple, --sweep and --modes')
    if args.randomize:
        for flag in ('friction', 'scene', 'video', 'path', 'scheduler'):
            if getattr(args, flag):
                raise ValueError(f'--tumble --randomize runs its own twins; drop --{flag}')

        def progress(done, n, i, t):
            print(f'[{done}/{n}] sample {i}: {t.result} ({t.seconds:.1f} s)',
                  file=sys.stderr, flush=True)

        print(f'# {args.randomize} samples (seed {args.seed}) x tumble {args.tumble}, '
              f'{min(args.jobs, args.randomize)} process(es)', file=sys.stderr, flush=True)
        numbers = study_numbers(run_tumble_study(args.randomize, args.seed, params,
                                                 args.tumble, min(args.jobs, args.randomize),
                                                 progress))
        numbers.update(seed=args.seed, what=args.tumble)
        if args.json:
            print(json.dumps(numbers))
            return 0
        s = numbers['seconds']
        print(f'tumble {args.tumble}: {numbers["successes"]}/{numbers["n"]} '
              f'({100 * numbers["fraction"]:.0f} %), {numbers["within_10_s"]} within 10 s; '
              f's p10 {s["p10"]:.2f} p50 {s["p50"]:.2f} p90 {s["p90"]:.2f} max {s["max"]:.2f}')
        for f in numbers['failures']:
            print(f'# failed: {f["result"]} (limb {f["top_after"]} up); physics {f["physics"]}')
        return 0
    tumbled = _in_twin(args, params, twin_params, scene,
                       lambda twin, video: run_tumble(twin, args.tumble, on_tick=video))
    _print_numbers(args, tumbled.numbers())
    return 0 if tumbled.success or not tumbled.started else 1


#: The radii of ``--sweep`` [m] and its modes: (mode, summary key, axis scale, axis label).
SWEEP_RHOS = (0.02, 0.04, 0.06, 0.08, 0.10, 0.12)
SWEEP_MODES = (('forward', 'dx_m', 1e3, 'mean dx/dt [mm/s]'),
               ('backward', 'dx_m', 1e3, 'mean dx/dt [mm/s]'),
               ('turn_left', 'yaw_rad', 1.0, 'mean yaw rate [rad/s]'),
               ('turn_right', 'yaw_rad', 1.0, 'mean yaw rate [rad/s]'))


def _sweep(args, params, twin_params, scene):
    """Run every mode over SWEEP_RHOS (``--sweep``), print the rates and plot them."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    from ...model.gait import GaitCommand, Mode
    from ...model.params import PRESSURE_MAPS
    from ...sim.drive import run_gait, summary
    from ...sim.twin import Twin

    maps = (args.pressure_map,) if args.pressure_map else PRESSURE_MAPS
    rates = {}
    for pressure_map in maps:
        for mode, key, scale, _ in SWEEP_MODES:
            for rho in SWEEP_RHOS:
                twin = Twin(params.replace(pressure_map=pressure_map), twin_params, scene)
                try:
                    numbers = summary(run_gait(twin, GaitCommand(Mode(mode), rho, rho),
                                               args.seconds))
                finally:
                    twin.close()
                rates[pressure_map, mode, rho] = scale * numbers[key] / numbers['seconds']
                if not args.json:
                    print(f'{pressure_map:12s} {mode:10s} rho {rho:.2f} m  '
                          f'{rates[pressure_map, mode, rho]:+9.3f} '
                          f'{"mm/s" if scale > 1 else "rad/s"}  saturated '
                          f'{numbers["saturated_ticks"]}', flush=True)
    fig, axes = plt.subplots(1, 2, figsize=(8, 3.2))
    for (mode, _, scale, label), color in zip(SWEEP_MODES, ('C0', 'C1', 'C0', 'C1')):
        ax = axes[0 if scale > 1 else 1]
        for pressure_map, style in zip(maps, ('o-', 's--')):
            ax.plot(SWEEP_RHOS, [rates[pressure_map, mode, r] for r in SWEEP_RHOS], style,
                    color=color, label=f'{mode} ({pressure_map})',
                    alpha=1.0 if style == 'o-' else 0.6)
        ax.axhline(0.0, color='k', linewidth=0.5)
        ax.set_xlabel('rho [m]')
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(loc='best', fontsize=7)
    fig.suptitle(f'twin, tau = {params.gait_period_ticks:g}, {args.seconds:g} s after 1 s '
                 'settle (incl. ramp)', fontsize=10)
    fig.tight_layout()
    fig.savefig(args.sweep, dpi=100)
    plt.close(fig)
    if args.json:
        print(json.dumps([{'pressure_map': m, 'mode': mode, 'rho_m': r, 'rate': v}
                          for (m, mode, r), v in rates.items()]))
    return 0


def _study(args, params):
    """Run the robustness study (``--randomize``): progress on stderr, the report, a plot."""
    from ...model.params import gait_names
    from ...sim.study import cases, MODES, report, run_study

    for flag in ('friction', 'scene', 'topple', 'sweep', 'video', 'path'):
        if getattr(args, flag):
            raise ValueError(f'--randomize runs its own twins (friction sampled, no scene, '
                             f'no video or path); drop --{flag}')
    modes = tuple(args.modes or MODES)
    jobs = min(args.jobs, args.randomize * len(cases(args.rho, params.rho_max, modes)))
    where = f'on the Dask scheduler {args.scheduler}' if args.scheduler else \
        f'{jobs} process(es)'

    def progress(done, total, i, case, motion):
        print(f'[{done}/{total}] sample {i} {case.label:18s} {motion.speed(case.mode):+8.2f} '
              f'mm/s {motion.yaw_rate:+7.3f} rad/s', file=sys.stderr, flush=True)

    which = 'every mode' if modes == MODES else ', '.join(modes)
    print(f'# {args.randomize} samples (seed {args.seed}) x {which}, {args.seconds:g} s '
          f'each, {where}', file=sys.stderr, flush=True)
    numbers = report(run_study(args.randomize, args.seed, params, args.rho, args.seconds,
                               jobs=jobs, on_run=progress, scheduler=args.scheduler,
                               modes=modes))
    numbers['tau_ticks'] = params.gait_period_ticks
    numbers['pressure_map'] = params.pressure_map
    numbers['gait'] = {name: getattr(params, name) for name in gait_names()}
    numbers['jobs'] = jobs
    numbers['scheduler'] = args.scheduler
    plot_study(numbers, args.plot)
    if args.json:
        print(json.dumps(numbers))
        return 0
    print(f'{"mode":18s} {"named way":>9s}  {"speed mm/s p10 p50 p90":>24s}  '
          f'{"yaw rad/s p10 p50 p90":>24s}  {"drift mm/s p10 p50 p90":>24s}')
    for case in numbers['cases']:
        cells = ''.join('  ' + ''.join(f'{case[key][p]:+8.{digits}f}'
                                       for p in ('p10', 'p50', 'p90'))
                        for key, digits in (('speed_mm_s', 2), ('yaw_rate_rad_s', 3),
                                            ('drift_mm_s', 2)))
        print(f'{case["label"]:18s} {100 * case["fraction_named_way"]:8.0f}%{cells}')
    timing = numbers['timing']
    print(f'# {timing["runs"]} runs in {timing["wall_s"]:.1f} s wall; per run '
          f'{timing["cpu_s_per_run"]:.2f} s CPU, {timing["wall_s_per_run"]:.2f} s wall; '
          f'picture: {args.plot}')
    return 0


def plot_study(numbers, path):
    """Write the speed and yaw rate of every run per mode of a study report (``--randomize``)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    import numpy as np

    cases = numbers['cases']
    fig, axes = plt.subplots(1, 2, figsize=(10, 0.32 * len(cases) + 1.6), sharey=True)
    rows = np.arange(len(cases))[::-1]
    speed = 'speed along the named direction [mm/s] (turns, stop: translation)'
    for ax, key, label in ((axes[0], 'speed_mm_s', speed),
                           (axes[1], 'yaw_rate_rad_s', 'yaw rate [rad/s], + left')):
        for row, (j, case) in zip(rows, enumerate(cases)):
            runs = [s['runs'][j] for s in numbers['samples']]
            values = np.array([r[key] for r in runs])
            named = np.array([r['named_way'] for r in runs])
            y = row + (np.linspace(-0.25, 0.25, len(runs)) if len(runs) > 1 else np.zeros(1))
            ax.scatter(values[named], y[named], s=9, color='C2', alpha=0.7)
            ax.scatter(values[~named], y[~named], s=12, color='C3', alpha=0.8, marker='x')
            p = case[key]
            ax.plot([p['p10'], p['p90']], [row, row], color='k', linewidth=1)
            ax.plot(p['p50'], row, '|', color='k', markersize=12)
        ax.axvline(0.0, color='k', linewidth=0.5)
        ax.set_xlabel(label, fontsize=8)
        ax.grid(True, axis='x', alpha=0.3)
    axes[0].set_yticks(rows)
    axes[0].set_yticklabels([f'{c["label"]} ({100 * c["fraction_named_way"]:.0f} %)'
                             for c in cases], fontsize=8)
    fig.suptitle(f'twin study: {numbers["n"]} samples (seed {numbers["seed"]}), '
                 f'{numbers["seconds"]:g} s per run; green: the named way, red x: not; '
                 'bar: p10-p90, tick: median', fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
