"""
Each node's logic without rclpy: mapper, command selection, IMU, self-correction, safety.

Imports model/ and interfaces only.
"""
