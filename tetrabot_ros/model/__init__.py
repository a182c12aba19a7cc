"""
The robot model of the paper: kinematics, gait, joystick map, pressure, parameters.

No rclpy, and nothing of ours outside model/.
"""
