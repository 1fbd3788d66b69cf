"""Which command reaches the actuators, and when none may: the plant's command gate.

The safety rules of the hardware contract (README.md, "The hardware contract") in plain
Python, with no ROS and no clock of their own, so that every rule is testable without timing:

* a command with the wrong number of entries or a non-finite entry is rejected and counted,
  never applied; an accepted one is saturated at ``max_effort`` when it is applied;
* a command must not answer a state from before the last reset (it was in flight when the rig
  was reset, and would re-arm the watchdog for a controller that may have stopped); in lockstep
  it must answer the state just published;
* the stale-command watchdog is armed by the first accepted command and trips when no command
  was accepted for ``watchdog_timeout`` seconds of the steady clock the caller passes in;
* a fault (the watchdog's or another) and the e-stop are latched: nothing is applied until
  :meth:`CommandGate.reset`.

The caller owns the actuators: a method that latches a fault or the e-stop returns, and the
caller then zeroes the effort at once (:meth:`HardwareInterface.stop
<pendulum_sim.core.hardware.HardwareInterface.stop>`). The gate is not thread-safe; the plant
node calls it under its lock.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .hardware import validate_effort

# Rejections that depend on the stamp of the state a command answers.
STALE_STATE = 'command answers a stale state'
BEFORE_RESET = 'command answers a state from before the last reset'


@dataclass(frozen=True)
class Verdict:
    """What became of one offered command.

    Attributes
    ----------
    accepted : bool
        The command is the one to apply at the next tick (and it fed the watchdog).
    rejected : str
        Why it was rejected; ``''`` if it was accepted, or if it was well-formed but a latched
        fault or e-stop lets nothing through.
    new_reason : bool
        The rejection's reason differs from the previous rejection's: worth a log line (a
        controller that keeps sending one bad command would flood the log otherwise).
    """

    accepted: bool
    rejected: str = ''
    new_reason: bool = False


class CommandGate:
    """Accepts or rejects commands, runs the watchdog, latches faults and the e-stop.

    Parameters
    ----------
    n_inputs : int
        Entries a command must have (the actuated joints).
    max_effort : float
        Saturation of every actuated joint [N m].
    watchdog_timeout : float
        Longest time without an accepted command before the watchdog trips [s].
    answer_current_state : bool, optional
        Accept only commands answering the state last published (lockstep), not merely one
        from after the last reset.

    Attributes
    ----------
    counts : dict
        ``received``, ``applied``, ``rejected`` commands and ``watchdog_trips``.
    fault, estop, armed : bool
        A latched fault; the latched e-stop; the watchdog is armed.
    fault_reason, last_reject_reason : str
        Why the fault was latched; why the last command was rejected.
    state_ns, reset_ns : int
        Stamp of the last published state; of the last one published before the last reset.
    """

    def __init__(self, n_inputs: int, max_effort: float, watchdog_timeout: float,
                 answer_current_state: bool = False) -> None:
        self.n_inputs = int(n_inputs)
        self.max_effort = float(max_effort)
        self.watchdog_timeout = float(watchdog_timeout)
        self.answer_current_state = bool(answer_current_state)
        self.counts = dict(received=0, applied=0, rejected=0, watchdog_trips=0)
        self.fault = False
        self.fault_reason = ''
        self.estop = False
        self.armed = False
        self.last_reject_reason = ''
        self.state_ns = 0
        self.reset_ns = 0
        self._pending = None          # the newest accepted command, not yet applied
        self._last_accepted = 0.0     # steady-clock time of the last accepted command [s]

    @property
    def latched(self) -> bool:
        """A fault or the e-stop is latched: nothing is applied until :meth:`reset`."""
        return self.fault or self.estop

    @property
    def has_pending(self) -> bool:
        """An accepted command waits for the next tick."""
        return self._pending is not None

    # -- commands ----------------------------------------------------------------
    def offer(self, effort: ArrayLike, answers_ns: int, now: float) -> Verdict:
        """Offer a command: check it, and keep it for the next tick if it is accepted.

        Parameters
        ----------
        effort : array_like
            Commanded effort of every actuated joint [N m].
        answers_ns : int
            Stamp of the state the command answers [ns] (0: none named).
        now : float
            Steady-clock time of its arrival [s] (what the watchdog measures against).

        Returns
        -------
        Verdict
        """
        self.counts['received'] += 1
        try:
            effort = validate_effort(effort, self.n_inputs)
        except ValueError as exc:
            return self._reject(str(exc))
        if self.answer_current_state and answers_ns != self.state_ns:
            return self._reject(STALE_STATE)
        if answers_ns != 0 and answers_ns <= self.reset_ns:
            return self._reject(BEFORE_RESET)
        if self.latched:
            return Verdict(False)
        self._last_accepted = now
        self.armed = True
        self._pending = effort
        return Verdict(True)

    def _reject(self, reason):
        self.counts['rejected'] += 1
        new = reason != self.last_reject_reason
        self.last_reject_reason = reason
        return Verdict(False, reason, new)

    def take(self) -> np.ndarray | None:
        """The effort to apply on this tick, saturated at ``max_effort``; ``None`` to hold.

        ``None`` when no command was accepted since the last tick (the effort in force is held:
        zero-order hold) or while latched. The command is consumed either way.
        """
        effort, self._pending = self._pending, None
        if effort is None or self.latched:
            return None
        self.counts['applied'] += 1
        return np.clip(effort, -self.max_effort, self.max_effort)

    def state_published(self, stamp_ns: int) -> None:
        """Note the stamp of the state just published (the one commands answer)."""
        self.state_ns = stamp_ns

    # -- watchdog, faults, e-stop, reset -------------------------------------------
    def check_watchdog(self, now: float) -> bool:
        """Trip the watchdog if it is armed and no command came for ``watchdog_timeout``.

        Parameters
        ----------
        now : float
            Steady-clock time [s], on the scale of :meth:`offer`'s ``now``.

        Returns
        -------
        bool
            It tripped now: the fault is latched and the caller must zero the effort.
        """
        silent = now - self._last_accepted
        if not (self.armed and not self.fault and silent > self.watchdog_timeout):
            return False
        return self.trip(f'watchdog: no command for {silent:.4f} s')

    def trip(self, reason: str) -> bool:
        """A watchdog trip timed by the caller (lockstep: no answer to a state); counted.

        Returns
        -------
        bool
            The fault was not latched before (see :meth:`latch_fault`).
        """
        self.counts['watchdog_trips'] += 1
        return self.latch_fault(reason)

    def latch_fault(self, reason: str) -> bool:
        """Latch a fault with its reason; drop the waiting command.

        Returns
        -------
        bool
            The fault was not latched before (a new fault is worth a log line); the caller
            zeroes the effort either way.
        """
        new = not self.fault
        self.fault = True
        self.fault_reason = reason
        self._pending = None
        return new

    def latch_estop(self) -> None:
        """Latch the e-stop; drop the waiting command (the caller zeroes the effort)."""
        self.estop = True
        self._pending = None

    def reset(self) -> None:
        """Clear the fault and the e-stop and disarm the watchdog (the rig was reset).

        Commands answering a state published before now are rejected from here on.
        """
        self.reset_ns = self.state_ns
        self.fault = False
        self.fault_reason = ''
        self.estop = False
        self.armed = False
        self._pending = None
