"""The parts of :mod:`pendulum_common` that need no ROS: model and controller cores use them."""
