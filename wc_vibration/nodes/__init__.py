"""rclpy nodes: thin adapters over :mod:`wc_vibration.core`."""
