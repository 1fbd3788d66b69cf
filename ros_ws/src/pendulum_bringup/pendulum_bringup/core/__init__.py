"""Plain-Python helpers of the experiment orchestrator (no rclpy): testable on their own."""
