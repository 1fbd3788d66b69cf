"""What the stack's nodes share: node main, declared parameters, QoS profiles, timing, wait sets.

The controller, vision, bag and bringup packages depend on this package, never on the
simulator's node modules, so a controller for real hardware needs no simulator.
"""
