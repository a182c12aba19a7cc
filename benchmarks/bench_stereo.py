"""
Stereo speed: stereo_depth's core on 640x240 side-by-side frames, then end to end over DDS.

Run: ``python benchmarks/bench_stereo.py [--frames N] [--seconds S] [--no-dds] [--check]``
(``--check``: 100 frames a round, 5 s over DDS; exit 1 when a goal is missed).

1. Core, one core (cv2.setNumThreads(1)): frames per second of StereoDepth from a
   side-by-side bgr8 frame to packed disparity, depth and preview message data
   (split, mono8, rectification, StereoBM with block size 21 and 64 disparities,
   depth, preview, obstacle range), and the ratio to bare OpenCV StereoBM on the
   same rectified pair in the same run. Goals: 240 fps or more (issue 5), ratio 0.9
   or more (issue 14). Also measured, not goals: the outputs the launch graph
   consumes (preview and obstacle range: the operator console), the obstacle range
   alone, and the grey conversion and rectification alone (what no StereoDepth can
   skip: the ratio's ceiling).
2. DDS: stereo_camera replays a rendered video at 60 fps into stereo_depth (two
   processes, own ROS domain, loopback); a probe counts camera frames whose depth
   never arrives and the latency from the camera stamp to the depth's arrival at
   the probe. Goals: no frame dropped, p99 under 10 ms.
"""

import argparse
import os
from pathlib import Path
import sys
import tempfile
import time

import cv2
import numpy as np

from tetrabot_ros.tools.domains import domain_for_run, loopback_env
from tetrabot_ros.tools.graph.processes import Children, executable, run_main
from tetrabot_ros.vision import synthetic
from tetrabot_ros.vision.calibration import rectify_pair
from tetrabot_ros.vision.camera_info import write_calibration
from tetrabot_ros.vision.depth import make_matcher, MatcherParams, OUTPUTS, StereoDepth
from tetrabot_ros.vision.frames import image_fields, side_by_side
from tetrabot_ros.vision.stereo_model import StereoModel


def rig():
    """Return (calibration pair, bgr8 side-by-side frame) of the rendered box scene."""
    left, right = synthetic.hotpet_pair()
    calibration = rectify_pair(left.k, left.d, right.k, right.d, left.size, right.rotation,
                               right.translation, 'bench')
    planes = synthetic.box_scene()
    frame = side_by_side(*(synthetic.render(c, planes) for c in (left, right)))
    return calibration, cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR)


def per_frame(fn, frames):
    """Return the mean wall time of one of ``frames`` calls of ``fn``."""
    t0 = time.perf_counter()
    for _ in range(frames):
        fn()
    return (time.perf_counter() - t0) / frames


GOAL_FPS, GOAL_RATIO = 240.0, 0.9


def bench_core(calibration, frame, frames, rounds=7):
    """Print the core's frames per second and its ratio to bare StereoBM; return missed goals."""
    cv2.setNumThreads(1)
    core = StereoDepth(StereoModel(*calibration), MatcherParams())
    bare = make_matcher(MatcherParams())
    gray = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
    rect_left, rect_right = core.model.rectify(gray[:, :320], gray[:, 320:])

    def packed(outputs):
        def run():
            result = core.process_frame(frame, 'bgr8', outputs=outputs)
            for image, encoding in ((result.disparity, '32FC1'), (result.depth, '32FC1'),
                                    (result.preview, 'mono8')):
                if image is not None:
                    image_fields(image, encoding)
        return run

    def rectify():
        grey = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
        core.model.rectify(grey[:, :320], grey[:, 320:])

    runs = {'core': packed(OUTPUTS), 'bm': lambda: bare.compute(rect_left, rect_right),
            'console': packed({'preview', 'range'}), 'range': packed({'range'}),
            'rectify': rectify}
    times = {name: [] for name in runs}
    for _ in range(rounds):  # interleaved, so all see the same machine load
        for name, run in runs.items():
            times[name].append(per_frame(run, frames))
    core_fps, bm_fps = 1.0 / min(times['core']), 1.0 / min(times['bm'])
    print(f'core, one core, {frames} frames x {rounds} rounds (best round): '
          f'{core_fps:.0f} fps (goal >= 240); bare StereoBM {bm_fps:.0f} fps; '
          f'ratio {core_fps / bm_fps:.2f} (goal >= {GOAL_RATIO})')
    print(f'  median rounds: core {1 / np.median(times["core"]):.0f} fps, '
          f'StereoBM {1 / np.median(times["bm"]):.0f} fps')
    for name, what in (('console', 'preview and obstacle range'),
                       ('range', 'obstacle range alone')):
        print(f'  {what}: {1 / min(times[name]):.0f} fps, ratio '
              f'{min(times["bm"]) / min(times[name]):.2f}')
    rectify_s = min(times['rectify'])
    print(f'  grey conversion and rectification alone: {1e6 * rectify_s:.0f} us a frame, '
          f'{100 * rectify_s / min(times["bm"]):.1f} % of StereoBM: ratio ceiling '
          f'{min(times["bm"]) / (min(times["bm"]) + rectify_s):.2f}')
    return [what for what, ok in ((f'core {core_fps:.0f} fps', core_fps >= GOAL_FPS),
                                  (f'ratio {core_fps / bm_fps:.2f}',
                                   core_fps / bm_fps >= GOAL_RATIO)) if not ok]


def cpu_seconds(procs):
    """Return the CPU time used so far by each process (None without psutil)."""
    try:
        import psutil
    except ImportError:
        return [None] * len(procs)
    times = [psutil.Process(p.pid).cpu_times() for p in procs]
    return [t.user + t.system for t in times]


def bench_dds(calibration, frame, seconds, warmup=3.0):
    """Print frames dropped and stamp-to-depth latency at 60 fps; return missed goals."""
    import rclpy
    from rclpy.qos import qos_profile_sensor_data
    from rclpy.signals import SignalHandlerOptions
    from sensor_msgs.msg import CameraInfo, Image

    with tempfile.TemporaryDirectory() as tmp, domain_for_run() as domain, \
            Children() as children:
        os.environ.update(loopback_env(domain))
        paths = [str(write_calibration(Path(tmp) / f'{side}.yaml', c))
                 for side, c in zip(('left', 'right'), calibration)]
        video = Path(tmp) / 'scene.avi'
        # raw I420: decoding costs about what a camera's MJPG does (FFV1 costs 4x more)
        synthetic.write_video(video, [frame] * 120, fps=60, codecs=('I420', 'MJPG'))
        procs = [children.start('stereo_camera', [
            executable('stereo_camera'), '--ros-args', '-p', f'video_file:={video}',
            '-p', f'left_calibration:={paths[0]}', '-p', f'right_calibration:={paths[1]}',
            '-p', 'fps:=60.0']), children.start('stereo_depth', [executable('stereo_depth')])]
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)   # signals: Children's
        node = rclpy.create_node('bench_stereo_probe')
        camera_stamps, depth = set(), {}

        def key(msg):
            return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec

        def on_depth(msg):
            depth[key(msg)] = node.get_clock().now().nanoseconds

        node.create_subscription(CameraInfo, 'stereo/left/camera_info',  # small: same stamps
                                 lambda m: camera_stamps.add(key(m)), qos_profile_sensor_data)
        node.create_subscription(Image, 'stereo/depth', on_depth, qos_profile_sensor_data)
        try:
            deadline = time.monotonic() + 30.0
            while not depth and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.05)
            start = node.get_clock().now().nanoseconds + int(warmup * 1e9)
            end = start + int(seconds * 1e9)
            while node.get_clock().now().nanoseconds < start:
                rclpy.spin_once(node, timeout_sec=0.05)
            cpu = cpu_seconds(procs)
            while node.get_clock().now().nanoseconds < end:
                rclpy.spin_once(node, timeout_sec=0.05)
            cpu = [after - before for before, after in zip(cpu, cpu_seconds(procs))]
            while node.get_clock().now().nanoseconds < end + int(0.5e9):
                rclpy.spin_once(node, timeout_sec=0.05)
        finally:
            node.destroy_node()
            rclpy.shutdown()
            children.stop()
    window = sorted(s for s in camera_stamps if start <= s < end)
    if not window:
        print('DDS: no camera frames arrived; are the executables installed?')
        return ['no camera frames']
    dropped = [s for s in window if s not in depth]
    latency = np.array([depth[s] - s for s in window if s in depth]) / 1e6
    print(f'DDS at 60 fps, {seconds:.0f} s: {len(window)} camera frames '
          f'({len(window) / seconds:.1f} fps), {len(dropped)} without depth (goal 0); '
          f'stamp to depth latency p50 {np.percentile(latency, 50):.1f} ms, '
          f'p99 {np.percentile(latency, 99):.1f} ms (goal < 10), max {latency.max():.1f} ms')
    if all(c is not None for c in cpu):
        print(f'  CPU: stereo_camera {100 * cpu[0] / seconds:.0f} %, stereo_depth '
              f'{100 * cpu[1] / seconds:.0f} % of one core')
    p99 = np.percentile(latency, 99)
    return [what for what, ok in ((f'{len(dropped)} frames dropped', not dropped),
                                  (f'latency p99 {p99:.1f} ms', p99 < 10.0)) if not ok]


def main():
    """Run the benchmarks and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument('--frames', type=int, default=300, help='frames per timing round')
    ap.add_argument('--seconds', type=float, default=10.0, help='DDS measurement time')
    ap.add_argument('--no-dds', action='store_true', help='only the core benchmark')
    ap.add_argument('--check', action='store_true',
                    help='quick (100 frames, 5 s); exit 1 when a goal is missed')
    args = ap.parse_args()
    if args.check:
        args.frames, args.seconds = 100, 5.0
    calibration, frame = rig()
    print(f'OpenCV {cv2.__version__}, numpy {np.__version__}, {os.cpu_count()} CPUs; '
          f'load average {os.getloadavg()[0]:.2f}')
    missed = bench_core(calibration, frame, args.frames)
    if not args.no_dds:
        missed += bench_dds(calibration, frame, args.seconds)
    if missed:
        print('missed: ' + ', '.join(missed))
    return 1 if missed and args.check else 0


if __name__ == '__main__':
    sys.exit(run_main(main))
