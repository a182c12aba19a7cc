"""
``tetrabot twin``: run a gait in the MuJoCo digital twin, without ROS.

The canonical gait (the gait generator's) makes 12 pressures each tick; they go
through the regulator model into the twin, which runs faster than real time. Prints
the net motion in the start frame (or ``--json``), and can write a video and a
top view of the path.
"""

import json
import math

from . import add_gait_command

FIELDS = ('dx_m', 'dy_m', 'yaw_rad', 'speed_m_s', 'upright', 'saturated_ticks', 'rtf')


def add_arguments(p):
    """Add the options of ``twin``."""
    add_gait_command(p, rho=0.08)
    p.add_argument('--tau', type=float, help="gait period in ticks (default: the config's)")
    p.add_argument('--seconds', type=float, default=10.0,
                   help='simulated time of the command [s] (default 10)')
    p.add_argument('--scene', help='scene file (YAML boxes at poses; default: flat floor)')
    p.add_argument('--friction', type=float, help='sliding friction (default 1.0)')
    p.add_argument('--config', help='model parameter file (default: config/tetrabot.yaml)')
    p.add_argument('--json', action='store_true', help='print the numbers as one JSON object')
    p.add_argument('--video', metavar='MP4', help='write a video of the run (OpenCV)')
    p.add_argument('--path', metavar='PNG', help='write the hub path seen from above')


def _setup(args):
    from ...model.gait import GaitCommand, Mode
    from ...model.params import load_params
    from ...sim.mjcf import TwinParams
    from ...sim.scene import load_scene

    params = load_params(args.config)
    if args.tau is not None:
        params = params.replace(gait_period_ticks=args.tau)
    rho_left = args.rho if args.rho_left is None else args.rho_left
    rho_right = args.rho if args.rho_right is None else args.rho_right
    for name, value in (('rho-left', rho_left), ('rho-right', rho_right)):
        if not 0.0 <= value <= params.rho_max:
            raise ValueError(f'--{name} {value} is outside [0, rho_max = {params.rho_max}] m')
    if not (math.isfinite(args.seconds) and args.seconds > 0.0):
        raise ValueError(f'--seconds must be > 0, got {args.seconds}')
    twin = TwinParams() if args.friction is None else TwinParams(friction=args.friction)
    scene = load_scene(args.scene) if args.scene else None
    return params, twin, scene, GaitCommand(Mode(args.mode), rho_left, rho_right)


class VideoWriter:
    """Frames of a twin run into an MP4 file, a camera following the hub."""

    def __init__(self, twin, path, every, width=640, height=480):
        """Open ``path`` for a frame every ``every`` ticks."""
        import cv2

        self._cv2 = cv2
        self.every = every
        fps = 1.0 / (every * twin.params.tick)
        self.renderer = twin.renderer(width, height)
        self.camera = twin._mj.MjvCamera()
        self.camera.distance, self.camera.elevation, self.camera.azimuth = 1.2, -30.0, 135.0
        self.writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*'mp4v'), fps,
                                      (width, height))
        if not self.writer.isOpened():
            raise OSError(f'cannot write video {path} (OpenCV found no MP4 encoder)')

    def __call__(self, twin, k):
        """Render a frame on every ``every``-th tick."""
        if k % self.every:
            return
        self.camera.lookat[:] = twin.pose()[0]
        self.renderer.update_scene(twin.data, camera=self.camera)
        self.writer.write(self._cv2.cvtColor(self.renderer.render(), self._cv2.COLOR_RGB2BGR))

    def close(self):
        """Finish the file."""
        self.writer.release()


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

    params, twin_params, scene, command = _setup(args)
    twin = Twin(params, twin_params, scene)
    video = None
    try:
        if args.video:
            video = VideoWriter(twin, args.video, max(1, round(1.0 / (30.0 * params.tick))))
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
