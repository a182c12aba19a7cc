"""daq_joystick as a real process: Joy messages from a mock sample file."""

import pytest

rclpy = pytest.importorskip('rclpy')
from sensor_msgs.msg import Joy  # noqa: E402


def test_joy_from_a_sample_file(start_node, ros_node, tmp_path):
    path = tmp_path / 'joy.csv'
    path.write_text('t,vx,vy,switch\n0.0,4.0,2.0,1\n60.0,4.0,2.0,1\n')
    proc = start_node('daq_joystick', '-p', 'source:=mock', '-p', f'mock.file:={path}',
                      '-p', 'x.invert:=true', '-p', 'y.span_v:=1.0', '-p', 'rate_hz:=20.0')
    got = []
    ros_node.create_subscription(Joy, 'joy', got.append, 10)
    assert ros_node.spin_until(lambda: len(got) >= 3, timeout=20), proc.output()
    msg = got[-1]
    assert list(msg.axes) == [-0.5, -1.0] and list(msg.buttons) == [1]
    assert msg.header.frame_id == 'joystick'


def test_pattern_source(start_node, ros_node):
    proc = start_node('daq_joystick', '-p', 'mock.pattern:=forward')
    got = []
    ros_node.create_subscription(Joy, 'joy', got.append, 10)
    assert ros_node.spin_until(lambda: got, timeout=20), proc.output()
    assert list(got[-1].axes) == [0.0, 1.0] and list(got[-1].buttons) == [0]


def test_missing_ni_driver_is_fatal_with_a_reason(start_node):
    nidaqmx = pytest.importorskip('nidaqmx')
    try:
        nidaqmx.system.System.local().driver_version
    except nidaqmx.errors.DaqNotFoundError:
        pass
    else:  # pragma: no cover - a machine with NI-DAQmx
        pytest.skip('NI-DAQmx is installed here')
    proc = start_node('daq_joystick', '-p', 'source:=nidaqmx')
    assert proc.wait(timeout=20) == 2
    assert 'NI-DAQmx driver not found' in proc.output()
