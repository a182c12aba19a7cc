"""
Running the teleop graph: which nodes, with which parameter files; processes; the demo.

This module is the table: one for ``launch/teleop.launch.py``, ``tetrabot demo`` and
the fault injection, so all start the same nodes with the same configuration.
Parameter files are names in the package's ``config/`` folder (or absolute paths);
every node loads ``tetrabot.yaml`` first. Its modules: :mod:`.processes` (child
processes, started and stopped in order), :mod:`.demo` (``tetrabot demo``) and
:mod:`.report` (the summary and picture of a teleop bag).
"""

from pathlib import Path

#: (executable, its params files after tetrabot.yaml, the switch enabling it or None).
NODES = (
    ('daq_joystick', ('daq_joystick.yaml',), 'daq_joystick'),
    ('joystick_mapper', ('teleop.yaml',), None),
    ('gait_generator', ('teleop.yaml',), None),
    ('twin', (), 'twin'),
    ('pressure_driver', ('driver.yaml',), 'driver'),
    ('robot_markers', (), 'markers'),
    ('stereo_camera', ('stereo.yaml',), 'depth'),
    ('stereo_depth', ('stereo.yaml',), 'depth'),
    ('operator_console', ('console.yaml',), 'console'),
)

#: Default of each switch.
SWITCHES = {'daq_joystick': False, 'driver': True, 'markers': True, 'depth': False,
            'console': False, 'twin': False}

#: The driver backend whose "hardware" is the twin node: it starts the twin too.
TWIN_BACKEND = 'sim'

#: The node that publishes /clock: it stamps from its own simulated time and is never
#: on use_sim_time itself (a node clock on its own /clock would only add a subscription
#: to the process that steps).
CLOCK_SOURCE = 'twin'

#: Nodes restarted when they exit, with the delay in s: pressure_driver exits 1 on a
#: backend loss, and a fresh driver writes the safe pressure at start-up (its only
#: protection against a SIGKILL, after which the outputs hold their last value).
RESPAWN = {'pressure_driver': 2.0}

#: Mapper settings for the DAQ console's joystick (one push switch: remap), layered
#: after teleop.yaml when daq_joystick is on.
DAQ_MAPPER_CONFIG = 'daq_console.yaml'


def enabled(switches=None, backend=None):
    """
    Return the executables that run with ``switches`` (missing ones take SWITCHES).

    Where the twin runs it is the stereo camera (its ``camera_fps``): ``depth`` then
    starts stereo_depth on the twin's frames, and no stereo_camera.
    """
    on = _switched(switches, backend)
    return [exe for exe, _, switch in NODES if (switch is None or on[switch]) and
            not (exe == 'stereo_camera' and on['twin'])]


def _switched(switches, backend):
    """Return every switch: ``switches``, SWITCHES for the missing, the twin on its backend."""
    on = dict(SWITCHES, **(switches or {}))
    on['twin'] = on['twin'] or (on['driver'] and backend == TWIN_BACKEND)
    return on


def sim_time(switches=None, backend=None, given='auto'):
    """
    Return whether every node runs on the twin's ``/clock`` (``use_sim_time``).

    ``given``: the launch argument, ``auto`` (or ''): where the twin runs, as Gazebo's
    users expect: the gait's phase, the timeouts, the joystick session and every stamp
    then follow simulated time, however fast the twin steps. ``true`` / ``false`` force it.
    """
    text = str(given).strip().lower()
    if text in ('', 'auto'):
        return _switched(switches, backend)['twin']
    if text in ('true', '1', 'yes'):
        return True
    if text in ('false', '0', 'no'):
        return False
    raise ValueError(f'use_sim_time must be auto, true or false, not {given!r}')


def overrides(executable, switches=None, backend=None):
    """
    Return the parameters the graph sets on ``executable``.

    The twin renders its camera for depth only; with the twin, robot_markers draws the
    robot at the twin's ground-truth pose (``twin/odom``).
    """
    on = _switched(switches, backend)
    if executable == 'twin' and not on['depth']:
        return {'camera_fps': 0.0}
    if executable == 'robot_markers' and on['twin']:
        return {'odom_topic': 'twin/odom'}
    return {}


#: The nodes that take the measured values of ``tetrabot commission`` (regulators.yaml).
COMMISSIONED = ('pressure_driver', 'gait_generator', 'twin')


def params_files(executable, config_dir, teleop_config='teleop.yaml', daq_joystick=False,
                 commissioned=''):
    """
    Return the params-file paths of ``executable``, in load order.

    ``commissioned``: the regulators.yaml ``tetrabot commission`` wrote ('' none), loaded
    last by the nodes of :data:`COMMISSIONED`.
    """
    files = ['tetrabot.yaml']
    for exe, own, _ in NODES:
        if exe == executable:
            files += [teleop_config if name == 'teleop.yaml' else name for name in own]
            break
    else:
        raise ValueError(f'{executable!r} is not a node of the teleop graph')
    if executable == 'joystick_mapper' and daq_joystick:
        files.append(DAQ_MAPPER_CONFIG)
    if commissioned and executable in COMMISSIONED:
        files.append(commissioned)
    return [str(Path(config_dir, name)) for name in files]


def ros_args(params, namespace=''):
    """Return the ``--ros-args`` of a node in ``namespace`` loading the ``params`` files."""
    args = ['--ros-args']
    if namespace:
        args += ['-r', f'__ns:=/{namespace.strip("/")}']
    for path in params:
        args += ['--params-file', str(path)]
    return args
