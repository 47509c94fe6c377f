"""Numerical core: numpy/scipy only, never rclpy or rosbags."""
