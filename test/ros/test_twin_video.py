"""The twin node's video_file: rendered while it runs, closed (playable) when it is stopped."""

import signal

import pytest

pytest.importorskip('rclpy')
cv2 = pytest.importorskip('cv2')
pytestmark = [pytest.mark.ros, pytest.mark.slow]   # the twin node as a process


@pytest.mark.parametrize('sig', ['SIGTERM', 'SIGINT'])
def test_the_video_plays_after_a_stop_signal(start_node, ros_node, tmp_path, sig):
    from rosgraph_msgs.msg import Clock

    clock = []
    ros_node.create_subscription(Clock, '/clock', clock.append, 10)
    video = tmp_path / 'twin.mp4'
    twin = start_node('twin', '-p', f'video_file:={video}', '-p', 'video_fps:=10.0',
                      '-p', 'camera_fps:=0.0')
    # half a second of simulated time: frames rendered (the file exists before the first)
    assert ros_node.spin_until(
        lambda: (clock and clock[-1].clock.sec * 1e9 + clock[-1].clock.nanosec >= 5e8)
        or twin.proc.poll() is not None, 60.0), twin.output()
    assert video.exists() and video.stat().st_size > 0, twin.output()
    twin.signal(getattr(signal, sig))
    assert twin.wait(timeout=20) == 0, twin.output()
    said = [line for line in twin.output().splitlines() if 's simulated, ' in line]
    assert said and said[0].endswith(' frames'), twin.output()
    written = int(said[0].split()[-2])
    capture = cv2.VideoCapture(str(video))
    frames = 0
    while capture.read()[0]:
        frames += 1
    capture.release()
    assert frames == written > 0, (frames, said)
