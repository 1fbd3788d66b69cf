"""The plant's in-process controller hook: the composed mode's read/update/write without DDS.

In the composed mode (plant parameter ``composition: composed``, the executable
``ros2 run pendulum_bringup stack``) the controller lives in the plant's process and the plant
loop calls it, as ros2_control's controller_manager calls its controllers' ``update`` between
the hardware's ``read`` and ``write``. The loop then takes no command from ``joint_commands``;
everything else (the state, the impact, the controller's commands and status) is still
published for the rest of the graph.

The controller is anything with the two methods of :class:`InProcessController` (the controller
package implements them without importing this module: it must not depend on the simulator's
node modules).

Order and locks
---------------
Each tick the loop publishes the state, then calls :meth:`InProcessController.answer` on its
own thread holding none of the plant's locks, then offers the answer to the command gate
(``PlantNode.on_command``, which takes the plant's lock). A shot is delivered with
:meth:`InProcessController.on_impact` right after ``golf/impact`` is published and before the
next state is answered. A controller must not call into the plant from these methods; the
plant's lock is then never taken while the controller holds its own. The one nesting is a shot
integrated while the realtime loop catches up missed periods: it is delivered with the plant's
lock held, so the lock order is the plant's, then the controller's, never the reverse.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from pendulum_msgs.msg import GolfImpact, JointCommand
from sensor_msgs.msg import JointState


@runtime_checkable
class InProcessController(Protocol):
    """What the plant loop calls in the composed mode."""

    def answer(self, state: JointState) -> JointCommand | None:
        """The command answering ``state`` (already published), or None (no answer).

        ``state`` is the loop's reused message: its contents change after the call.
        """

    def on_impact(self, impact: GolfImpact) -> None:
        """A shot of the plant's ball (already published on ``golf/impact``)."""
