"""The double pendulum controller's per-tick logic, shared by its node and the closed loop.

:class:`DoubleController` is the :class:`~pendulum_control.core.loop.ControllerCore` of the
double pendulum transfers: the controller node's ``joint_states`` callback calls
:meth:`DoubleController.answer` and publishes the effort (keeping the transport: locks,
commands, status, feedback, the goal), and :func:`~pendulum_control.core.loop.run_closed_loop`
calls it with the readings of a :class:`~pendulum_sim.core.hardware.SimulatedPlant`
(:mod:`pendulum_control.core.double_sim`, ``scripts/robustness_double.py``). What it decides:

* a requested transfer starts at the next reading (a chain the state cannot start is refused:
  the machine aborts with the reason);
* the machine steps once per new reading; a reading repeated exactly (a lockstep plant
  re-offering its first state) gets the previous effort again, the machine not stepped;
* a non-finite effort aborts the transfer (zero effort from then on);
* the result is due once the machine aborted, or the chain's last leg is reached and its target
  held ``hold_time`` seconds. The machine keeps holding the target after that (between goals
  the plant is never left unanswered).
"""

from collections.abc import Callable, Sequence
import math

from pendulum_control.core.double_transfer import DoubleTransfer
from pendulum_control.core.loop import Answer

_IDLE = Answer((0.0,))


class DoubleController:
    """Transfers of the double pendulum, one reading at a time.

    Parameters
    ----------
    new_machine : callable
        Returns a fresh :class:`DoubleTransfer` (the node's current model and config); called
        at construction and for each transfer started while not armed.
    hold_time : float
        [s] the final target held this long makes the result due (``inf``: never by holding).

    Attributes
    ----------
    machine : DoubleTransfer
        The machine of the current (or last) transfer.
    armed : bool
        A transfer has started: every reading is answered from now on.
    t_start : float
        [s] plant time the current transfer started.
    hold_time : float
        [s] may be changed between readings (a runtime parameter of the node).
    """

    def __init__(self, new_machine: Callable[[], DoubleTransfer],
                 hold_time: float = math.inf) -> None:
        self.new_machine = new_machine
        self.machine = new_machine()
        self.hold_time = float(hold_time)
        self.armed = False
        self.t_start = 0.0
        self._pending: tuple[str, str | None] | None = None
        self._refusal = ''
        self._last: tuple[float, tuple, Answer] | None = None

    def request(self, path: str | None, target: str | None = None) -> None:
        """Start the chain ``path`` (or the default one to ``target``) at the next reading."""
        self._pending = (path or '', target)

    def take_refusal(self) -> str:
        """Why the last requested transfer could not start (once; ``''`` if it started)."""
        why, self._refusal = self._refusal, ''
        return why

    @property
    def result_due(self) -> bool:
        """The transfer aborted, or its final target has been held ``hold_time``."""
        m = self.machine
        return m.phase == 'aborted' or (m.final_leg and m.hold_time >= self.hold_time)

    @property
    def succeeded(self) -> bool:
        """The final target of the chain is held ``hold_time`` and nothing aborted."""
        m = self.machine
        return (m.phase != 'aborted' and bool(m.chain) and m.final_leg
                and m.hold_time >= self.hold_time)

    def answer(self, t: float, position: Sequence[float], velocity: Sequence[float]) -> Answer:
        """The motor torque answering the reading stamped ``t`` [s].

        Unarmed (no transfer started) the answer is zero and is not to be applied: nobody
        drives the plant yet. Its ``finished`` says a requested transfer was refused.
        """
        x = (*position[:3], *velocity[:3])
        if self._pending is not None:
            self._start(t, x)
        elif not self.armed:
            return _IDLE
        elif self._last is not None and self._last[0] == t and self._last[1] == x:
            return _repeat(self._last[2])
        if not self.armed:
            return Answer((0.0,), finished=True)
        m = self.machine
        effort = m.step(t, x)
        if not math.isfinite(effort):
            m.abort(t, 'non-finite effort')
            effort = 0.0
        answer = Answer((float(effort),), finished=self.result_due)
        self._last = (t, x, answer)
        return answer

    def notify(self, event: object) -> None:
        """The double pendulum has no event sensors."""

    def _start(self, t: float, x: tuple) -> None:
        path, target = self._pending
        self._pending = None
        try:
            if not self.armed:
                self.machine = self.new_machine()
            self.machine.start(t, x, path=path or None, target=target)
            self.armed = True
            self.t_start = t
        except ValueError as exc:
            self._refusal = str(exc)
            self.machine.refuse(t, str(exc))


def _repeat(answer: Answer) -> Answer:
    return Answer(answer.effort, finished=answer.finished, repeat=True)
