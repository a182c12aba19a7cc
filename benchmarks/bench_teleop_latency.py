"""
Teleop latency and gait timer jitter over DDS, with the CPU of each node.

Starts joystick_mapper and gait_generator as processes (console scripts, config/tetrabot.yaml
and config/teleop.yaml) in a namespace of their own; this process is the third one.

1. Latency: Joy at ``--rate`` Hz (100) for ``--seconds`` (60), the stick moving so every
   message is a new command; for each Joy, the time from its publication to the arrival
   here of the pressure/command of the first gait step that used it (paired through
   gait/state's command_stamp and the DDS source timestamps), after a 2 s warm-up.
   Goal (issue 14): p99 under 2 ms, max under 5 ms.
2. Jitter: a steady stick for ``--seconds``; the gait step times (limb_states stamps,
   the generator's clock at each timer callback) against the 100 Hz period, and the
   arrival intervals here. Goal: p99 under 0.5 ms.
3. Busy: phase 2 again with every core kept busy by a spinning process of its own
   (normal priority, as a compile or a test run beside the robot). Goal: p99 under 1 ms.
CPU: each node under 5 % of one core in the latency phase (Joy at 100 Hz).
Baseline, measured in the same run: benchmarks/rclpy_floor.py's two nodes, which take and
publish the same messages at the same rates and do none of the work (rclpy's floor); its
CPU and Joy-to-pressure latency beside the nodes', and the ratios.

usage: bench_teleop_latency.py [--seconds 60] [--rate 100] [--rt] [--executor events|single]
       [--check] [--json out.json]
(--rt runs both nodes with SCHED_FIFO priority 10 through chrt, as a deployment may;
--executor gives both nodes that ``executor`` parameter; --check is a 5 s run of each
phase that exits 1 when a goal is missed, as ./run bench --check runs it.)
"""

import argparse
import bisect
import json
import math
import os
from pathlib import Path
import struct
import sys
import tempfile
import time

import numpy as np
import psutil
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import Float64MultiArray
from tetrabot_ros.tools.domains import domain_for_run, loopback_env
from tetrabot_ros.tools.graph.processes import Children, executable, run_main

CONFIG = Path(__file__).resolve().parents[1] / 'config'
FLOOR = Path(__file__).resolve().parent / 'rclpy_floor.py'   # the nodes' baseline
NODES = ('gait_generator', 'joystick_mapper')   # the two measured
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
ENABLE = 4          # config/teleop.yaml: enable_button
BUSY = 'while True: pass'   # one core's worth of load
#: (figure, statistic): the goal it must stay under (issue 14).
GOALS = {('latency_ms', 'p99'): 2.0, ('latency_ms', 'max'): 5.0,
         ('timer_jitter_ms', 'p99'): 0.5, ('busy_timer_jitter_ms', 'p99'): 1.0}
CPU_GOAL = 5.0      # % of one core, each node, latency phase
JITTER_GOAL_TEXT = {'': 'p99 < 0.5 ms', 'busy_': 'p99 < 1 ms'}


class Recorder:
    """
    Subscriptions of the bench: arrival and source times from the DDS message info.

    pressure/command and limb_states are taken serialized (raw): the bench needs only
    their times and the header stamp, so it converts nothing and competes less with the
    nodes it measures.
    """

    def __init__(self, node, ns):
        self.pressure = []          # (source ns, received ns)
        self.state = []             # (source ns, command stamp ns)
        self.step_stamps = []       # limb_states stamps [s]
        self.limb_arrivals = []     # received ns
        node.create_subscription(Float64MultiArray, f'{ns}/pressure/command', self._on_pressure,
                                 RELIABLE, raw=True)
        node.create_subscription(JointState, f'{ns}/gait/state', self._on_state, RELIABLE)
        node.create_subscription(JointState, f'{ns}/limb_states', self._on_limbs, RELIABLE,
                                 raw=True)

    def _on_pressure(self, data, info):
        self.pressure.append((info['source_timestamp'], info['received_timestamp']))

    def _on_state(self, msg, info):
        stamp = dict(zip(msg.name, msg.position)).get('command_stamp', 0.0)
        self.state.append((info['source_timestamp'], int(round(stamp * 1e9))))

    def _on_limbs(self, data, info):
        # CDR: 4 bytes of encapsulation (byte 1: little-endian flag), then header.stamp
        sec, nanosec = struct.unpack_from('<iI' if data[1] & 1 else '>iI', data, 4)
        self.step_stamps.append(sec + nanosec * 1e-9)
        self.limb_arrivals.append(info['received_timestamp'])


def run_joy(executor, node, pub, seconds, rate, moving):
    """Publish Joy at ``rate`` for ``seconds``; return the publication stamps [ns]."""
    stamps = []
    start = time.monotonic()
    n = int(seconds * rate)
    for i in range(n):
        due = start + i / rate
        while True:
            left = due - time.monotonic()
            if left <= 0:
                break
            executor.spin_once(timeout_sec=min(left, 0.002))
        # forward all the time; the y axis sweeps so that every message changes rho
        y = 0.6 + 0.3 * math.sin(2.0 * math.pi * i / 97.0) if moving else 0.8
        msg = Joy(axes=[0.0, y, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                  buttons=[1 if b == ENABLE else 0 for b in range(11)])
        now = node.get_clock().now()
        msg.header.stamp = now.to_msg()
        pub.publish(msg)
        stamps.append(now.nanoseconds)
    return stamps


def spin_for(executor, seconds):
    """Spin ``executor`` for ``seconds``."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.01)


def latencies(joy_stamps, rec):
    """
    Return the Joy-to-pressure latency [ms] of every Joy, and how many were superseded.

    A Joy's pressures are those of the first gait step whose command is that Joy's or a
    newer one (a Joy superseded before any step ran is answered by its successor's).
    gait/state carries the command stamp as float seconds (about 0.2 us resolution).
    """
    pressure_src = [s for s, _ in rec.pressure]
    # (source time of the step's gait/state, of the previous one, command stamp)
    steps = [(src, prev, command) for (prev, _), (src, command) in zip(rec.state, rec.state[1:])
             if command > 0]
    out, superseded = [], 0
    k = 0
    for stamp in joy_stamps:
        while k < len(steps) and steps[k][2] < stamp - 5_000:
            k += 1
        if k == len(steps):
            break
        src, prev, command = steps[k]
        superseded += abs(command - stamp) >= 5_000
        # the pressure message of that step: published after the previous step's state
        # and before this step's
        i = bisect.bisect_right(pressure_src, src) - 1
        if i >= 0 and pressure_src[i] > prev:
            out.append((rec.pressure[i][1] - stamp) * 1e-6)
    return np.array(out), superseded


def cpu_seconds(procs):
    """Return user + system CPU seconds of each process by name."""
    return {name: sum(p.cpu_times()[:2]) for name, p in procs.items()}


def cpu_percent(before, after, wall):
    """Return the CPU use [% of one core] of each process over ``wall`` seconds."""
    return {name: 100.0 * (after[name] - before[name]) / wall for name in before}


def stats(values):
    """Return median, p99 and max of ``values``."""
    return {'median': float(np.median(values)), 'p99': float(np.percentile(values, 99)),
            'max': float(np.max(values)), 'n': int(len(values))}


def measure(args, ns, params, tmp, children):
    """Start the two nodes as ``children``, run both phases and return the figures."""
    procs = {}
    for name in NODES:
        prefix = ['chrt', '--fifo', '10'] if args.rt else []
        extra = ['-p', f'executor:={args.executor}'] if args.executor else []
        procs[name] = children.start(name, [*prefix, executable(name), '--ros-args', '-r',
                                            f'__ns:={ns}', *params, *extra],
                                     log=tmp / f'{name}.log')
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)   # signals: Children's
    node = rclpy.create_node('bench_teleop')
    pub = node.create_publisher(Joy, f'{ns}/joy', 10)
    rec = Recorder(node, ns)
    # one executor for the run (rclpy.spin_once would add and remove the node each call);
    # single-threaded: rclpy's EventsExecutor fails on a raw subscription with message info
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    ps = {name: psutil.Process(p.pid) for name, p in procs.items()}
    ps['bench (3rd process)'] = psutil.Process()
    figures = {}
    try:
        deadline = time.monotonic() + 30
        while (pub.get_subscription_count() == 0 or not rec.state) and \
                time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        if not rec.state:
            raise SystemExit(f'the nodes did not come up; logs in {tmp}')
        run_joy(executor, node, pub, 2.0, args.rate, True)       # warm-up, not measured
        spin_for(executor, 1.0)
        for phase, moving in (('latency', True), ('jitter', False), ('busy', False)):
            busy = [f'busy{k}' for k in range(os.cpu_count() or 1)] if phase == 'busy' else []
            for name in busy:
                children.start(name, [sys.executable, '-c', BUSY])
            mark_s = len(rec.step_stamps)
            before, t0 = cpu_seconds(ps), time.monotonic()
            stamps = run_joy(executor, node, pub, args.seconds,
                             args.rate if moving else 20.0, moving)
            wall = time.monotonic() - t0
            after = cpu_seconds(ps)
            if busy:
                children.stop(*busy)
            spin_for(executor, 0.5)
            cpu = cpu_percent(before, after, wall)
            if moving:
                lat, superseded = latencies(stamps, rec)
                figures['latency_ms'] = stats(lat)
                figures['latency_ms']['joy_sent'] = len(stamps)
                figures['latency_ms']['superseded'] = superseded
                figures['cpu_percent_latency_phase'] = cpu
            else:
                key = 'busy_' if busy else ''
                steps = np.diff(np.array(rec.step_stamps[mark_s + 100:]))   # past the change
                period = 1.0 / 100.0
                figures[f'{key}timer_jitter_ms'] = stats(np.abs(steps - period) * 1e3)
                arrivals = np.diff(np.array(rec.limb_arrivals[mark_s + 100:])) * 1e-9
                figures[f'{key}arrival_jitter_ms'] = stats(np.abs(arrivals - period) * 1e3)
                figures[f'{key}steps_per_s'] = float(len(steps) / (steps.sum() or 1.0))
                figures[f'cpu_percent_{phase}_phase'] = cpu
        figures['cpu_percent_floor'], figures['floor_latency_ms'] = measure_floor(
            args, ns, tmp, children, node, executor)
    finally:
        children.stop()
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown()
    return figures


def measure_floor(args, ns, tmp, children, node, executor):
    """
    Return (CPU [% of one core], latency figures) of rclpy_floor.py's two nodes.

    They get the latency phase's traffic (the same Joy, subscribed outputs) and do none
    of the work: the baseline of the nodes' CPU and latency.
    """
    floor_ns = f'{ns}_floor'
    procs = {name: children.start(f'floor_{name}', [
        sys.executable, str(FLOOR), role, '--ros-args', '-r', f'__ns:={floor_ns}'],
        log=tmp / f'floor_{role}.log') for name, role in zip(NODES, ('generator', 'mapper'))}
    pub = node.create_publisher(Joy, f'{floor_ns}/joy', 10)
    rec = Recorder(node, floor_ns)
    deadline = time.monotonic() + 30
    while (pub.get_subscription_count() == 0 or not rec.pressure) and \
            time.monotonic() < deadline:
        run_joy(executor, node, pub, 0.1, args.rate, True)
    if not rec.pressure:
        raise SystemExit(f'the floor nodes did not come up; logs in {tmp}')
    run_joy(executor, node, pub, 2.0, args.rate, True)
    ps = {name: psutil.Process(p.pid) for name, p in procs.items()}
    before, t0 = cpu_seconds(ps), time.monotonic()
    stamps = run_joy(executor, node, pub, args.seconds, args.rate, True)
    cpu = cpu_percent(before, cpu_seconds(ps), time.monotonic() - t0)
    spin_for(executor, 0.5)
    return cpu, stats(latencies(stamps, rec)[0])


def main(argv=None):
    """Run both phases, print the figures, return 1 if a goal is missed."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--seconds', type=float, default=60.0, help='per phase (default 60)')
    parser.add_argument('--rate', type=float, default=100.0, help='Joy rate in phase 1 [Hz]')
    parser.add_argument('--rt', action='store_true',
                        help='run the nodes under chrt --fifo 10 (needs the privilege)')
    parser.add_argument('--executor', choices=('events', 'single'),
                        help="both nodes' executor parameter (default: theirs, events)")
    parser.add_argument('--check', action='store_true',
                        help='5 s per phase; exit 1 when a goal is missed (./run bench --check)')
    parser.add_argument('--json', type=Path, help='also write the figures here')
    args = parser.parse_args(argv)
    if args.check:
        args.seconds = 5.0
    ns = f'/bench{os.getpid()}'
    tmp = Path(tempfile.mkdtemp(prefix='bench-teleop-'))
    params = ['--params-file', str(CONFIG / 'tetrabot.yaml'),
              '--params-file', str(CONFIG / 'teleop.yaml')]
    load = os.getloadavg()
    with domain_for_run() as domain, Children() as children:
        os.environ.update(loopback_env(domain))
        figures = measure(args, ns, params, tmp, children)
    lat = figures['latency_ms']
    print(f'load average before/after: {load[0]:.2f} / {os.getloadavg()[0]:.2f} on '
          f'{os.cpu_count()} cores; nodes {"SCHED_FIFO 10" if args.rt else "normal priority"}, '
          f'executor {args.executor or "default"}')
    print(f'Joy -> pressure/command at a 3rd process, Joy at {args.rate:g} Hz for '
          f'{args.seconds:g} s: {lat["n"]} of {lat["joy_sent"]} measured '
          f'({lat["superseded"]} answered by a newer Joy); median '
          f'{lat["median"]:.2f} ms, p99 {lat["p99"]:.2f} ms, max {lat["max"]:.2f} ms '
          f'(goal p99 < 2 ms, max < 5 ms)')
    for key, what in (('', 'no added load'), ('busy_', f'{os.cpu_count()} cores busy')):
        jit, arr = figures[f'{key}timer_jitter_ms'], figures[f'{key}arrival_jitter_ms']
        print(f'gait timer at 100 Hz over {args.seconds:g} s, {what}: |interval - 10 ms| '
              f'median {jit["median"]:.3f} ms, p99 {jit["p99"]:.3f} ms, max '
              f'{jit["max"]:.3f} ms (goal {JITTER_GOAL_TEXT[key]}); '
              f'{figures[f"{key}steps_per_s"]:.2f} '
              f'steps/s; arrival intervals at the 3rd process: median '
              f'{arr["median"]:.3f} ms, p99 {arr["p99"]:.3f} ms')
    for phase in ('latency', 'jitter', 'busy'):
        cpu = figures[f'cpu_percent_{phase}_phase']
        print(f'CPU, {phase} phase (% of one core): ' +
              ', '.join(f'{name} {value:.1f}' for name, value in cpu.items()))
    floor, cpu = figures['cpu_percent_floor'], figures['cpu_percent_latency_phase']
    print("rclpy floor (benchmarks/rclpy_floor.py: the latency phase's traffic, no work): "
          'CPU ' + ', '.join(f'{name} {floor[name]:.1f} % (node {cpu[name] / floor[name]:.2f}x)'
                             for name in NODES) +
          '; Joy -> pressure/command median {median:.2f} ms, p99 {p99:.2f} ms, max {max:.2f} '
          'ms'.format(**figures['floor_latency_ms']) +
          f' (node median {lat["median"] / figures["floor_latency_ms"]["median"]:.2f}x)')
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2))
    missed = [f'{key} {stat} {figures[key][stat]:.3f} >= {goal:g}'
              for (key, stat), goal in GOALS.items() if not figures[key][stat] < goal]
    missed += [f'CPU of {name} {value:.1f} % >= {CPU_GOAL:g} %'
               for name, value in figures['cpu_percent_latency_phase'].items()
               if name in NODES and not value < CPU_GOAL]
    if missed:
        print('missed: ' + ', '.join(missed))
    return 1 if missed else 0


if __name__ == '__main__':
    sys.exit(run_main(main))
