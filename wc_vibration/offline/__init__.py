"""Whole-record workflows over the core and the bag tools (no rclpy)."""
