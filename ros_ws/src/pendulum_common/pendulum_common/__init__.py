"""What the stack's nodes share: node main, declared parameters, QoS profiles, timing, wait sets.

:mod:`pendulum_common.core` holds the parts without ROS that the other packages' cores use
too: parameter field specs (one declaration per parameter) and stamp conversion.

The controller, vision, bag and bringup packages depend on this package, never on the
simulator's node modules, so a controller for real hardware needs no simulator.
"""
