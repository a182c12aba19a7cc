"""
The up direction an IMU topic shows, for ``tetrabot commission``'s motion pass.

A node of its own, in a context of its own, spun in a thread: :meth:`ImuProbe.up`
returns the last sensor_msgs/Imu's linear acceleration as a unit vector in the IMU's
frame (at rest, the world's up, as the twin's ``up_in_robot``).
"""

import threading
import time

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import qos_profile_sensor_data
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import Imu


class ImuProbe:
    """The latest up direction on ``topic``; raises RuntimeError if none comes in ``wait_s``."""

    def __init__(self, topic='imu', wait_s=3.0):
        self._context = rclpy.context.Context()
        rclpy.init(context=self._context, signal_handler_options=SignalHandlerOptions.NO)
        self._node = rclpy.create_node('tetrabot_commission_imu', context=self._context,
                                       start_parameter_services=False)
        self._up = None
        self._node.create_subscription(Imu, topic, self._on_imu, qos_profile_sensor_data)
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self._node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()
        deadline = time.monotonic() + wait_s
        while self._up is None and time.monotonic() < deadline:
            time.sleep(0.02)
        if self._up is None:
            self.close()
            raise RuntimeError(f'no IMU message on {topic} within {wait_s:g} s: start the '
                               'IMU (the twin publishes imu) or drop --motion')

    def _spin(self):
        while not self._stop.is_set():
            self._executor.spin_once(timeout_sec=0.05)

    def _on_imu(self, msg):
        acc = msg.linear_acceleration
        vector = np.array([acc.x, acc.y, acc.z])
        norm = np.linalg.norm(vector)
        if norm > 0:
            self._up = vector / norm

    def up(self):
        """Return the last up direction (3,), the IMU's frame."""
        return self._up.copy()

    def close(self):
        """Stop spinning and leave the graph."""
        self._stop.set()
        self._thread.join()
        self._executor.shutdown()
        self._node.destroy_node()
        rclpy.shutdown(context=self._context)
