"""Numerical core: numpy/scipy only, never rclpy or rosbags; it imports nothing else of the package."""
