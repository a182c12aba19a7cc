"""
Operator console in a real headless Chromium: input latency, camera stream, console CPU.

Starts joystick_mapper, gait_generator and operator_console as processes (console
scripts, config/tetrabot.yaml, teleop.yaml and console.yaml) on a ROS domain of their
own; this process is the probe and the camera; Debian's chromium and chromium-driver
show the page through Selenium. Clocks: the browser's ``performance.timeOrigin +
performance.now()`` and the DDS receive times here are both this machine's
CLOCK_REALTIME; their offset, bounded by a round trip, is printed.

1. Input: ``--trials`` times, the pointer presses the joystick (deadman, stick centred,
   mode stop), then one pointer move drags it forward (CDP Input.dispatchMouseEvent);
   the time from that pointermove event in the page to the arrival here of the first
   pressure/command of a gait step whose gait/state reports forward. Baseline in the
   same run: the same stop-to-forward change as a Joy published here. Goal: p99 < 50 ms.
2. Camera: 640x240 bgr8 images published here at ``--fps`` (30) for ``--seconds`` (15)
   on the console's camera topic; frames painted per second in the page and the
   publish-to-paint latency (the page's ``tetrabotConsole.stats``: image stamp to the
   animation frame after drawing). Goal: >= 30 fps, p99 < 100 ms.
3. CPU of the console process (user + system, % of one core) during part 2, one viewer.

usage: bench_console.py [--trials 40] [--seconds 15] [--fps 30] [--json out.json]
"""

import argparse
import bisect
import json
import os
from pathlib import Path
import re
import shutil
import sys
import tempfile
import threading
import time

import cv2
import numpy as np
import psutil
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import Image, JointState, Joy
from std_msgs.msg import Float64MultiArray
from tetrabot_ros.interfaces import MODES
from tetrabot_ros.tools.domains import domain_for_run, loopback_env
from tetrabot_ros.tools.graph.processes import Children, executable, run_main, wait_for
from tetrabot_ros.vision import synthetic
from tetrabot_ros.vision.frames import image_fields, side_by_side

CONFIG = Path(__file__).resolve().parents[1] / 'config'
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
ENABLE = 4          # config/teleop.yaml: enable_button
TOKEN = 'bench-console'
FORWARD = [m.value for m in MODES].index('forward')


class Probe:
    """Arrivals of pressure/command and gait/state, with DDS source and receive times [ns]."""

    def __init__(self, node):
        self.pressure = []          # (source ns, received ns)
        self.state = []             # (source ns, mode)
        node.create_subscription(Float64MultiArray, 'pressure/command', self._on_pressure,
                                 RELIABLE)
        node.create_subscription(JointState, 'gait/state', self._on_state, RELIABLE)

    def _on_pressure(self, msg, info):
        self.pressure.append((info['source_timestamp'], info['received_timestamp']))

    def _on_state(self, msg, info):
        mode = int(dict(zip(msg.name, msg.position)).get('mode', -1))
        self.state.append((info['source_timestamp'], mode))

    def mode_is(self, mode):
        """Return whether the newest gait/state reports ``mode``."""
        return bool(self.state) and self.state[-1][1] == mode

    def forward_pressure(self, after_ns):
        """
        Return the receive time [ns] of the first pressure/command reporting forward.

        That is the pressure/command of the first gait step after ``after_ns`` whose
        gait/state reports forward: the step publishes its pressures, then its state.
        """
        states = list(self.state)
        pressure = list(self.pressure)
        sources = [s for s, _ in pressure]
        for src, mode in states:
            if src > after_ns and mode == FORWARD:
                i = bisect.bisect_right(sources, src) - 1
                return pressure[i][1] if i >= 0 and sources[i] > after_ns else None
        return None


def open_browser():
    """Return a headless Chromium session (Debian's chromium and chromium-driver)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    chromium = shutil.which('chromium') or shutil.which('chromium-browser')
    driver = shutil.which('chromedriver')
    if not (chromium and driver):
        raise SystemExit("needs Debian's chromium and chromium-driver (apt-get install "
                         'chromium chromium-driver) and selenium (pip)')
    options = webdriver.ChromeOptions()
    options.binary_location = chromium
    for arg in ('--headless=new', '--no-sandbox', '--disable-gpu', '--window-size=1280,900',
                '--disable-dev-shm-usage'):
        options.add_argument(arg)
    return webdriver.Chrome(service=Service(driver), options=options)


def clock_offset_ms(page, rounds=20):
    """Return (offset, bound) [ms] of the page's clock against time.time(): best round trip."""
    best = None
    for _ in range(rounds):
        t0 = time.time()
        browser = page.execute_script('return performance.timeOrigin + performance.now()')
        t1 = time.time()
        trip = (t1 - t0) * 1e3
        if best is None or trip < best[1]:
            best = (browser - (t0 + t1) * 500.0, trip / 2)
    return best


def mouse(page, kind, x, y):
    """Dispatch one CDP mouse event (``kind``: mousePressed, mouseMoved, mouseReleased)."""
    page.execute_cdp_cmd('Input.dispatchMouseEvent', {
        'type': kind, 'x': x, 'y': y, 'button': 'left',
        'buttons': 0 if kind == 'mouseReleased' else 1, 'clickCount': 1})


def wait_mode(probe, mode, timeout=5.0):
    """Wait until gait/state reports ``mode``; raise SystemExit if it does not."""
    if not wait_for(lambda: probe.mode_is(mode), timeout, poll=0.002):
        raise SystemExit(f'gait/state did not report {MODES[mode].value} in {timeout:g} s')


def pointer_trials(page, probe, trials):
    """
    Return the latencies [ms] of ``trials`` stop-to-forward drags.

    Two arrays: pointermove event to pressure/command here, and to the page's
    WebSocket send of the stick that carries it.
    """
    page.execute_script("""
        window.benchMoves = [];
        window.benchSends = [];
        const send = WebSocket.prototype.send;
        WebSocket.prototype.send = function (data) {
            benchSends.push(performance.timeOrigin + performance.now());
            return send.call(this, data);
        };
        document.getElementById('joystick').addEventListener('pointermove',
            (e) => benchMoves.push(performance.timeOrigin + e.timeStamp), {capture: true});""")
    box = page.execute_script(
        'const pad = document.getElementById("joystick");'
        'pad.scrollIntoView({block: "center"});'
        'const b = pad.getBoundingClientRect();'
        'return [b.left + b.width / 2, b.top + b.height / 2, b.width / 2];')
    cx, cy, r = box
    stop = [m.value for m in MODES].index('stop')
    out, page_ms = [], []
    for trial in range(trials):
        mouse(page, 'mousePressed', cx, cy)
        time.sleep(0.15 + 0.05 * (trial % 5) / 5)   # spread over the 20 Hz send phase
        mouse(page, 'mouseMoved', cx, cy - 0.8 * r)
        wait_mode(probe, FORWARD)
        moved_ms, sent_ms = page.execute_script(
            'const t = benchMoves[benchMoves.length - 1];'
            'return [t, benchSends.find((s) => s >= t)];')
        mouse(page, 'mouseReleased', cx, cy - 0.8 * r)
        wait_mode(probe, stop)
        arrived = probe.forward_pressure(int(moved_ms * 1e6))
        if arrived is not None:
            out.append(arrived * 1e-6 - moved_ms)
            page_ms.append(sent_ms - moved_ms)
    return np.array(out), np.array(page_ms)


def joy_trials(node, probe, trials):
    """Return Joy-to-pressure latencies [ms] of ``trials`` stop-to-forward Joy changes."""
    pub = node.create_publisher(Joy, 'joy', 10)
    buttons = [1 if b == ENABLE else 0 for b in range(8)]
    stop = [m.value for m in MODES].index('stop')
    out = []
    for trial in range(trials):
        pub.publish(Joy(axes=[0.0] * 8, buttons=buttons))
        time.sleep(0.15 + 0.05 * (trial % 5) / 5)
        sent = time.time_ns()
        pub.publish(Joy(axes=[0.0, 0.8] + [0.0] * 6, buttons=buttons))
        wait_mode(probe, FORWARD)
        pub.publish(Joy(axes=[0.0] * 8, buttons=[0] * 8))
        wait_mode(probe, stop)
        arrived = probe.forward_pressure(sent)
        if arrived is not None:
            out.append((arrived - sent) * 1e-6)
    node.destroy_publisher(pub)
    return np.array(out)


def camera_frames(count=30):
    """Return ``count`` distinct 640x240 bgr8 side-by-side frames of the rendered scene."""
    left, right = synthetic.hotpet_pair()
    planes = synthetic.box_scene()
    frame = side_by_side(*(synthetic.render(c, planes) for c in (left, right)))
    frame = cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR)
    return [np.roll(frame, 4 * i, axis=1) for i in range(count)]


def stream_camera(node, fps, seconds, stop):
    """Publish 640x240 bgr8 images on the camera topic at ``fps``; return how many."""
    pub = node.create_publisher(Image, 'stereo/left/image_raw', qos_profile_sensor_data)
    frames = [image_fields(f, 'bgr8') for f in camera_frames()]
    start = time.monotonic()
    n = 0
    while not stop.is_set() and n < seconds * fps:
        delay = start + n / fps - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        msg = Image(**frames[n % len(frames)])
        msg.header.stamp = node.get_clock().now().to_msg()
        msg.header.frame_id = 'bench'
        pub.publish(msg)
        n += 1
    return n


def camera_run(node, page, console, fps, seconds):
    """Stream the camera; return painted fps, latencies [ms], published, CPU % of the console."""
    stop = threading.Event()
    result = {}
    thread = threading.Thread(target=lambda: result.update(n=stream_camera(
        node, fps, seconds + 2.0, stop)), daemon=True)
    thread.start()
    try:
        time.sleep(2.0)                                   # warm-up, not measured
        page.execute_script('tetrabotConsole.stats.latencyMs.length = 0')
        frames0 = page.execute_script('return tetrabotConsole.stats.frames.camera')
        cpu0, t0 = sum(console.cpu_times()[:2]), time.monotonic()
        time.sleep(seconds)
        frames1 = page.execute_script('return tetrabotConsole.stats.frames.camera')
        cpu1, wall = sum(console.cpu_times()[:2]), time.monotonic() - t0
        latency = np.array(page.execute_script('return tetrabotConsole.stats.latencyMs'))
    finally:
        stop.set()
        thread.join()
    return (frames1 - frames0) / wall, latency, result.get('n', 0), 100.0 * (cpu1 - cpu0) / wall


def stats(values):
    """Return median, p99 and max of ``values``."""
    return {'median': float(np.median(values)), 'p99': float(np.percentile(values, 99)),
            'max': float(np.max(values)), 'n': int(len(values))}


def measure(args, tmp, children):
    """Start the nodes as ``children`` and the browser, run the three parts, return figures."""
    teleop = ['--params-file', str(CONFIG / 'tetrabot.yaml'),
              '--params-file', str(CONFIG / 'teleop.yaml')]
    for name in ('joystick_mapper', 'gait_generator'):
        children.start(name, [executable(name), '--ros-args', *teleop], log=tmp / f'{name}.log')
    log = tmp / 'operator_console.log'
    console = children.start('operator_console', [
        executable('operator_console'), '--ros-args',
        '--params-file', str(CONFIG / 'tetrabot.yaml'),
        '--params-file', str(CONFIG / 'console.yaml'),
        '-p', 'port:=0', '-p', f'token:={TOKEN}'], log=log)
    found = {}

    def printed():
        m = re.search(r'operator console at (http://\S+)', log.read_text(errors='replace'))
        if m:
            found['url'] = m.group(1)
        return bool(m)

    if not wait_for(printed, 30):
        raise SystemExit(f'operator_console did not start; logs in {tmp}')
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)   # signals: Children's
    node = rclpy.create_node('bench_console')
    probe = Probe(node)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    page = None
    figures = {}
    try:
        if not wait_for(lambda: probe.state, 30):
            raise SystemExit(f'the gait generator does not run; logs in {tmp}')
        page = open_browser()
        page.get(found['url'])
        ready = 'return (tetrabotConsole.ui.state || {}).joy_ready && tetrabotConsole.ui.driving'
        if not wait_for(lambda: page.execute_script(ready), 30, poll=0.1):
            raise SystemExit(f'the page does not drive; logs in {tmp}')
        figures['clock_offset_ms'] = clock_offset_ms(page)
        total, in_page = pointer_trials(page, probe, args.trials)
        figures['pointer_ms'], figures['pointer_to_send_ms'] = stats(total), stats(in_page)
        figures['joy_ms'] = stats(joy_trials(node, probe, args.trials))
        fps, latency, published, cpu = camera_run(node, page, psutil.Process(console.pid),
                                                  args.fps, args.seconds)
        figures['camera'] = {'fps': fps, 'published': published,
                             'latency_ms': stats(latency), 'console_cpu_percent': cpu}
    finally:
        if page is not None:
            page.quit()
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown()
        children.stop()
    return figures


def main(argv=None):
    """Run the three parts, print the figures, return 1 if a goal is missed."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--trials', type=int, default=40, help='drags (and Joy changes)')
    parser.add_argument('--seconds', type=float, default=15.0, help='camera part [s]')
    parser.add_argument('--fps', type=float, default=30.0, help='camera rate [Hz]')
    parser.add_argument('--json', type=Path, help='also write the figures here')
    args = parser.parse_args(argv)
    tmp = Path(tempfile.mkdtemp(prefix='bench-console-'))
    load = os.getloadavg()
    with domain_for_run() as domain, Children() as children:
        os.environ.update(loopback_env(domain))
        figures = measure(args, tmp, children)
    offset, bound = figures['clock_offset_ms']
    ptr, joy, cam = figures['pointer_ms'], figures['joy_ms'], figures['camera']
    lat = cam['latency_ms']
    print(f'load average before/after: {load[0]:.2f} / {os.getloadavg()[0]:.2f} on '
          f'{os.cpu_count()} cores; page clock - time.time() = {offset:+.2f} ms '
          f'(+-{bound:.2f} ms)')
    print(f'pointer move -> pressure/command reporting forward, {ptr["n"]} of {args.trials} '
          f'drags: median {ptr["median"]:.1f} ms, p99 {ptr["p99"]:.1f} ms, max '
          f'{ptr["max"]:.1f} ms (goal p99 < 50 ms)')
    send = figures['pointer_to_send_ms']
    print(f'  of which pointermove -> the page sends the stick: median {send["median"]:.1f} ms, '
          f'p99 {send["p99"]:.1f} ms')
    print(f'baseline, the same change as a Joy published here: median {joy["median"]:.1f} ms, '
          f'p99 {joy["p99"]:.1f} ms; the page adds {ptr["median"] - joy["median"]:.1f} ms '
          f'at the median ({ptr["median"] / joy["median"]:.1f}x)')
    print(f'camera 640x240 bgr8 at {args.fps:g} Hz for {args.seconds:g} s: {cam["fps"]:.1f} fps '
          f'painted ({cam["fps"] / args.fps:.2f} of those published); publish -> paint median '
          f'{lat["median"]:.1f} ms, p99 {lat["p99"]:.1f} ms, max {lat["max"]:.1f} ms '
          f'(goal >= 30 fps, p99 < 100 ms)')
    print(f'operator_console CPU with one viewer: {cam["console_cpu_percent"]:.1f} % of one core')
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2))
    return 0 if ptr['p99'] < 50.0 and cam['fps'] >= 0.99 * 30.0 and lat['p99'] < 100.0 else 1


if __name__ == '__main__':
    sys.exit(run_main(main))
