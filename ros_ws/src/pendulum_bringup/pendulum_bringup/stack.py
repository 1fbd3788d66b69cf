"""``ros2 run pendulum_bringup stack``: the plant and the controller composed in one process.

ros2_control's pattern: the plant's loop calls the controller's per-tick step directly (read,
update, write) instead of sending the state over DDS and waiting for the command to come back
(:mod:`pendulum_sim.in_process`). The two nodes keep their names, ``plant`` and
``controller``, so one parameter file configures them as it does the two processes; every
topic, service and action is offered as before, except that the controller subscribes to
neither ``joint_states`` nor ``golf/impact`` and the plant takes no ``joint_commands``.

Experiments that can run composed: golf and double_transfer; spherical_balance cannot (its
``cannot_compose`` says why) and the executable refuses it with exit status 2.

Both nodes share one single-threaded executor (actions, parameters, services, the plant's
status); the control path runs on the plant's loop thread. This is the one module outside the
simulator that imports its node module: it builds the plant node to hand it the controller
(tests/unit/test_package_metadata.py allows it by name).
"""

from __future__ import annotations

import sys

from pendulum_common.node_main import run_node
from pendulum_control.controller_node import ControllerNode
from pendulum_sim.plant_node import PlantNode, autostart
from rclpy.parameter import Parameter

# The interpreter's GIL switch interval in the stack [s] (CPython's default: 5 ms). Composed in
# lockstep the plant's loop thread computes without pause; the executor's thread (actions,
# statuses) needs the GIL for many short turns and waits up to the whole interval for each, so
# with the default a swing's result reached the orchestrator 1-4 s late, 10-24 s of plant time
# after it was due (docs/benchmarks.md); at 0.5 ms within a status period.
GIL_SWITCH_INTERVAL_S = 0.0005


def make_stack() -> tuple[PlantNode, ControllerNode]:
    """The plant and the controller, composed: ``(plant, controller)``, unconfigured.

    Raises
    ------
    ValueError
        A bad parameter of either node, or an experiment that cannot be composed.
    """
    controller = ControllerNode(in_process=True)
    try:
        plant = PlantNode(parameter_overrides=[Parameter('composition', value='composed')])
    except BaseException:
        controller.destroy_node()
        raise
    plant.attach_controller(controller.experiment)
    return plant, controller


def _start(nodes: tuple[PlantNode, ControllerNode]) -> None:
    # The controller's own realtime_priority is not applied: its control path runs on the
    # plant's loop thread, which takes the plant's realtime_priority.
    autostart(nodes[0])


def _stop(nodes: tuple[PlantNode, ControllerNode], code: int) -> int:
    # As the plant alone: the loop stops (the effort zeroed) before the publishers are flushed.
    nodes[0].stop_loop()
    return code


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run pendulum_bringup stack``."""
    sys.setswitchinterval(GIL_SWITCH_INTERVAL_S)
    # The plant is destroyed before the controller it calls.
    return run_node('stack', make_stack, args, start=_start, close=_stop)


if __name__ == '__main__':
    sys.exit(main())
