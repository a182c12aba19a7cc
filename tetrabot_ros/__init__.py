"""tetrabot_ros: teleoperation of a soft-limbed tetrahedral robot."""

__version__ = '0.1.0'
