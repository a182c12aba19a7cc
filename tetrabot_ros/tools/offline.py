"""
Offline mode: a bag's joystick inputs straight into the teleop core and the gait, no DDS.

Pure Python (no rclpy; bag I/O needs the ``bag`` extra). It drives the two cores the
nodes are thin drivers of, as the nodes do:

* ``joystick_mapper``: :class:`~tetrabot_ros.core.mapper.JoyMapper` turns each ``joy``
  message (at its log time) into a ``gait/command`` (stamped with the Joy's stamp) and
  button actions; its staleness check runs before every input and every tick.
* ``gait_generator``: :class:`~tetrabot_ros.core.generator.Generator` takes the command;
  ``remap_next`` and the top-limb buttons request an orientation, ``self_correct``
  starts a self-correction (no IMU offline); each tick steps it, and what it returns
  is what the node publishes.

The parameters' defaults are the nodes' tables (tetrabot_ros/ros/parameters.py).

Tick times: ``t_k = t_0 + k * tick`` (integer nanoseconds, ``tick`` of the model, t_0 the
log time of the first input) until ``tail`` s after the last input; an input at or
before a tick is handled before it. The gait phase is 2 pi t / period of that absolute
time, as in the node, so a live run on the same clock has the same phase at the same
time. The node also steps at once when the command changes (and restarts its timer),
and its mapper checks staleness every 50 ms: those ticks differ, so pass ``ticks_ns``
(e.g. the ``limb_states`` stamps of a live recording) to step exactly where it did.

The same inputs and parameters always give the same outputs, bit for bit with the
same numpy; :func:`compare_outputs` compares two runs, :func:`compare_live` checks a
live recording against an offline one with timing tolerances (see the README,
"Regression bags and offline mode").
"""

from dataclasses import dataclass, field
import fnmatch
import json

import numpy as np

from ..bag.decode import read_messages
from ..core.commands import MalformedInput
from ..core.generator import Generator, GeneratorConfig
from ..core.mapper import JoyMapper
from ..interfaces import COMMAND_NAMES, LIMB_STATE_NAMES, MODES, PRESSURE_LAYOUT, \
    stamp_seconds, STATE_NAMES, Topic
from ..model.gait import Gait, GaitCommand, Mode
from ..model.kinematics import lengths_from_config, orientations, wrap_angle
from ..model.params import ModelParams, names, ParamError, read_params_file, required_names
from ..model.pressure import PA_PER_BAR, PressureMap
from ..model.topology import CHANNELS
from ..ros.parameters import GAIT_GENERATOR, JOYSTICK_MAPPER

#: Defaults of the nodes' parameters (their tables).
MAPPER_DEFAULTS = {row.name: row.default for row in JOYSTICK_MAPPER}
GENERATOR_DEFAULTS = {row.name: row.default for row in GAIT_GENERATOR}

#: Output topics (relative to the namespace) and their types.
OUTPUT_TOPICS = {
    Topic.PRESSURE_COMMAND: 'std_msgs/msg/Float64MultiArray',
    Topic.LIMB_STATES: 'sensor_msgs/msg/JointState',
    Topic.GAIT_STATE: 'sensor_msgs/msg/JointState',
    Topic.GAIT_COMMAND: 'sensor_msgs/msg/JointState',
    Topic.ORIENTATION: 'std_msgs/msg/String',
    Topic.ESTOP: 'std_msgs/msg/Bool',
}

JOY_TYPE = 'sensor_msgs/msg/Joy'


# --- configuration ---------------------------------------------------------------------
def node_parameters(files, node):
    """
    Return the parameters ``node`` gets from ROS params ``files``, later ones winning.

    Sections apply as rclpy applies them in any namespace: ``/**``, ``node``,
    ``/node`` and wildcard keys such as ``/**/node``.
    """
    values = {}
    for path in files:
        for key, section in read_params_file(path).items():
            key = str(key)
            full = key if key.startswith('/') else '/' + key
            pattern = full.replace('/**', '/*')
            if fnmatch.fnmatchcase('/' + node, pattern) or \
                    fnmatch.fnmatchcase('/ns/' + node, pattern) or full == '/**':
                params = (section or {}).get('ros__parameters') or {}
                values.update(params)
    return values


@dataclass
class OfflineConfig:
    """The model and the node parameters of one offline run."""

    model: ModelParams
    mapper: dict = field(default_factory=lambda: dict(MAPPER_DEFAULTS))
    generator: dict = field(default_factory=lambda: dict(GENERATOR_DEFAULTS))

    @classmethod
    def from_files(cls, mapper_files, generator_files, **model_overrides):
        """Read the params files of each node (in load order); override model values."""
        mapper = dict(MAPPER_DEFAULTS)
        generator = dict(GENERATOR_DEFAULTS)
        m_values = node_parameters(mapper_files, 'joystick_mapper')
        g_values = node_parameters(generator_files, 'gait_generator')
        mapper.update({k: v for k, v in m_values.items() if k in mapper})
        generator.update({k: v for k, v in g_values.items() if k in generator})
        model = {n: g_values[n] for n in names() if n in g_values}
        missing = [n for n in required_names() if n not in model]
        if missing:
            raise ParamError(f'missing model parameter(s) {", ".join(missing)}')
        m_model = {n: m_values.get(n, model[n]) for n in model}
        if m_model != model or set(m_values) & set(names()) - set(model):
            raise ParamError('joystick_mapper and gait_generator get different model '
                             'parameters: ' + ', '.join(n for n in names() if n in m_values
                                                        and m_values[n] != model.get(n)))
        unknown = set(model_overrides) - set(names())
        if unknown:
            raise ParamError(f'unknown model parameter(s): {", ".join(sorted(unknown))}')
        model.update(model_overrides)
        return cls(ModelParams(**model), mapper, generator)

    @classmethod
    def graph(cls, config_dir=None, extra_files=(), daq_joystick=True, **model_overrides):
        """Return the configuration the teleop graph gives both nodes (tools/graph.py)."""
        from . import graph
        from ..model.params import default_config_path

        config_dir = config_dir or default_config_path().parent
        files = {exe: graph.params_files(exe, config_dir, daq_joystick=daq_joystick) +
                 [str(f) for f in extra_files]
                 for exe in ('joystick_mapper', 'gait_generator')}
        return cls.from_files(files['joystick_mapper'], files['gait_generator'],
                              **model_overrides)


# --- inputs ------------------------------------------------------------------------------
@dataclass(frozen=True)
class JoyInput:
    """One ``joy`` message: its log time and header stamp [ns], axes and buttons."""

    t_ns: int
    stamp_ns: int
    axes: tuple
    buttons: tuple


def joy_topic(path):
    """Return the one sensor_msgs/Joy topic of a bag (ValueError if none or several)."""
    from ..bag import open_bag

    found = [n for n, i in open_bag(path).topics.items() if i.msg_type == JOY_TYPE]
    if len(found) != 1:
        raise ValueError(f'{path}: expected one {JOY_TYPE} topic, found {found or "none"}')
    return found[0]


def read_joy(path, topic=None):
    """Return the bag's Joy messages as :class:`JoyInput`, in log-time order."""
    topic = topic or joy_topic(path)
    msgs = read_messages(path, [topic]).get(topic, [])
    joys = [JoyInput(int(t), m.header.stamp.sec * 10**9 + m.header.stamp.nanosec,
                     tuple(float(a) for a in m.axes), tuple(int(b) for b in m.buttons))
            for t, m in msgs]
    return sorted(joys, key=lambda j: j.t_ns)


# --- the run -------------------------------------------------------------------------------
@dataclass
class OfflineOutputs:
    """What the nodes would publish; times in ns (log times = the tick or input times)."""

    ticks_ns: np.ndarray                        # (n,) tick times = header stamps
    pressure_pa: np.ndarray                     # (n, 12) pressure/command
    limbs: np.ndarray                           # (n, 8) limb_states positions
    state: np.ndarray                           # (n, len(STATE_NAMES)) gait/state
    commands: list = field(default_factory=list)       # gait/command: (t, stamp, values)
    orientations: list = field(default_factory=list)   # orientation: (t, json text)
    estops: list = field(default_factory=list)         # estop (true): t

    def column(self, name):
        """Return one gait/state value over time."""
        return self.state[:, STATE_NAMES.index(name)]


def tick_times(joys, tick, tail=1.0):
    """Return the ticks t_0 + k * tick [ns], from the first input to ``tail`` s after the last."""
    step = int(round(tick * 1e9))
    t0, end = joys[0].t_ns, joys[-1].t_ns + int(round(tail * 1e9))
    return t0 + step * np.arange((end - t0) // step + 1, dtype=np.int64)


def run_offline(joys, config, ticks_ns=None, tail=1.0):
    """
    Feed ``joys`` (JoyInput, by log time) through the mapper and the gait; return the outputs.

    ``ticks_ns`` are the gait's step times (default :func:`tick_times`).
    """
    if not joys:
        raise ValueError('no joy messages to run')
    joys = sorted(joys, key=lambda j: j.t_ns)
    ticks = tick_times(joys, config.model.tick, tail) if ticks_ns is None else \
        np.asarray(ticks_ns, dtype=np.int64)
    mapper = JoyMapper.from_parameters(config.mapper, config.model)
    generator = Generator(config.model, GeneratorConfig.from_parameters(config.generator))
    out = OfflineOutputs(ticks, np.empty((len(ticks), CHANNELS)),
                         np.empty((len(ticks), len(LIMB_STATE_NAMES))),
                         np.empty((len(ticks), len(STATE_NAMES))))

    def publish(command, t_ns, stamp_ns):
        out.commands.append((t_ns, stamp_ns, command.values()))
        generator.offer(command, 'joy', t_ns * 1e-9,
                        stamp_seconds(stamp_ns // 10**9, stamp_ns % 10**9))

    def act(action, t_ns):
        # the mapper's service calls and parameter sets on the generator
        if action == 'estop':
            out.estops.append(t_ns)
        elif action == 'remap_next':
            generator.request(generator.next_orientation())
        elif action == 'self_correct':
            generator.self_correct(t_ns * 1e-9)
        else:
            generator.request(generator.keeping_front(action[1]))

    def check_stale(t_ns):
        command = mapper.check_stale(t_ns * 1e-9)
        if command is not None:
            publish(command, t_ns, t_ns)

    i = 0
    for k, t_ns in enumerate(ticks):
        t_ns = int(t_ns)
        while i < len(joys) and joys[i].t_ns <= t_ns:
            joy = joys[i]
            i += 1
            check_stale(joy.t_ns)
            try:
                result = mapper.on_joy(joy.axes, joy.buttons, joy.t_ns * 1e-9)
            except MalformedInput:
                continue
            if result.command is not None:
                publish(result.command, joy.t_ns, joy.stamp_ns or joy.t_ns)
            for action in result.actions:
                act(action, joy.t_ns)
        check_stale(t_ns)
        step = generator.step(t_ns * 1e-9)
        out.pressure_pa[k] = step.pressures_pa
        out.limbs[k] = step.limb_positions
        out.state[k] = step.state
        if step.orientation is not None:
            out.orientations.append((t_ns, step.orientation))
    return out


# --- bags ------------------------------------------------------------------------------------
def _definition(msg_type):
    """Return (definition, type hash) from the installed .msg files, else from rosbags."""
    from ..bag import DefinitionNotFound, message_definition, type_description_hash

    try:
        return message_definition(msg_type)[1], type_description_hash(msg_type)
    except DefinitionNotFound:
        try:
            from rosbags.typesys import get_typestore, Stores
        except ImportError:
            raise DefinitionNotFound(f'no definition of {msg_type}: install ROS 2 '
                                     'messages or rosbags') from None
        store = get_typestore(Stores.ROS2_JAZZY)
        return store.generate_msgdef(msg_type, ros_version=2)[0], store.hash_rihs01(msg_type)


def _stamp(t_ns):
    t_ns = int(t_ns)
    return {'sec': t_ns // 10**9, 'nanosec': t_ns % 10**9}


def _joints(names_, values, stamp_ns):
    return {'header': {'stamp': _stamp(stamp_ns), 'frame_id': ''}, 'name': list(names_),
            'position': [float(v) for v in values], 'velocity': [], 'effort': []}


def pressure_message(values_pa):
    """Return the ``pressure/command`` message (dict) of 12 pressures [Pa]."""
    return {'layout': {'dim': [{'label': label, 'size': size, 'stride': stride}
                               for label, size, stride in PRESSURE_LAYOUT], 'data_offset': 0},
            'data': [float(v) for v in values_pa]}


def write_outputs(outputs, path, namespace='', compression='zstd', custom_data=None):
    """Write ``outputs`` to a new bag at ``path`` (our BagWriter); topics under ``namespace``."""
    from ..bag import BagWriter, qos_profile, require_extra

    require_extra('mcap_ros2')
    from mcap_ros2._dynamic import serialize_dynamic

    namespace = namespace.rstrip('/')
    messages = []
    for k, t in enumerate(outputs.ticks_ns):
        stamp = int(t)      # exact; the node's round(t * 1e9) may be a few 100 ns off
        messages += [(t, 'pressure/command', pressure_message(outputs.pressure_pa[k])),
                     (t, 'limb_states', _joints(LIMB_STATE_NAMES, outputs.limbs[k],
                                                stamp)),
                     (t, 'gait/state', _joints(STATE_NAMES, outputs.state[k], stamp))]
    messages += [(t, 'gait/command', _joints(COMMAND_NAMES, v, s))
                 for t, s, v in outputs.commands]
    messages += [(t, 'orientation', {'data': text}) for t, text in outputs.orientations]
    messages += [(t, 'estop', {'data': True}) for t in outputs.estops]
    order = {name: n for n, name in enumerate(OUTPUT_TOPICS)}
    messages.sort(key=lambda m: (int(m[0]), order[m[1]]))
    encoders = {}
    with BagWriter(path, compression=compression, custom_data=custom_data) as bag:
        for name, msg_type in OUTPUT_TOPICS.items():
            durability = 'transient_local' if name == 'orientation' else 'volatile'
            definition, type_hash = _definition(msg_type)
            bag.add_topic(f'{namespace}/{name}', msg_type, definition=definition,
                          type_hash=type_hash,
                          qos_profiles=[qos_profile(depth=1 if name == 'orientation' else 10,
                                                    durability=durability)])
            encoders[name] = serialize_dynamic(msg_type, definition)[msg_type]
        for t, name, msg in messages:
            bag.write(f'{namespace}/{name}', encoders[name](msg), int(t))
    return path


#: What gait_generator publishes on each step, in this order (ros/gait_generator.py).
TICK_TOPICS = ('pressure/command', 'limb_states', 'gait/state')


def _paired_ticks(recorded):
    """
    Group the TICK_TOPICS messages [(log, publish, msg), ...] of each step; return 3 lists.

    One step publishes the three in order, so sorted by publish time (the publisher's
    source timestamp) a step is a run pressure, limbs, state. A recording that starts
    or stops part-way through a step, or lost a message, leaves an incomplete run,
    which is dropped; pairing by position would shift the topics against each other.
    """
    events = sorted((publish, order, i) for order, items in enumerate(recorded)
                    for i, (_, publish, _) in enumerate(items))
    ticks = ([], [], [])
    j = 0
    while j + 2 < len(events):
        if tuple(e[1] for e in events[j:j + 3]) == (0, 1, 2):
            for order, (_, _, i) in enumerate(events[j:j + 3]):
                ticks[order].append(recorded[order][i][:1] + recorded[order][i][2:])
            j += 3
        else:
            j += 1
    return ticks


def read_outputs(path, namespace=None):
    """Return the :class:`OfflineOutputs` stored in a bag (offline or recorded live)."""
    msgs = read_messages(path, publish_time=True)
    if namespace is None:
        found = [t[:-len('/gait/state')] for t in msgs if t.endswith('/gait/state')]
        if len(found) != 1:
            raise ValueError(f'{path}: expected one gait/state topic, found {found}')
        namespace = found[0]

    def get(name):
        return [(t, m) for t, _, m in msgs.get(f'{namespace}/{name}', [])]

    pressures, limbs, states = _paired_ticks(
        [msgs.get(f'{namespace}/{name}', []) for name in TICK_TOPICS])
    for what, got, want in (('gait/state', [m.name for _, m in states[:1]],
                             list(STATE_NAMES)),
                            ('limb_states', [m.name for _, m in limbs[:1]],
                             list(LIMB_STATE_NAMES))):
        if got and got[0] != want:
            raise ValueError(f'{path}: {what} names {got[0]}, expected {want}')
    for _, m in pressures[:1]:
        shape = tuple((d.label, d.size, d.stride) for d in m.layout.dim)
        if shape != PRESSURE_LAYOUT or m.layout.data_offset != 0:
            raise ValueError(f'{path}: pressure/command layout {shape}')
    n = len(states)

    def stamp(m):
        return m.header.stamp.sec * 10**9 + m.header.stamp.nanosec

    return OfflineOutputs(
        np.array([stamp(m) for _, m in states], dtype=np.int64),
        np.array([m.data for _, m in pressures], dtype=float).reshape(n, CHANNELS),
        np.array([m.position for _, m in limbs], dtype=float).reshape(n, -1),
        np.array([m.position for _, m in states], dtype=float).reshape(n, -1),
        [(t, stamp(m), list(m.position)) for t, m in get('gait/command')],
        [(t, m.data) for t, m in get('orientation')],
        [t for t, m in get('estop') if m.data])


# --- comparisons -----------------------------------------------------------------------
def compare_outputs(a, b, rtol=0.0, atol=0.0):
    """
    Return the differences between two runs (empty: equal), values within atol + rtol |v|.

    ``rtol`` and ``atol`` 0 ask for bit-identical values; angles are compared modulo 2 pi.
    """
    problems = []
    # header stamps are the node's round(t * 1e9) of a float t: within 1 us of the tick
    if len(a.ticks_ns) != len(b.ticks_ns) or np.any(np.abs(a.ticks_ns - b.ticks_ns) > 1000):
        return [f'tick times differ ({len(a.ticks_ns)} vs {len(b.ticks_ns)} ticks)']

    def close(x, y):
        return np.abs(x - y) <= atol + rtol * np.maximum(np.abs(x), np.abs(y))

    for name, x, y, angular in (('pressure/command', a.pressure_pa, b.pressure_pa, False),
                                ('limb_states', a.limbs, b.limbs, True),
                                ('gait/state', a.state, b.state, False)):
        if x.shape != y.shape:
            problems.append(f'{name}: shape {x.shape} vs {y.shape}')
            continue
        ok = close(x, y)
        if angular:
            d = np.abs(wrap_angle(x - y))
            ok |= d <= atol + rtol * np.pi
        if not ok.all():
            k, j = np.argwhere(~ok)[0]
            problems.append(f'{name}: {int(np.count_nonzero(~ok))} values differ, first at '
                            f'tick {k} value {j}: {x[k, j]!r} vs {y[k, j]!r}')
    for name, x, y in (('gait/command', a.commands, b.commands),
                       ('orientation', a.orientations, b.orientations),
                       ('estop', a.estops, b.estops)):
        xs, ys = [_flat(v) for v in x], [_flat(v) for v in y]
        if len(xs) != len(ys) or not all(len(u) == len(v) and close(np.array(u), np.array(v)).all()
                                         for u, v in zip(xs, ys)):
            problems.append(f'{name}: {len(x)} vs {len(y)} messages, contents differ')
    return problems


def _flat(value):
    """Return a message record as a list of numbers (JSON text parsed)."""
    if isinstance(value, (int, np.integer)):
        return [float(value)]
    t, *rest = value
    numbers = [float(t)]
    for r in rest:
        if isinstance(r, str):
            numbers += [float(v) for v in json.loads(r).values() if not isinstance(v, list)]
        elif isinstance(r, (list, tuple, np.ndarray)):
            numbers += [float(v) for v in r]
        else:
            numbers.append(float(r))
    return numbers


@dataclass(frozen=True)
class Segment:
    """A run of ticks with one engaged mode and active orientation."""

    mode: Mode
    orientation: int
    start_s: float
    end_s: float

    @property
    def duration(self):
        """Length [s]."""
        return self.end_s - self.start_s


def segments(outputs, min_duration=0.0):
    """Return the (mode, orientation) runs of ``outputs``, dropping those under min_duration."""
    if not len(outputs.ticks_ns):
        return []
    t = outputs.ticks_ns * 1e-9
    key = np.column_stack((outputs.column('mode'), outputs.column('orientation')))
    change = np.flatnonzero(np.any(np.diff(key, axis=0) != 0, axis=1)) + 1
    bounds = [0, *change.tolist(), len(t)]
    out = []
    for a, b in zip(bounds[:-1], bounds[1:]):
        end = t[b] if b < len(t) else t[-1]
        seg = Segment(MODES[int(key[a, 0])], int(key[a, 1]), float(t[a]), float(end))
        if seg.duration >= min_duration:
            if out and (out[-1].mode, out[-1].orientation) == (seg.mode, seg.orientation):
                out[-1] = Segment(seg.mode, seg.orientation, out[-1].start_s, seg.end_s)
            else:
                out.append(seg)
    return out


def plateaus(outputs, min_ticks=20):
    """
    Return the steady parts of a run: [(first tick, last tick + 1, GaitCommand), ...].

    Steady: mode, orientation and every role's rho unchanged for ``min_ticks`` or more,
    no remap under way, no muscle held back by max_step_bar. The GaitCommand is the
    command of ``gait/command`` followed there (the last one before its first tick).
    """
    cols = [STATE_NAMES.index(n) for n in
            ('mode', 'orientation', 'rho_body', 'rho_front', 'rho_left', 'rho_right')]
    key = outputs.state[:, cols]
    quiet = (outputs.column('remapping') == 0) & (outputs.column('limited') == 0)
    same = np.concatenate(([False], np.all(key[1:] == key[:-1], axis=1) & quiet[1:] &
                           quiet[:-1]))
    cmd_t = np.array([c[0] for c in outputs.commands], dtype=np.int64)
    out = []
    k = 0
    n = len(key)
    while k < n:
        e = k + 1
        while e < n and same[e]:
            e += 1
        if e - k >= min_ticks:
            j = np.searchsorted(cmd_t, outputs.ticks_ns[k], side='right') - 1
            if j >= 0:
                values = dict(zip(COMMAND_NAMES, outputs.commands[j][2]))
                command = GaitCommand(MODES[int(values['mode'])], values['rho_left'],
                                      values['rho_right'])
                out.append((k, e, command))
        k = e
    return out


def steady_pressures(params, command, orientation_index, ticks_ns):
    """Return the steady-state pressures [Pa] of ``command`` at ``ticks_ns`` (the model's)."""
    gait = Gait(params, orientations()[orientation_index])
    return np.array([gait.evaluate(command, int(t) * 1e-9).pressures * PA_PER_BAR
                     for t in ticks_ns])


def check_pairing(outputs, params, tol_pa=1e-3):
    """Return problems if pressures do not follow from limb_states (pairing of a recording)."""
    pmap = PressureMap(params)
    theta, phi = outputs.limbs[:, 0::2], outputs.limbs[:, 1::2]
    free = outputs.column('limited') == 0
    bad = 0
    for k in np.flatnonzero(free):
        lengths = lengths_from_config(theta[k], phi[k], params.muscle_radius)
        if np.max(np.abs(pmap(lengths.reshape(12)) * PA_PER_BAR - outputs.pressure_pa[k])) > \
                tol_pa:
            bad += 1
    return [f'{bad} of {int(free.sum())} pressure messages do not match their limb_states '
            '(lost messages?)'] if bad else []


def _largest_step_per_tick(outputs, tick):
    """
    Return the largest pressure change [Pa] per gait tick between recorded commands.

    The limit holds per tick: where the recording lacks ticks (a recorder that fell
    behind drops messages), the change is spread over the ticks between the two stamps.
    """
    if len(outputs.pressure_pa) < 2:
        return 0.0
    ticks = np.maximum(1.0, np.round(np.diff(outputs.ticks_ns) / (tick * 1e9)))
    return float((np.abs(np.diff(outputs.pressure_pa, axis=0)).max(axis=1) / ticks).max())


def compare_live(live, expected, params, duration_tol=0.25, ramp_tol=0.05,
                 pressure_tol_pa=100.0, min_steady_fraction=0.5):
    """
    Return how a live run differs from the offline expectation (empty: within tolerance).

    * the same sequence of (mode, orientation) segments, each within ``duration_tol`` s
      as long (the first and the last are open-ended and not timed);
    * every pressure step at most ``max_step_bar`` per tick;
    * each steady part of ``expected`` (:func:`plateaus`) is found live (same mode,
      orientation and rho per role) for at least ``min_steady_fraction`` of its length
      and there the pressures are the expected command's steady pressures at the live
      tick times within ``pressure_tol_pa`` where no muscle was held back (the phase is
      the clock time's, so this holds whatever the tick times were), reached within
      ``ramp_tol`` s of the same time into its segment (the rho slew);
    * no e-stop and the same gait/state e-stop flags (none).
    """
    problems = []
    want, got = segments(expected), segments(live, min_duration=0.0)
    w_keys = [(s.mode, s.orientation) for s in want]
    g_keys = [(s.mode, s.orientation) for s in got]
    if w_keys != g_keys:
        problems.append('gait modes differ: expected ' + _keys(want) + '; live ' + _keys(got))
    else:
        for w, g in list(zip(want, got))[1:-1]:
            if abs(w.duration - g.duration) > duration_tol:
                problems.append(f'{w.mode.value} (orientation {w.orientation}) lasted '
                                f'{g.duration:.3f} s live, {w.duration:.3f} s offline')
    step = _largest_step_per_tick(live, params.tick)
    if step > params.max_step_bar * PA_PER_BAR * (1 + 1e-9):
        problems.append(f'pressure step {step / PA_PER_BAR:.4f} bar per tick > max_step_bar '
                        f'{params.max_step_bar}')
    cols = [STATE_NAMES.index(n) for n in
            ('mode', 'orientation', 'rho_body', 'rho_front', 'rho_left', 'rho_right')]
    quiet = (live.column('remapping') == 0) & (live.column('limited') == 0)
    after = 0      # plateaus are looked for live in order
    for a, b, command in _joined(plateaus(expected), expected.state[:, cols],
                                 expected.column('remapping')):
        key = expected.state[a, cols]
        what = (f'{command.mode.value} rho {command.rho_left:.4f}/{command.rho_right:.4f} '
                f'(orientation {int(key[1])})')
        runs = [r for r in _runs(np.all(live.state[:, cols] == key, axis=1)) if r[0] >= after]
        if not runs:
            problems.append(f'steady {what} never reached live')
            continue
        start, end = runs[0]
        after = end
        span = (expected.ticks_ns[b - 1] - expected.ticks_ns[a]) * 1e-9
        duration = (live.ticks_ns[end - 1] - live.ticks_ns[start]) * 1e-9
        if duration < min_steady_fraction * span:
            problems.append(f'steady {what}: {duration:.2f} s live, {span:.2f} s offline')
        # how long after its command the plateau was reached (the rho slew, remaps)
        ramp_want = _since_command(expected, a, command)
        ramp_got = _since_command(live, start, command)
        if a > 0 and ramp_want is not None and (
                ramp_got is None or abs(ramp_want - ramp_got) > ramp_tol):
            problems.append(f'steady {what} reached {ramp_got} s after its command live, '
                            f'{ramp_want:.3f} s offline')
        steady = np.arange(start, end)[quiet[start:end]]
        want_pa = steady_pressures(params, command, int(key[1]), live.ticks_ns[steady])
        err = np.abs(want_pa - live.pressure_pa[steady]).max() if len(steady) else 0.0
        if err > pressure_tol_pa:
            problems.append(f'steady {what}: pressures off by {err:.1f} Pa')
    if len(live.estops) != len(expected.estops):
        problems.append(f'estop: {len(live.estops)} live, {len(expected.estops)} offline')
    if np.any(live.column('estop') != 0) != np.any(expected.column('estop') != 0):
        problems.append('gait/state e-stop flags differ')
    return problems


def _joined(parts, keys, remapping):
    """
    Return ``plateaus`` as whole steady runs: [(first tick, end, command)].

    Ticks the limiter holds back (steady gaits above rho 0.099 m at tau 100 on the
    common-mode pressure map) split a run whose mode, orientation and rho stay, and can
    delay its start; each run starts where its values were reached (no remap under way).
    """
    out = []
    for a, b, command in parts:
        if out and out[-1][2] == command and np.all(keys[out[-1][0]:b] == keys[a]):
            out[-1] = (out[-1][0], b, command)
            continue
        while a > 0 and not remapping[a - 1] and np.all(keys[a - 1] == keys[a]) and (
                not out or a > out[-1][1]):
            a -= 1
        out.append((a, b, command))
    return out


def _runs(mask):
    """Return [(start, end), ...] of the runs of True in ``mask``."""
    edges = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    return list(zip(np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist()))


def _since_command(outputs, k, command):
    """Return the time [s] from the onset of ``command`` on gait/command to tick ``k``."""
    t_k = int(outputs.ticks_ns[k])
    onset = None
    for t, _, values in outputs.commands:
        if t > t_k:
            break
        v = dict(zip(COMMAND_NAMES, values))
        same = (MODES[int(v['mode'])], v['rho_left'], v['rho_right']) == \
            (command.mode, command.rho_left, command.rho_right)
        onset = (onset if onset is not None else t) if same else None
    return None if onset is None else round((t_k - onset) * 1e-9, 6)


def _keys(segs):
    return ', '.join(f'{s.mode.value}@{s.orientation}' for s in segs)


def mode_sequence(outputs):
    """Return [(mode value, orientation, duration s), ...] of a run."""
    return [(s.mode.value, s.orientation, round(s.duration, 3)) for s in segments(outputs)]
