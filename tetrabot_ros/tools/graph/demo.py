"""
The demo run (``tetrabot demo``): the teleop graph, a joystick session, a bag and its report.

Starts the nodes of :mod:`tetrabot_ros.tools.graph` (as ``launch/teleop.launch.py`` does,
with the same config files) plus ``daq_joystick`` playing a joystick session and,
optionally, the depth pipeline on a rendered stereo clip; on the ``sim`` backend (the
default) the twin node too, the driver's "hardware", rendering ``demo.mp4``; records
everything with ``tetrabot record``; watches the run through
:mod:`tetrabot_ros.ros.demo_probe`; then prints a summary and draws a picture from the
bag (:mod:`.report`). On the twin every node, the recorder and the probe run on the
twin's ``/clock`` (``use_sim_time``, :func:`tetrabot_ros.tools.graph.sim_time`): the
session, the gait and the bag's times are simulated time, and the run lasts
``--seconds`` of it however fast the machine lets the twin step.
"""

import os
from pathlib import Path
import time

from . import CLOCK_SOURCE, TWIN_BACKEND
from .processes import Children, executable, Interrupted
from ..domains import domain_for_run, loopback_env

#: Topics the demo records (relative: the graph runs in the demo's namespace).
RECORDED = ('joy', 'gait/command', 'gait/state', 'pressure/command', 'pressure/measured',
            'limb_states', 'orientation', 'estop', 'obstacle_range', '/diagnostics')

#: Recorded besides on the twin: its ground truth.
RECORDED_TWIN = ('twin/odom',)

#: The driver backends the demo runs on: the twin's, and the mock (no physics).
BACKENDS = (TWIN_BACKEND, 'mock')

#: Frames per simulated second of the twin's demo.mp4: each is a render on the CPU
#: (about 20 ms at 640x480 with Mesa's EGL here), and at 30 the twin fell behind real time.
DEMO_VIDEO_FPS = 15.0

SESSION = Path(__file__).resolve().parents[2] / 'data' / 'demo_session.csv'

#: The session plays once its ``joy`` subscribers listen: the mapper, the recorder and the
#: demo's probe (a new DDS participant can take seconds to be discovered; the first rows
#: of the session would be lost).
JOY_SUBSCRIBERS = 3


def session_length(path):
    """Return the time of the session file's last row [s]."""
    last = 0.0
    for line in Path(path).read_text().splitlines():
        head = line.split(',')[0].strip()
        if head and not head.startswith('#') and head != 't':
            last = float(head)
    return last


def write_overrides(path, session, record_path, rig, twin=None, graph=None, sim_time=False):
    """
    Write the demo's parameter overrides (loaded after the graph's own files).

    ``record_path``: the mock backend's record of regulator writes; ``rig``: the
    rendered stereo clip for stereo_camera, or None; ``twin``: the twin node's
    parameters when the driver's hardware is the twin (backend sim), else None;
    ``graph``: {node: parameters} the graph sets (:func:`tetrabot_ros.tools.graph.overrides`);
    ``sim_time``: ``use_sim_time`` on every node. The session starts on a whole gait
    period of the joystick's clock, so each of its rows lands at the same gait phase in
    every run.
    """
    import yaml

    from ...model.params import load_params

    nodes = dict(graph or {})
    nodes.update({'daq_joystick': {'source': 'mock', 'mock.file': str(session),
                                   'start_after_subscribers': JOY_SUBSCRIBERS,
                                   'start_align_s': float(load_params().period)},
                  'pressure_driver': {'backend': 'mock', 'mock.record_path': str(record_path)}})
    if twin is not None:
        nodes['pressure_driver'] = {'backend': TWIN_BACKEND}
        nodes['twin'] = dict(nodes.get('twin', {}), **twin)
    if rig:
        nodes['stereo_camera'] = {'video_file': str(rig['video']),
                                  'left_calibration': str(rig['left']),
                                  'right_calibration': str(rig['right']), 'fps': 30.0}
    if sim_time:
        nodes[CLOCK_SOURCE] = dict(nodes.get(CLOCK_SOURCE, {}), use_sim_time=False)
    layers = {'/**': {'ros__parameters': {'use_sim_time': True}}} if sim_time else {}
    layers.update({f'/**/{name}': {'ros__parameters': p} for name, p in nodes.items()})
    Path(path).write_text(yaml.safe_dump(layers, sort_keys=False))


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
            summary = summarize(out / 'bag', out / 'regulator_writes.csv', logs=out / 'logs')
        except (OSError, ValueError) as err:
            summary = f'no summary of the bag: {err}'
        except KeyboardInterrupt:
            summary = 'summary left out (interrupted again)'
        (out / 'summary.txt').write_text(summary + '\n')
        print(summary, flush=True)
        return sig.exit_status


def run_graph(args, out):
    """Start the graph, watch it for the session, stop it and summarize; return the status."""
    from . import enabled, params_files, sim_time
    from . import overrides as overrides_of
    from ...model.params import default_config_path
    from ...ros.demo_probe import watch

    logs = out / 'logs'
    logs.mkdir(parents=True, exist_ok=True)
    seconds = args.seconds or session_length(args.session) + 1.0
    depth = not args.no_depth
    backend = getattr(args, 'backend', TWIN_BACKEND)
    if backend not in BACKENDS:
        raise ValueError(f'--backend must be one of {", ".join(BACKENDS)}, not {backend!r}')
    on_twin = backend == TWIN_BACKEND
    on_sim_time = sim_time({'daq_joystick': True, 'depth': depth}, backend)
    namespace = 'tetrabot_demo'
    record_path = out / 'regulator_writes.csv'
    video = out / 'demo.mp4'
    video_fps = getattr(args, 'video_fps', DEMO_VIDEO_FPS)
    if not (0.0 <= video_fps <= 60.0):
        raise ValueError(f'--video-fps must be in 0..60, got {video_fps}')
    for old in (record_path, out / 'summary.txt', video, out / 'demo.png'):
        old.unlink(missing_ok=True)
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
        if depth and 'stereo_camera' in enabled({'depth': True}, backend):
            from ...vision.synthetic import write_rig
            print('rendering the stereo clip ...', flush=True)
            rig = write_rig(out / 'stereo')
        overrides = out / 'demo_params.yaml'
        nodes = enabled({'daq_joystick': True, 'depth': depth}, backend)
        twin = None
        if on_twin:
            twin = {'video_file': str(video) if video_fps > 0 else '',
                    'video_fps': float(video_fps or DEMO_VIDEO_FPS)}
        write_overrides(overrides, Path(args.session).resolve(), record_path, rig, twin,
                        {exe: overrides_of(exe, {'depth': depth}, backend) for exe in nodes
                         if overrides_of(exe, {'depth': depth}, backend)}, on_sim_time)
        config_dir = default_config_path().parent

        def start(name, argv):
            children.start(name, argv, log=logs / f'{name}.log', env=env)

        start('record', [executable('tetrabot'), 'record', '-o', str(bag),
                         *(['--use-sim-time'] if on_sim_time else []),
                         *[t if t.startswith('/') else f'/{namespace}/{t}'
                           for t in RECORDED + (RECORDED_TWIN if on_twin else ())]])

        def start_node(exe):
            files = params_files(exe, config_dir, daq_joystick=True) + [str(overrides)]
            ros_args = ['--ros-args', '-r', f'__ns:=/{namespace}']
            for f in files:
                ros_args += ['--params-file', f]
            start(exe, [executable(exe), *ros_args])

        for exe in nodes:
            if exe != 'daq_joystick':
                start_node(exe)
        print(f'started {", ".join(nodes)} and the recorder in /{namespace} on the '
              f'{backend} backend (ROS_DOMAIN_ID {env["ROS_DOMAIN_ID"]}); logs in {logs}',
              flush=True)
        try:
            status = watch(children, seconds, namespace, depth,
                           lambda: start_node('daq_joystick'), on_sim_time)
        finally:
            stop_in_order(children)
        if status:
            return status
        summary = summarize(bag, record_path, out / 'demo.png', logs)
    (out / 'summary.txt').write_text(summary + '\n')
    print(summary)
    shown = [f'bag: {bag}', f'picture: {out / "demo.png"}']
    if video.exists():
        shown.append(f'video: {video}')
    print('  '.join(shown + [f'summary: {out / "summary.txt"}']))
    return 0


def stop_in_order(children):
    """
    Stop the graph: the nodes, then the twin, then the recorder.

    The driver writes its safe state into the twin as it stops, and the bag gets
    what the nodes sent last.
    """
    last = ('twin', 'record')
    children.stop(*[name for name, _ in children.procs if name not in last])
    for name in last:
        children.stop(name)


def twin_line(logs):
    """Return the twin's closing line from its log (setpoints last written, video), or None."""
    log = Path(logs) / 'twin.log'
    if not log.exists():
        return None
    lines = [line.split(']: ', 1)[-1] for line in log.read_text(errors='replace').splitlines()
             if 's simulated, ' in line]
    return lines[-1] if lines else None


def summarize(bag, record_path, picture=None, logs=None):
    """Return the summary text of a demo bag, and draw its picture if given."""
    from .report import report
    text = report(bag, record_path, picture)
    closing = twin_line(logs) if logs is not None else None
    return text + (f'\n{closing}' if closing else '')
