"""
The demo run (``tetrabot demo``): the teleop graph, a joystick session, a bag and its report.

Starts the nodes of :mod:`tetrabot_ros.tools.graph` (as ``launch/teleop.launch.py`` does,
with the same config files) plus ``daq_joystick`` playing a joystick session and,
optionally, the depth pipeline on a rendered stereo clip; records everything with
``tetrabot record``; watches the run through :mod:`tetrabot_ros.ros.demo_probe`; then
prints a summary and draws a picture from the bag (:mod:`.report`).
"""

import os
from pathlib import Path
import time

from .processes import Children, executable, Interrupted
from ..domains import domain_for_run, loopback_env

#: Topics the demo records (relative: the graph runs in the demo's namespace).
RECORDED = ('joy', 'gait/command', 'gait/state', 'pressure/command', 'pressure/measured',
            'limb_states', 'orientation', 'estop', 'obstacle_range', '/diagnostics')

SESSION = Path(__file__).resolve().parents[2] / 'data' / 'demo_session.csv'


def session_length(path):
    """Return the time of the session file's last row [s]."""
    last = 0.0
    for line in Path(path).read_text().splitlines():
        head = line.split(',')[0].strip()
        if head and not head.startswith('#') and head != 't':
            last = float(head)
    return last


def write_overrides(path, session, record_path, rig):
    """Write the demo's parameter overrides (loaded after the graph's own files)."""
    lines = ['/**/daq_joystick:', '  ros__parameters:', '    source: mock',
             f"    mock.file: '{session}'",
             '/**/pressure_driver:', '  ros__parameters:', '    backend: mock',
             f"    mock.record_path: '{record_path}'"]
    if rig:
        lines += ['/**/stereo_camera:', '  ros__parameters:', f"    video_file: '{rig['video']}'",
                  f"    left_calibration: '{rig['left']}'",
                  f"    right_calibration: '{rig['right']}'", '    fps: 30.0']
    Path(path).write_text('\n'.join(lines) + '\n')


def run(args):
    """
    Run the demo and return the exit status.

    SIGINT, SIGTERM or SIGHUP stop it in order (:class:`.processes.Children`): the
    nodes (the driver writes its safe state), then the recorder (the bag closes); a
    short summary of the partial bag follows, and the status is 128 + the signal's
    number.
    """
    out = Path(args.out).resolve()
    began = time.monotonic()
    try:
        return run_graph(args, out)
    except Interrupted as sig:
        print(f'\ninterrupted by {sig.name} after {time.monotonic() - began:.0f} s; '
              'the graph is stopped', flush=True)
        try:
            summary = summarize(out / 'bag', out / 'regulator_writes.csv')
        except (OSError, ValueError) as err:
            summary = f'no summary of the bag: {err}'
        except KeyboardInterrupt:
            summary = 'summary left out (interrupted again)'
        (out / 'summary.txt').write_text(summary + '\n')
        print(summary, flush=True)
        return sig.exit_status


def run_graph(args, out):
    """Start the graph, watch it for the session, stop it and summarize; return the status."""
    from . import enabled, params_files
    from ...model.params import default_config_path
    from ...ros.demo_probe import watch

    logs = out / 'logs'
    logs.mkdir(parents=True, exist_ok=True)
    seconds = args.seconds or session_length(args.session) + 1.0
    depth = not args.no_depth
    namespace = 'tetrabot_demo'
    record_path = out / 'regulator_writes.csv'
    record_path.unlink(missing_ok=True)
    (out / 'summary.txt').unlink(missing_ok=True)
    bag = out / 'bag'
    if bag.exists():
        for f in bag.iterdir():
            f.unlink()
        bag.rmdir()
    with domain_for_run() as domain, Children() as children:
        env = loopback_env(domain)
        env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE',
                                                              'LOCALHOST')
        os.environ.update({k: env[k] for k in ('ROS_AUTOMATIC_DISCOVERY_RANGE', 'ROS_DOMAIN_ID')})
        rig = None
        if depth:
            from ...vision.synthetic import write_rig
            print('rendering the stereo clip ...', flush=True)
            rig = write_rig(out / 'stereo')
        overrides = out / 'demo_params.yaml'
        write_overrides(overrides, Path(args.session).resolve(), record_path, rig)
        config_dir = default_config_path().parent

        def start(name, argv):
            children.start(name, argv, log=logs / f'{name}.log', env=env)

        start('record', [executable('tetrabot'), 'record', '-o', str(bag),
                         *[t if t.startswith('/') else f'/{namespace}/{t}' for t in RECORDED]])

        def start_node(exe):
            files = params_files(exe, config_dir, daq_joystick=True) + [str(overrides)]
            ros_args = ['--ros-args', '-r', f'__ns:=/{namespace}']
            for f in files:
                ros_args += ['--params-file', f]
            start(exe, [executable(exe), *ros_args])

        nodes = enabled({'daq_joystick': True, 'depth': depth})
        for exe in nodes:
            if exe != 'daq_joystick':
                start_node(exe)
        print(f'started {", ".join(nodes)} and the recorder in /{namespace} '
              f'(ROS_DOMAIN_ID {env["ROS_DOMAIN_ID"]}); logs in {logs}', flush=True)
        try:
            status = watch(children, seconds, namespace, depth,
                           lambda: start_node('daq_joystick'))
        finally:   # the nodes first (the driver writes its safe state), then the recorder
            children.stop(*[name for name, _ in children.procs if name != 'record'])
            children.stop('record')
        if status:
            return status
        summary = summarize(bag, record_path, out / 'demo.png')
    (out / 'summary.txt').write_text(summary + '\n')
    print(summary)
    print(f'bag: {bag}  picture: {out / "demo.png"}  summary: {out / "summary.txt"}')
    return 0


def summarize(bag, record_path, picture=None):
    """Return the summary text of a demo bag, and draw its picture if given."""
    from .report import report
    return report(bag, record_path, picture)
