"""
The rclpy adapters: one node per file, the shared lifecycle, messages, parameters.

The only layer that imports rclpy.
"""
