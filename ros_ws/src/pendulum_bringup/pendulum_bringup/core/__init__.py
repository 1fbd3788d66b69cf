"""The orchestration's plain-Python parts (no rclpy): the measurement chains of its experiments."""
