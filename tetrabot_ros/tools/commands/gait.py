"""
``tetrabot gait``: print (and plot) one cycle of a gait.

Prints one cycle of a gait as a table of the 12 pressures (bar). The plot shows
what the paper's Fig. 4D shows (each limb tip's path projected on its base XY
plane), the 12 pressures over the cycle and the robot's shape at one instant.
"""

from . import add_gait_command


def add_arguments(p):
    """Add the options of ``gait``."""
    add_gait_command(p, rho=0.10)
    p.add_argument('--top-limb', type=int, default=1, choices=(1, 2, 3, 4),
                   help='physical limb on top after a topple (default 1)')
    p.add_argument('--front-limb', type=int, help='physical limb in front (default: lowest)')
    p.add_argument('--every', type=int, default=5, help='print every N-th tick (default 5)')
    p.add_argument('--config', help='model parameter file (default: config/tetrabot.yaml)')
    p.add_argument('--plot', metavar='PNG', help='write a figure to this file')


def cycle(args):
    """Return (params, times, outputs) for one steady-state cycle of the requested gait."""
    import numpy as np

    from ...model.gait import Gait, GaitCommand, Mode
    from ...model.kinematics import orientation_for
    from ...model.params import load_params

    params = load_params(args.config)
    rho_left = args.rho if args.rho_left is None else args.rho_left
    rho_right = args.rho if args.rho_right is None else args.rho_right
    for name, value in (('rho-left', rho_left), ('rho-right', rho_right)):
        if not 0.0 <= value <= params.rho_max:
            raise ValueError(f'--{name} {value} is outside [0, rho_max = {params.rho_max}] m')
    command = GaitCommand(Mode(args.mode), rho_left, rho_right)
    orientation = orientation_for(args.top_limb, args.front_limb)
    gait = Gait(params, orientation)
    ticks = int(round(params.gait_period_ticks))
    times = np.arange(ticks + 1) * params.tick
    return params, times, [gait.evaluate(command, t) for t in times], orientation


def run(args):
    """Print the table and write the plot."""
    import numpy as np

    params, times, outs, orientation = cycle(args)
    labels = [f'L{k}M{i}' for k in range(1, 5) for i in range(1, 4)]
    print(f'# gait {args.mode}, rho3 = {outs[0].rho[2]:.3f} m, rho4 = {outs[0].rho[3]:.3f} m, '
          f'period {params.period:.3f} s, top limb {orientation.top_limb}, '
          f'front limb {orientation.front_limb}; pressures in bar')
    print('t [s]  ' + ' '.join(f'{name:>5}' for name in labels))
    for k in range(0, len(times), max(1, args.every)):
        print(f'{times[k]:5.2f}  ' + ' '.join(f'{v:5.2f}' for v in outs[k].pressures))
    pressures = np.array([o.pressures for o in outs])
    sat = sum(o.saturated for o in outs[:-1])
    print(f'# range {pressures.min():.3f}..{pressures.max():.3f} bar, '
          f'{sat} saturated muscle-ticks of {12 * (len(outs) - 1)}')
    if args.plot:
        plot(params, times, outs, args.plot, title=f'{args.mode} gait')
        print(f'# wrote {args.plot}')
    return 0


def plot(params, times, outs, path, title=''):
    """Draw tip paths (Fig. 4D), pressures over the cycle and the robot's shape."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    import numpy as np

    from ...model.kinematics import robot_centrelines

    theta = np.array([o.theta for o in outs])          # (n, 4)
    phi = np.array([o.phi for o in outs])
    tips = np.array([robot_centrelines(th, ph, params.limb_length, n=2)[:, -1]
                     for th, ph in zip(theta, phi)])   # (n, 4, 3), robot frame
    fig = plt.figure(figsize=(15, 5.6))
    ax = fig.add_subplot(1, 3, 1)
    for k in range(4):
        ax.plot(tips[:, k, 0] * 1e3, tips[:, k, 1] * 1e3, color=f'C{k}', label=f'limb {k + 1}')
        ax.plot(*(tips[0, k, :2] * 1e3), 'o', color=f'C{k}')
        ax.annotate('', xy=tips[4, k, :2] * 1e3, xytext=tips[0, k, :2] * 1e3,
                    arrowprops={'arrowstyle': '->', 'color': f'C{k}'})
    ax.set_aspect('equal', adjustable='datalim')
    ax.set(xlabel='x [mm] (forward)', ylabel='y [mm] (left)',
           title='tip paths, top view (Fig. 4D); dot: t = 0')
    ax.legend(fontsize='small')
    ax = fig.add_subplot(1, 3, 2)
    pressures = np.array([o.pressures for o in outs])
    for c in range(12):
        ax.plot(times, pressures[:, c], color=f'C{c // 3}', ls=('-', '--', ':')[c % 3],
                label=f'L{c // 3 + 1}M{c % 3 + 1}')
    ax.set(xlabel='t [s]', ylabel='pressure [bar]', title='muscle pressures')
    ax.legend(fontsize='x-small', ncol=4, loc='upper center', bbox_to_anchor=(0.5, -0.15))
    ax = fig.add_subplot(1, 3, 3, projection='3d')
    lines = robot_centrelines(outs[0].theta, outs[0].phi, params.limb_length)
    for k in range(4):
        ax.plot(*(lines[k].T * 1e3), lw=3, color=f'C{k}', label=f'limb {k + 1}')
    ax.set(xlabel='x [mm]', ylabel='y [mm]', zlabel='z [mm]', title='shape at t = 0')
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=25, azim=-120)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
