"""
Soak pressure_driver: commands at 1 kHz for 60 s through DDS into the mock backend.

Every command carries its sequence number (all channels at
``0.5 bar + (seq + 1) * 0.25 Pa``, exact in float64, 0.25 Pa a step so the slew
limiter never bites); the mock's record then shows whether each command reached
the backend once, in order. Reports lost/reordered commands, the driver's RSS
growth after warm-up (limit 5 MB) and the CPU of the driver and the publisher.

usage: bench_driver_soak.py [--seconds 60] [--rate 1000] [--warmup 5] [--depth 100]
"""

import argparse
import os
from pathlib import Path
import sys
import tempfile
import time

import numpy as np
import psutil
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import Float64MultiArray
from tetrabot_ros.hardware.mock import read_record
from tetrabot_ros.ros.messages import pressure_msg
from tetrabot_ros.tools.domains import domain_for_run, loopback_env
from tetrabot_ros.tools.graph.processes import Children, executable, run_main

SAFE = 0.5e5
STEP = 0.25
RSS_LIMIT = 5 * 2 ** 20


def encode(seq):
    """Return the command that carries ``seq``."""
    return [SAFE + (seq + 1) * STEP] * 12


def decode(rows):
    """Return the sequence numbers of the distinct consecutive records (-1: safe state)."""
    keep = np.ones(len(rows), dtype=bool)
    keep[1:] = (rows[1:] != rows[:-1]).any(axis=1)
    distinct = rows[keep]
    if not (distinct == distinct[:, :1]).all():
        raise AssertionError('channels differ: a write was not a command')
    return ((distinct[:, 0] - SAFE) / STEP - 1).astype(int).tolist()


def driver_command(record, depth):
    """Return the argv of the driver under test."""
    exe = executable('pressure_driver')
    config = Path(__file__).resolve().parents[1] / 'config' / 'driver.yaml'
    return [exe, '--ros-args', '--params-file', str(config),
            '-p', f'mock.record_path:={record}', '-p', 'command_timeout:=2.0',
            '-p', 'diagnostics_rate_hz:=1.0', '-p', f'command_depth:={depth}']


def publish(node, pub, count, rate, driver, samples, warmup):
    """Publish ``count`` commands at ``rate``; sample the driver's RSS once a second."""
    start = time.monotonic()
    next_sample = start
    for seq in range(count):
        due = start + seq / rate
        while (now := time.monotonic()) < due:
            time.sleep(min(due - now, 0.0005))
        pub.publish(pressure_msg(encode(seq)))
        if now >= next_sample:
            samples.append((now - start, driver.memory_info().rss))
            next_sample += 1.0
            rclpy.spin_once(node, timeout_sec=0)
    return time.monotonic() - start, [rss for t, rss in samples if t >= warmup]


def main(argv=None):
    """Run the soak and print its figures; exit 1 if a criterion fails."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--seconds', type=float, default=60.0)
    parser.add_argument('--rate', type=float, default=1000.0)
    parser.add_argument('--warmup', type=float, default=5.0)
    parser.add_argument('--depth', type=int, default=100,
                        help='command queue depth of both ends (default 100: 0.1 s at 1 kHz, '
                             'as depth 10 is at the gait generator 100 Hz)')
    args = parser.parse_args(argv)
    count = int(args.seconds * args.rate)
    tmp = Path(tempfile.mkdtemp(prefix='soak-'))
    record = tmp / 'record.csv'
    with domain_for_run() as domain, Children(timeout=20) as children:
        os.environ.update(loopback_env(domain))
        proc = children.start('pressure_driver', driver_command(record, args.depth),
                              log=tmp / 'driver.log')
        driver = psutil.Process(proc.pid)
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)   # signals: Children's
        node = rclpy.create_node('soak_publisher')
        pub = node.create_publisher(Float64MultiArray, 'pressure/command',
                                    QoSProfile(depth=args.depth,
                                               reliability=ReliabilityPolicy.RELIABLE))
        try:
            deadline = time.monotonic() + 30
            while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.05)
            if pub.get_subscription_count() == 0:
                raise SystemExit(f'driver did not subscribe; log in {tmp}')
            time.sleep(0.5)
            me = psutil.Process()
            cpu0 = (driver.cpu_times(), me.cpu_times(), time.monotonic())
            samples = []
            wall, rss = publish(node, pub, count, args.rate, driver, samples, args.warmup)
            cpu1 = (driver.cpu_times(), me.cpu_times(), time.monotonic())
            time.sleep(1.0)  # let the last commands land
        finally:
            children.stop()
            node.destroy_node()
            rclpy.shutdown()
    code = proc.returncode
    seqs = [s for s in decode(read_record(record).pa) if s >= 0]
    lost = count - len(set(seqs))
    reordered = sum(1 for a, b in zip(seqs, seqs[1:]) if b <= a)
    elapsed = cpu1[2] - cpu0[2]

    def cpu_percent(i):
        used = [t.user + t.system for t in (cpu0[i], cpu1[i])]
        return 100.0 * (used[1] - used[0]) / elapsed

    growth = float(np.median(rss[-3:]) - np.median(rss[:3])) if len(rss) >= 6 else 0.0
    failures = [what for what, bad in (
        ('commands lost', lost), ('commands reordered', reordered),
        ('RSS growth >= 5 MB', growth >= RSS_LIMIT), ('driver exit code', code)) if bad]
    print(f'soak: {count} commands at {args.rate:g} Hz in {wall:.1f} s '
          f'({count / wall:.0f}/s achieved), reliable, depth {args.depth}')
    print(f'  reached the backend: {len(set(seqs))}, lost: {lost}, reordered: {reordered}')
    print(f'  driver RSS: {rss[0] / 2**20:.1f} MB after warm-up, growth {growth / 2**20:+.2f} MB '
          f'(limit 5 MB), peak {max(rss) / 2**20:.1f} MB')
    print(f'  CPU: pressure_driver {cpu_percent(0):.0f} %, publisher {cpu_percent(1):.0f} % '
          f'of one core')
    print(f'  load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; driver exit '
          f'code {code}; record and log in {tmp}')
    print('PASS' if not failures else f'FAIL: {", ".join(failures)}')
    return 1 if failures else 0


if __name__ == '__main__':
    sys.exit(run_main(main))
