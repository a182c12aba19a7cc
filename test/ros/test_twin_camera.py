"""
The twin as the stereo camera of the ROS graph (issue 11), over DDS.

The twin node and stereo_depth run as real processes: the twin publishes what
stereo_camera would (stereo/{left,right}/image_raw and camera_info, sensor-data QoS)
with the calibration of its rendered cameras, and stereo_depth, unchanged, must see
the textured wall of the scene at its distance.
"""

import statistics

from conftest import CONFIG
import pytest
from tetrabot_ros.tools import graph
import yaml

pytest.importorskip('mujoco')
sensor_msgs = pytest.importorskip('sensor_msgs.msg')
pytestmark = [pytest.mark.ros, pytest.mark.slow]

#: The wall's face: this far ahead of the start point, where the left eye sits at rest.
FACE_X = 0.6


def test_with_the_twin_the_graph_runs_no_stereo_camera():
    assert 'stereo_camera' not in graph.enabled({'depth': True}, backend=graph.TWIN_BACKEND)
    assert {'twin', 'stereo_depth'} <= set(graph.enabled({'depth': True, 'twin': True}))
    assert {'stereo_camera', 'stereo_depth'} <= set(graph.enabled({'depth': True}))
    assert graph.overrides('twin', {'depth': False}) == {'camera_fps': 0.0}   # no reader
    assert graph.overrides('twin', {'depth': True}) == {}


def start_twin(start_node, tmp_path, *params):
    scene = tmp_path / 'wall.yaml'
    scene.write_text(yaml.safe_dump({'boxes': [
        {'name': 'wall', 'size': [0.1, 3.0, 1.2], 'pos': [FACE_X + 0.05, 0.0, 0.6]}]}))
    files = [a for path in graph.params_files('twin', CONFIG) for a in ('--params-file', path)]
    return start_node('twin', *files, '-p', f'scene_file:={scene}', *params)


def test_twin_frames_reach_stereo_depth_with_the_matching_calibration(
        start_node, ros_node, tmp_path):
    from rclpy.qos import qos_profile_sensor_data
    from tetrabot_ros.sim.mjcf import STEREO_BASELINE

    got = {'left': [], 'info': [], 'range': []}
    for topic, kind, key in (('stereo/left/image_raw', sensor_msgs.Image, 'left'),
                             ('stereo/right/camera_info', sensor_msgs.CameraInfo, 'info'),
                             ('obstacle_range', sensor_msgs.Range, 'range')):
        ros_node.create_subscription(kind, topic, got[key].append, qos_profile_sensor_data)
    # camera_min_fps at camera_fps: a loaded machine (the twin slower than real time) must
    # not halve the rate under the test; the governor has its own tests
    twin = start_twin(start_node, tmp_path, '-p', 'camera_min_fps:=30.0')
    depth = start_node('stereo_depth', '--params-file', str(CONFIG / 'stereo.yaml'))
    assert ros_node.spin_until(lambda: len(got['range']) >= 5 and len(got['left']) >= 10,
                               60.0), twin.output() + depth.output()

    image, info = got['left'][-1], got['info'][-1]
    assert (image.width, image.height, image.encoding) == (320, 240, 'rgb8')
    assert image.header.frame_id == 'stereo_left_optical_frame'
    fx = info.p[0]
    assert info.p[3] == pytest.approx(-fx * STEREO_BASELINE) and list(info.r) == [
        1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    stamps = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in got['left']]
    gaps = [b - a for a, b in zip(stamps, stamps[1:])]
    # 30 fps of simulated time (frames on the 10 ms step grid: 0.03 or 0.04 s apart); the
    # sensor-data QoS is best effort, so a loaded machine may drop one: a gap of 2 or more
    # frames is allowed, a shorter gap than a frame or a median off 30 fps is not
    assert min(gaps) > 0.02 and 0.02 < statistics.median(gaps) < 0.05, repr(gaps)

    ranges = [m.range for m in got['range'][-5:]]
    assert all(r == pytest.approx(FACE_X, rel=0.03) for r in ranges), (
        ranges, depth.output())
    assert got['range'][-1].header.frame_id == 'stereo_left_optical_frame'
    twin.signal()       # the renderers close in the thread that rendered: a clean exit
    assert twin.wait(10.0) == 0 and 'Traceback' not in twin.output(), twin.output()


def test_camera_fps_zero_renders_nothing(start_node, ros_node, tmp_path):
    from rclpy.qos import qos_profile_sensor_data
    from rosgraph_msgs.msg import Clock

    images, clock = [], []
    ros_node.create_subscription(sensor_msgs.Image, 'stereo/left/image_raw', images.append,
                                 qos_profile_sensor_data)
    ros_node.create_subscription(Clock, '/clock', clock.append, 10)
    twin = start_twin(start_node, tmp_path, '-p', 'camera_fps:=0.0')
    assert ros_node.spin_until(lambda: clock and clock[-1].clock.sec >= 1, 60.0), twin.output()
    assert images == []


def test_twin_stamps_of_step_times_never_go_back():
    """300 steps of 10 ms (t summed in floats, as the twin does) give rising /clock stamps."""
    from tetrabot_ros.ros.twin import _stamp

    t, last = 0.0, -1.0
    for _ in range(300):
        t += 0.01
        stamp = _stamp(t)
        now = stamp.sec + stamp.nanosec * 1e-9
        assert now > last, (t, stamp)
        last = now
