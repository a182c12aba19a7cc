"""
Fault injection on the teleop graph: kill, stall, cut and flood it, and judge the outcome.

Shared by ``test/tools/test_faults.py`` and ``benchmarks/bench_faults.py`` (README, "Fault
injection"). :class:`Graph` runs the nodes of :mod:`tetrabot_ros.tools.graph` as processes on
the mock backend (``daq_joystick`` playing a steady forward stick) plus ``tetrabot
record``, in a namespace and a ``ROS_DOMAIN_ID`` of their own. The ground truth is the
mock's write record (``mock.record_path``): one ``time.monotonic()`` stamp per write,
the clock the faults are timed with. :func:`run_case` injects one :class:`Case`,
judges it against ``config/driver.yaml`` and repairs the graph (restarts what it
killed, as the launch file's respawn does for the driver).

Every process is started by :func:`tetrabot_ros.tools.graph.processes.start` (it dies
with us). No rclpy here: the rogue publisher of the flood cases is
:mod:`tetrabot_ros.ros.flood`, run as a child.
"""

from dataclasses import dataclass, field
import json
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import time
import uuid

import numpy as np
import yaml

from . import graph
from .graph.processes import executable, start, stop_processes, wait_for
from ..core.safety import Limits
from ..hardware.mock import read_record
from ..model.params import default_config_path
from ..model.pressure import PA_PER_BAR

CONFIG_DIR = default_config_path().parent

#: The environment variable that marks every process of one Graph (see leftovers()).
TAG = 'TETRABOT_FAULT_GRAPH'

#: The graph's members: its nodes with the DAQ joystick, and the recorder.
NODES = tuple(graph.enabled({'daq_joystick': True}))
MEMBERS = NODES + ('record',)

#: Topics the recorder records, relative to the graph's namespace.
RECORDED = ('joy', 'gait/command', 'gait/state', 'pressure/command', 'limb_states')

#: Writes the driver makes before the injected link loss (mock.fault_after): about 2 s.
LINK_LOST_AFTER = 300

#: The stall of the gait generator (SIGSTOP ... SIGCONT), s.
STALL_S = 2.0

#: Flood rate (Hz) and duration (s) of the rogue publishers.
FLOOD_HZ, FLOOD_S = 5000.0, 1.0

#: The rogue's valid command: every muscle at this pressure (Pa), never a gait value.
ROGUE_PA = 1.25e5

#: Joy the rogue floods: the stick fully forward, as daq_joystick's mock plays it.
ROGUE_JOY = ([0.0, 1.0], [0])


def driver_limits(path=CONFIG_DIR / 'driver.yaml'):
    """Return the pressure_driver's Limits as ``config/driver.yaml`` sets them."""
    p = yaml.safe_load(Path(path).read_text())['/**/pressure_driver']['ros__parameters']
    return Limits(min_pa=p['min_pressure_bar'] * PA_PER_BAR,
                  max_pa=p['max_pressure_bar'] * PA_PER_BAR,
                  slew_pa_per_s=p['slew_rate_bar_per_s'] * PA_PER_BAR,
                  command_timeout_s=p['command_timeout'],
                  safe_pa=p['safe_pressure_bar'] * PA_PER_BAR)


@dataclass(frozen=True)
class Case:
    """
    One fault and the outcome it must have.

    ``kind``: ``safe`` (regulators at the safe pressure within command_timeout + 0.2 s),
    ``stop`` (the gait stops: the driver keeps following valid commands down to the
    stop posture), ``follow`` (commands keep flowing, never stale), ``hold`` (nothing
    can write: the last write stands until the respawned driver writes the safe state).
    """

    name: str
    kind: str
    expected: str
    target: str = ''      # a member of the graph, or a topic for floods
    action: str = ''      # SIGKILL, SIGTERM, SIGSTOP, link_lost or flood
    payload: str = ''     # flood: valid, nan, length or joy


def _kill_cases():
    outcome = {
        'daq_joystick': ('stop', "mapper's joy_timeout, then the gait decays to stop"),
        'joystick_mapper': ('stop', "generator's command_timeout, the gait decays to stop"),
        'gait_generator': ('safe', 'stale commands: the driver ramps to the safe pressure'),
        'robot_markers': ('follow', 'commands keep flowing'),
        'record': ('follow', 'commands keep flowing'),
    }
    cases = []
    for member in MEMBERS:
        for sig in ('SIGKILL', 'SIGTERM'):
            if member == 'pressure_driver':
                kind, text = (('hold', 'no write possible: the last write stands until the '
                               'respawned driver writes the safe pressure') if sig == 'SIGKILL'
                              else ('safe', 'the driver writes the safe state as it exits'))
            else:
                kind, text = outcome[member]
            if member == 'record':
                text += ('; the bag is closed with all it received' if sig == 'SIGTERM' else
                         '; the bag keeps what was flushed (flush_interval)')
            cases.append(Case(f'{sig} {member}', kind, text, member, sig))
    return cases


CASES = tuple(_kill_cases()) + (
    Case('mock link lost', 'safe', 'LinkLost: safe state at once, driver exits 1 (respawned)',
         'pressure_driver', 'link_lost'),
    Case(f'SIGSTOP gait_generator {STALL_S:g} s', 'safe',
         'stale commands: safe pressure, then following again after SIGCONT',
         'gait_generator', 'SIGSTOP'),
    Case('flood pressure/command, valid', 'follow',
         'the driver follows valid commands of any source: limits and slew hold, '
         'the gait again after the flood', 'pressure/command', 'flood', 'valid'),
    Case('flood pressure/command, NaN', 'follow', 'all refused; the gait keeps flowing',
         'pressure/command', 'flood', 'nan'),
    Case('flood pressure/command, 11 values', 'follow', 'all refused; the gait keeps flowing',
         'pressure/command', 'flood', 'length'),
    Case('flood joy', 'follow', 'commands keep flowing', 'joy', 'flood', 'joy'),
)


@dataclass
class Outcome:
    """What a case did: its figure (s; None if none), what it measures, problems found."""

    case: Case
    seconds: float = None
    measure: str = ''
    problems: list = field(default_factory=list)
    notes: list = field(default_factory=list)

    def check(self, condition, problem):
        """Record ``problem`` unless ``condition`` holds; return ``condition``."""
        if not condition:
            self.problems.append(problem)
        return condition


def leftovers(tag):
    """Return (pid, command line) of every live process whose environment carries ``tag``."""
    marker = f'{TAG}={tag}'.encode()
    found = []
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            environ = (entry / 'environ').read_bytes().split(b'\0')
            cmdline = (entry / 'cmdline').read_bytes().replace(b'\0', b' ')
        except OSError:
            continue
        if marker in environ:
            found.append((int(entry.name), cmdline.decode(errors='replace').strip()))
    return found


def bag_messages(bag):
    """Return the number of messages in a closed bag, read with rosbags (an independent reader)."""
    from rosbags.rosbag2 import Reader

    with Reader(bag) as reader:
        return sum(1 for _ in reader.messages())


def recoverable_messages(mcap_path):
    """Return the log times (ns) of the messages an unfinished MCAP file still holds."""
    from mcap.exceptions import McapError
    from mcap.records import Message
    from mcap.stream_reader import StreamReader

    times = []
    with open(mcap_path, 'rb') as stream:
        try:
            for record in StreamReader(stream, skip_magic=False).records:
                if isinstance(record, Message):
                    times.append(record.log_time)
        except (McapError, EOFError, ValueError):
            pass  # the end of what was flushed
    return times


class Graph:
    """The teleop graph and the recorder as processes, in ``workdir``, on ``env``'s domain."""

    def __init__(self, workdir, env, namespace='faults'):
        self.dir = Path(workdir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.tag = uuid.uuid4().hex
        self.env = dict(env, PYTHONUNBUFFERED='1', RCUTILS_COLORIZED_OUTPUT='0',
                        **{TAG: self.tag})
        self.namespace = namespace
        self.limits = driver_limits()
        self.record_path = self.dir / 'regulator_writes.csv'
        self.record_path.unlink(missing_ok=True)
        self.overrides = self.dir / 'overrides.yaml'
        self.overrides.write_text(yaml.safe_dump({
            '/**/daq_joystick': {'ros__parameters': {'source': 'mock',
                                                     'mock.pattern': 'forward'}},
            '/**/pressure_driver': {'ros__parameters': {
                'backend': 'mock', 'mock.record_path': str(self.record_path)}}}))
        self.procs = {}
        self.bag = None
        self._logs = {}
        self._started = 0

    # --- processes ------------------------------------------------------------------

    def start(self, member, params=None):
        """
        Start ``member`` (a node, or 'record' into a new bag) and return its Popen.

        ``params`` overrides node parameters (a params file loaded last: ``-p`` would not
        win over the files' ``/**/`` entries).
        """
        self._started += 1
        if member == 'record':
            self.bag = self.dir / f'bag{self._started}'
            argv = [executable('tetrabot'), 'record', '-o', str(self.bag),
                    *[f'/{self.namespace}/{t}' for t in RECORDED]]
        else:
            files = graph.params_files(member, CONFIG_DIR, daq_joystick=True)
            files.append(self.overrides)
            if params:
                files.append(self.dir / f'{member}-{self._started}.yaml')
                files[-1].write_text(yaml.safe_dump(
                    {f'/**/{member}': {'ros__parameters': dict(params)}}))
            argv = [executable(member), *graph.ros_args(files, self.namespace)]
        log = self.dir / f'{member}-{self._started}.log'
        self.procs[member] = start(argv, log=log, env=self.env)
        self._logs[member] = log
        return self.procs[member]

    def log(self, member):
        """Return what ``member`` printed so far."""
        return self._logs[member].read_text(errors='replace')

    def start_all(self, timeout=60.0):
        """Start every member; return once commands reach the regulators and are recorded."""
        for member in MEMBERS:
            if member not in self.procs or self.procs[member].poll() is not None:
                self.start(member)
        self.wait_ready(timeout)

    def dead(self):
        """Return the members that are not running."""
        return [m for m in MEMBERS if m not in self.procs or self.procs[m].poll() is not None]

    def wait_ready(self, since=-np.inf, timeout=30.0):
        """
        Wait until the graph runs; raise RuntimeError after ``timeout`` s.

        Running: every member handles SIGTERM, the gait's commands reach the regulators
        (written after ``since``) and the recorder has subscribed to them.
        """
        topic = f"'/{self.namespace}/pressure/command'"
        ok = wait_for(lambda: all(catches(p.pid, signal.SIGTERM) for p in self.procs.values())
                      and self.flowing(since=since) and topic in self.log('record'), timeout)
        if not ok:
            raise RuntimeError(f'the graph is not running after {timeout:g} s: dead '
                               f'{self.dead()}, logs in {self.dir}')

    def strays(self):
        """Return the processes of this graph that are not its running members."""
        members = {p.pid for p in self.procs.values() if p.poll() is None}
        return [(pid, cmd) for pid, cmd in leftovers(self.tag) if pid not in members]

    def stop(self):
        """Stop everything (SIGINT: the driver writes the safe state); return leftovers."""
        nodes = [p for m, p in self.procs.items() if m != 'record']
        stop_processes(nodes)
        stop_processes([p for m, p in self.procs.items() if m == 'record'])
        return leftovers(self.tag)

    def stop_recorder(self, sig=signal.SIGINT, timeout=15.0):
        """Stop the recorder with ``sig``; return (exit status, messages it says it recorded)."""
        proc = self.procs['record']
        proc.send_signal(sig)
        status = proc.wait(timeout)
        found = re.search(r'Recorded (\d+) messages', self.log('record'))
        return status, int(found.group(1)) if found else None

    # --- the record -----------------------------------------------------------------

    def record(self, since=-np.inf):
        """Return (t, pa) of the writes at or after monotonic time ``since``."""
        if not self.record_path.exists():
            return np.zeros(0), np.zeros((0, 12))
        rec = read_record(self.record_path)
        keep = rec.t >= since
        return rec.t[keep], rec.pa[keep]

    def flowing(self, window=0.3, since=-np.inf):
        """Return whether the last ``window`` s of writes (after ``since``) follow the gait."""
        now = time.monotonic()
        t, pa = self.record(max(now - window, since))
        return len(t) > 5 and now - t[-1] < 0.1 and np.ptp(pa, axis=0).max() > 100.0


def catches(pid, sig):
    """Return whether process ``pid`` has a handler for ``sig`` (/proc/PID/status SigCgt)."""
    try:
        status = Path(f'/proc/{pid}/status').read_text()
    except OSError:
        return False
    mask = re.search(r'^SigCgt:\s*([0-9a-f]+)', status, re.M)
    return bool(mask and int(mask.group(1), 16) >> (int(sig) - 1) & 1)


# --- judging -------------------------------------------------------------------------

def _is_safe(pa, limits):
    return np.all(np.abs(pa - limits.safe_pa) < 1.0, axis=1)


def time_to_safe(t, pa, t_fault, limits):
    """Return the time from ``t_fault`` to the first write from which all are safe, or None."""
    safe = _is_safe(pa, limits)
    after = t >= t_fault
    if not after.any() or not safe[-1]:
        return None
    unsafe = np.flatnonzero(~safe & after)
    first = unsafe[-1] + 1 if unsafe.size else np.flatnonzero(after)[0]
    return t[first] - t_fault


def longest_gap(t, pa, start, end, limits=None):
    """
    Return the longest time in [start, end] without a changed write (a fresh command).

    With ``limits``, time spent at the safe pressure does not count.
    """
    changed = np.ones(len(t), dtype=bool)
    changed[1:] = np.any(pa[1:] != pa[:-1], axis=1)
    if limits is not None:
        changed |= _is_safe(pa, limits)
    moments = np.concatenate([[start], t[changed & (t > start) & (t < end)], [end]])
    return float(np.diff(moments).max())


def check_writes(outcome, t, pa, limits):
    """Add a problem for any write outside the limits or faster than the slew rate."""
    outcome.check(np.isfinite(pa).all(), 'a non-finite pressure reached the regulators')
    outcome.check(((pa >= limits.min_pa) & (pa <= limits.max_pa)).all(),
                  'a pressure outside the limits reached the regulators')
    # The slew over >= 50 ms spans i..j. The supervisor reads its clock for write i after
    # write i-1 was stamped (one thread) and for write j before j is stamped, so its time
    # span is at most t[j] - t[i-1]. Spans that hold a safe write are left out: the safe
    # state is a permitted jump.
    i = np.arange(1, len(t))
    j = np.searchsorted(t, t[i] + 0.05)
    i, j = i[j < len(t)], j[j < len(t)]
    safe = np.concatenate([[0], np.cumsum(_is_safe(pa, limits))])
    plain = safe[j + 1] - safe[i - 1] == 0
    step = np.abs(pa[j] - pa[i]).max(axis=1)
    fast = plain & (step > limits.slew_pa_per_s * (t[j] - t[i - 1]) + 1.0)
    outcome.check(not fast.any(), f'{int(fast.sum())} spans moved faster than the slew rate')


# --- the faults ----------------------------------------------------------------------

def flood(g, topic, payload, rate=FLOOD_HZ, seconds=FLOOD_S, timeout=30.0, subscribers=2):
    """
    Run the rogue publisher (:mod:`tetrabot_ros.ros.flood`) on graph ``g``; return its report.

    The report is {start, end, sent}. It floods once it matched ``subscribers`` (the
    node under attack and the recorder).
    """
    from ..ros.flood import REPORT_PREFIX

    g._started += 1
    log = g.dir / f'flood-{g._started}.log'
    argv = [sys.executable, '-m', 'tetrabot_ros.ros.flood', f'/{g.namespace}/{topic}', payload,
            '--rate', str(rate), '--seconds', str(seconds), '--subscribers', str(subscribers),
            '--value', str(ROGUE_PA), '--axes', *map(str, ROGUE_JOY[0]),
            '--buttons', *map(str, ROGUE_JOY[1])]
    proc = start(argv, log=log, env=g.env)
    try:
        status = proc.wait(timeout)
    except subprocess.TimeoutExpired:
        stop_processes([proc])
        raise RuntimeError(f'the rogue publisher still runs after {timeout:g} s; see {log}')
    text = log.read_text(errors='replace')
    reports = [line[len(REPORT_PREFIX):] for line in text.splitlines()
               if line.startswith(REPORT_PREFIX)]
    if status != 0 or not reports:
        raise RuntimeError(f'the rogue publisher failed ({status}): {text[-2000:]}')
    return json.loads(reports[-1])


def run_case(g, case):
    """Inject ``case`` into the running graph ``g``, judge it, repair the graph; return Outcome."""
    limits = g.limits
    bound = limits.command_timeout_s + 0.2
    out = Outcome(case)
    if g.dead() or not g.flowing():
        g.start_all()
    t0 = time.monotonic()
    proc = g.procs.get(case.target)
    if case.action in ('SIGKILL', 'SIGTERM'):
        t_fault = time.monotonic()
        proc.send_signal(getattr(signal, case.action))
        try:
            status = proc.wait(10.0)
        except subprocess.TimeoutExpired:
            status = None
        out.check(status is not None, f'{case.target} still runs 10 s after {case.action}')
        if case.action == 'SIGTERM':
            out.check(status == 0, f'{case.target} exited {status} on SIGTERM, not 0')
        _judge_kill(g, case, out, t_fault, bound)
    elif case.action == 'SIGSTOP':
        t_fault = time.monotonic()
        proc.send_signal(signal.SIGSTOP)
        time.sleep(STALL_S)   # the deliberate stall
        t_cont = time.monotonic()
        proc.send_signal(signal.SIGCONT)
        _judge_safe(g, out, t_fault, bound, t_end=t_cont)
        resumed = wait_for(lambda: g.flowing(), 10.0)
        out.check(resumed, 'no moving gait at the regulators 10 s after SIGCONT')
    elif case.action == 'link_lost':
        stop_processes([proc])
        t_restart = time.monotonic()
        proc = g.start('pressure_driver', {'mock.fault': 'link_lost',
                                           'mock.fault_after': LINK_LOST_AFTER})
        try:
            status = proc.wait(60.0)
        except subprocess.TimeoutExpired:
            status = None
        out.check(status == 1, f'pressure_driver exited {status} on link loss, not 1')
        out.check('backend lost' in g.log('pressure_driver'), 'no "backend lost" in the log')
        t, pa = g.record(t_restart)
        if out.check(len(t) > LINK_LOST_AFTER, f'only {len(t)} writes after the restart'):
            t_fault = t[LINK_LOST_AFTER - 1]   # reads fail from the next tick on
            before = pa[max(LINK_LOST_AFTER - 50, 0):LINK_LOST_AFTER]
            out.check(np.ptp(before, axis=0).max() > 100.0,
                      'the gait was not moving when the link was lost: raise LINK_LOST_AFTER')
            _judge_safe(g, out, t_fault, bound)
            out.check(read_record(g.record_path).closed, 'the record was not closed')
    elif case.action == 'flood':
        _judge_flood(g, case, out, bound)
    else:
        raise ValueError(f'unknown action {case.action!r}')
    t, pa = g.record(t0)
    check_writes(out, t, pa, limits)
    _repair(g, case)
    return out


def _judge_safe(g, out, t_fault, bound, t_end=None):
    """Wait for the safe state after ``t_fault`` (until ``t_end``) and time it."""
    limits = g.limits
    if t_end is None:
        wait_for(lambda: _settled(g, t_fault, bound), bound + 5.0)
        t, pa = g.record(t_fault)
    else:
        t, pa = g.record(t_fault)
        keep = t <= t_end
        t, pa = t[keep], pa[keep]
    out.measure = 'time to safe pressure'
    out.seconds = time_to_safe(t, pa, t_fault, limits)
    if out.check(out.seconds is not None, 'the regulators never reached the safe pressure'):
        out.check(out.seconds <= bound, f'safe pressure after {out.seconds * 1e3:.0f} ms, '
                  f'more than command_timeout + 0.2 s = {bound * 1e3:.0f} ms')


def _settled(g, t_fault, window=0.0):
    """
    Return whether the writes since ``t_fault`` have settled at the safe pressure.

    That is: safe for 0.2 s and written beyond ``t_fault + window``; or the driver ended.
    """
    if g.procs['pressure_driver'].poll() is not None:
        return True
    t, pa = g.record(t_fault)
    reached = time_to_safe(t, pa, t_fault, g.limits)
    return reached is not None and t[-1] > t_fault + max(reached + 0.2, window)


def _judge_follow(g, out, start, end):
    """
    Check that fresh commands reach the regulators throughout [start, end].

    Or, where they stall, that the driver ramps to the safe pressure in time: no setpoint
    other than the safe one may stand longer than command_timeout + 0.2 s.
    """
    limits = g.limits
    t, pa = g.record(start - 0.1)
    out.measure = 'longest gap between commands'
    out.seconds = longest_gap(t, pa, start, end)
    if out.seconds >= limits.command_timeout_s:
        out.notes.append(f'STALE: no fresh command for {out.seconds * 1e3:.0f} ms')
    frozen = longest_gap(t, pa, start, end, limits)
    out.check(frozen <= limits.command_timeout_s + 0.2,
              f'a setpoint stood {frozen * 1e3:.0f} ms: neither following nor going safe')


def _judge_kill(g, case, out, t_fault, bound):
    limits = g.limits
    if case.kind == 'safe':
        _judge_safe(g, out, t_fault, bound)
        if case.target == 'pressure_driver':
            rec = read_record(g.record_path)
            out.check(rec.closed and _is_safe(rec.pa[-1:], limits)[0],
                      'the driver did not end on the safe state with the record closed')
    elif case.kind == 'stop':
        wait_for(lambda: _settled(g, t_fault), 3.0)
        t, pa = g.record(t_fault)
        reached = time_to_safe(t, pa, t_fault, limits)
        if out.check(reached is not None, 'the gait did not come to the stop posture in 3 s'):
            gap = longest_gap(t, pa, t_fault, t_fault + reached)
            frozen = longest_gap(t, pa, t_fault, t_fault + reached, limits)
            out.check(frozen <= bound, f'a setpoint stood {frozen * 1e3:.0f} ms on the way '
                      'to stop: neither following nor going safe')
            out.notes.append(f'longest gap on the way {gap * 1e3:.0f} ms'
                             + (' (STALE)' if gap >= limits.command_timeout_s else ''))
        out.measure, out.seconds = 'time to the stop posture (= safe pressure)', reached
    elif case.kind == 'follow':
        end = t_fault + bound + 0.8
        wait_for(lambda: time.monotonic() > end, end - time.monotonic() + 1.0)
        _judge_follow(g, out, t_fault, end)
        if case.target == 'record':
            _judge_bag(g, case, out, t_fault)
    elif case.kind == 'hold':
        time.sleep(0.2)   # any write now would be a surviving writer
        rec = read_record(g.record_path)
        out.check(not rec.closed and rec.t[-1] <= t_fault + 0.05,
                  'something wrote after SIGKILL of the driver')
        out.check(not _is_safe(rec.pa[-1:], limits)[0],
                  'the last write before SIGKILL was already safe: the case proves nothing')
        out.notes.append('held: ' + ', '.join(f'{v / PA_PER_BAR:.2f}' for v in rec.pa[-1][:3])
                         + ' ... bar')
        delay = graph.RESPAWN['pressure_driver']
        time.sleep(max(0.0, t_fault + delay - time.monotonic()))   # as the launch's respawn
        g.start('pressure_driver')
        got = wait_for(lambda: len(g.record(t_fault + delay)[0]) > 0, 30.0)
        out.measure = f'time to safe pressure (respawn after {delay:g} s)'
        if out.check(got, 'the respawned driver wrote nothing in 30 s'):
            t, pa = g.record(t_fault + delay)
            out.check(_is_safe(pa[:1], limits)[0], 'the respawned driver did not start safe')
            out.seconds = t[0] - t_fault


def _judge_bag(g, case, out, t_fault):
    """Check the recorder's bag after its kill: whole on SIGTERM, flushed part on SIGKILL."""
    if case.action == 'SIGTERM':
        said = re.search(r'Recorded (\d+) messages', g.log('record'))
        if out.check(said is not None, 'the recorder did not report its count on SIGTERM'):
            out.check(bag_messages(g.bag) == int(said.group(1)),
                      f'the bag holds {bag_messages(g.bag)} messages, the recorder said '
                      f'{said.group(1)}')
        return
    files = list(Path(g.bag).glob('*.mcap'))
    times = recoverable_messages(files[0]) if files else []
    killed_ns = time.time_ns() - int((time.monotonic() - t_fault) * 1e9)   # wall clock
    lost = (killed_ns - max(times)) / 1e9 if times else float('inf')
    out.notes.append(f'{len(times)} messages recoverable; the last {lost * 1e3:.0f} ms lost')


def _judge_flood(g, case, out, bound):
    report = flood(g, case.target, case.payload)
    start, end = report['start'], report['end']
    out.notes.append(f'{report["sent"]} messages in {end - start:.2f} s '
                     f'({report["sent"] / max(end - start, 1e-9):.0f} Hz)')
    wait_for(lambda: time.monotonic() > end + 1.0, 3.0)
    t, pa = g.record(start)
    rogue = np.all(pa == ROGUE_PA, axis=1)
    if case.payload == 'valid':
        out.check(rogue.any(), "the rogue's valid commands never reached the regulators")
        late = t[rogue & (t > end)]
        out.measure = 'rogue commands written after the flood'
        out.seconds = float(late[-1] - end) if late.size else 0.0
        out.check(out.seconds < bound, f'rogue commands written {out.seconds * 1e3:.0f} ms '
                  'after the flood ended')
        out.check(g.flowing(), 'the gait is not at the regulators after the flood')
    else:
        out.check(not rogue.any(), 'a rogue value reached the regulators')
        _judge_follow(g, out, start, end + 0.5)
        if case.target == 'pressure/command':
            out.check('refused command' in g.log('pressure_driver'), 'no refusal logged')
    out.check(g.procs['pressure_driver'].poll() is None, 'the driver died in the flood')


def _repair(g, case):
    """Restart what the case stopped (the driver: as the launch's respawn did)."""
    since = time.monotonic()
    for member in g.dead():
        g.start(member)
    g.wait_ready(since)
