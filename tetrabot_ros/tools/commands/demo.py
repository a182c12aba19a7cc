"""
``tetrabot demo``: run the teleop graph on the twin or the mock backend.

The nodes of launch/teleop.launch.py (the same config files) plus daq_joystick
playing a joystick session (default: the bundled one) and, unless --no-depth, the
depth pipeline on a rendered stereo clip. On the sim backend (default) the twin node
is the driver's hardware: the robot moves, and the twin renders demo.mp4; --backend
mock has no physics. Everything is recorded, then summarised and drawn from the bag
(with the robot's path from above on the twin). Ctrl-C stops it in order and
summarises what was recorded.
"""


def add_arguments(p):
    """Add the options of ``demo``."""
    from ..graph.demo import BACKENDS, DEMO_VIDEO_FPS, SESSION

    p.add_argument('--out', default='tetrabot_demo', help='output folder (default %(default)s)')
    p.add_argument('--seconds', type=float, help='how long to run (default: the session)')
    p.add_argument('--session', default=str(SESSION),
                   help='joystick session CSV (t,vx,vy,switch; default: the bundled one)')
    p.add_argument('--no-depth', action='store_true', help='leave out the depth pipeline')
    p.add_argument('--backend', choices=BACKENDS, default=BACKENDS[0],
                   help="the driver's backend: sim (the twin node; default) or mock")
    p.add_argument('--gait', metavar='YAML',
                   help='gait file (as `tetrabot tune` writes it) the nodes load over '
                        'config/tetrabot.yaml')
    p.add_argument('--video-fps', type=float, default=DEMO_VIDEO_FPS,
                   help="frames per simulated second of the twin's demo.mp4; 0: no video "
                        '(default %(default)s: each frame costs a render on the CPU)')


def run(args):
    """Run the demo (:func:`tetrabot_ros.tools.graph.demo.run`); return the exit status."""
    from ..graph.demo import run

    if args.gait:
        gait_config(args.gait, args.out)
    return run(args)


def gait_config(gait, out):
    """
    Point the graph at a copy of the config folder whose tetrabot.yaml has ``gait`` applied.

    The graph reads every params file from the folder of $TETRABOT_CONFIG; the copy's
    tetrabot.yaml is the model file with the gait file's values, the others are links.
    """
    import os
    from pathlib import Path

    from ...model.params import (default_config_path, load_params, names, read_gait_file,
                                 write_gait_file)

    source = default_config_path()
    params = load_params(source, **read_gait_file(gait))
    folder = Path(out, 'config')
    folder.mkdir(parents=True, exist_ok=True)
    for path in source.parent.iterdir():
        link = folder / path.name
        if path.name != source.name and not link.exists():
            link.symlink_to(path.resolve())
    write_gait_file(folder / source.name, params, f'{source} with {gait}', which=names())
    os.environ['TETRABOT_CONFIG'] = str(folder / source.name)
