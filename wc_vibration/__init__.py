"""wc_vibration: the 8-DOF occupant-wheelchair vibration model as ROS 2 software."""

__version__ = "0.1.0"
