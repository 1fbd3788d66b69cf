"""Plain-Python parts of the experiment orchestrator (no rclpy): the session's helpers and the
measurement chains of its experiments, testable on their own."""
