"""
``tetrabot demo``: run the whole teleop graph on the mock backend.

The nodes of launch/teleop.launch.py (the same config files) plus daq_joystick
playing a joystick session (default: the bundled one) and, unless --no-depth, the
depth pipeline on a rendered stereo clip; everything is recorded, then summarised
and drawn from the bag. Ctrl-C stops it in order and summarises what was recorded.
"""


def add_arguments(p):
    """Add the options of ``demo``."""
    from ..graph.demo import SESSION

    p.add_argument('--out', default='tetrabot_demo', help='output folder (default %(default)s)')
    p.add_argument('--seconds', type=float, help='how long to run (default: the session)')
    p.add_argument('--session', default=str(SESSION),
                   help='joystick session CSV (t,vx,vy,switch; default: the bundled one)')
    p.add_argument('--no-depth', action='store_true', help='leave out the depth pipeline')


def run(args):
    """Run the demo (:func:`tetrabot_ros.tools.graph.demo.run`); return the exit status."""
    from ..graph.demo import run

    return run(args)
