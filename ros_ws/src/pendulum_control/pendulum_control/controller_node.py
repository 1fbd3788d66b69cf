"""The controller node: runs one experiment's phase state machine against the plant.

``ros2 run pendulum_control controller --ros-args -p experiment:=golf``. The
experiment (see :mod:`pendulum_control.experiments`) answers every
``joint_states`` message with one ``joint_commands`` message carrying the stamp
of the state it answers, publishes ``~/status`` and offers its long task as an
action (golf: ``golf/swing``). A dead controller is the plant's business: its
watchdog zeroes the effort.
"""


import sys
from typing import Any

from pendulum_common.node_main import run_node
from pendulum_common.params import ParameterSpec, declare_all
from pendulum_common.timing import promote_other_threads, try_realtime
from rclpy.node import Node

from pendulum_control.experiments import EXPERIMENTS, load_experiment

PARAMETERS = [
    ParameterSpec('experiment', 'golf', 'Experiment whose state machine runs',
                  choices=tuple(EXPERIMENTS), read_only=True),
    ParameterSpec('status_decimation', 4, 'Publish ~/status every N states', range=(1, 10000)),
    ParameterSpec('realtime_priority', 0, 'SCHED_FIFO priority of the control thread (0: off; '
                  'falls back to normal scheduling where not permitted). Keep it below the '
                  "plant loop's", range=(0, 99), read_only=True),
]


class ControllerNode(Node):
    """The node holding one experiment (``self.experiment``).

    Parameters
    ----------
    node_name : str, optional
    in_process : bool
        Composed: the experiment is called from the plant's loop in this process (see
        :mod:`pendulum_control.experiments`) instead of subscribing to the states.
    **kwargs
        Passed to :class:`rclpy.node.Node`.

    Raises
    ------
    ValueError
        A bad parameter, or ``in_process`` with an experiment that cannot be composed.
    """

    def __init__(self, node_name: str = 'controller', *, in_process: bool = False,
                 **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        declare_all(self, PARAMETERS)
        cls = load_experiment(self.get_parameter('experiment').value)
        if not in_process:
            self.experiment = cls(self)
        elif cls.cannot_compose:
            raise ValueError(f'experiment {cls.name} cannot run composed: {cls.cannot_compose}')
        else:
            self.experiment = cls(self, in_process=True)
        self.get_logger().info(f'experiment: {cls.name}' + (' (composed)' if in_process else ''))


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run pendulum_control controller``."""
    # One single-threaded executor runs everything: the experiments' action callbacks are
    # coroutines awaiting Futures, so nothing blocks the control path.
    return run_node('controller', ControllerNode, args, start=_realtime)


def _realtime(node):
    # Only the executable's own process: the executor runs on this thread, and a realtime
    # plant needs its answer within a tick. Never in a constructor (a test process would
    # turn SCHED_FIFO and starve the machine).
    priority = node.get_parameter('realtime_priority').value
    granted = try_realtime(priority, -1, node.get_logger())
    if granted['sched_fifo'] and priority > 1:
        # As the plant does: the process's DDS threads just below the control thread, or a
        # normally scheduled one starved by the real-time plant delays every state.
        promote_other_threads(priority - 1, node.get_logger())


if __name__ == '__main__':
    sys.exit(main())
