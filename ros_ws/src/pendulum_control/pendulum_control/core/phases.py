"""Declared phases and the transitions allowed between them, for every experiment's machine.

An experiment's controller is a machine of named phases (the golf swing's accelerate, approach,
impact, ...; the double pendulum's laws; the spherical balance). :class:`PhaseMachine` holds the
bookkeeping they share, so that each machine only decides *when* to move and *what* to command:

* the phases and the transition table are declared up front and every transition is checked
  against them (a move the table does not allow is a bug, raised at once, not a silent state);
* each transition is logged with its plant time and a reason (:class:`Transition`);
* :meth:`PhaseMachine.abort` is idempotent and allowed from every phase that is not final.

Like yasmin's states with declared outcomes, but stepped: a machine is advanced once per control
period by its owner (a 1.5 ms step cannot block in an ``execute()``).
"""

from collections.abc import Iterable, Mapping
from typing import NamedTuple


class Transition(NamedTuple):
    """One logged move: plant time [s], the phase left, the phase entered and why."""

    t: float
    source: str
    target: str
    reason: str


class IllegalTransitionError(RuntimeError):
    """A machine tried a move its transition table does not declare."""


class PhaseMachine:
    """Current phase, the declared table, and the log of a stepped state machine.

    Parameters
    ----------
    name : str
        The machine's name (in error messages).
    table : mapping of str to iterable of str
        Every phase and the phases it may move to. Phases missing as keys are final.
    initial : str
        The phase before the first transition.
    final : iterable of str
        Phases that end the run (never left, no abort from them).
    abort_phase : str
        The phase :meth:`abort` enters; allowed from every phase that is not final.

    Examples
    --------
    >>> m = PhaseMachine('demo', {'idle': ['run'], 'run': ['done']}, 'idle', final=['done'])
    >>> m.enter(0.0, 'run', 'start')
    >>> m.abort(0.5, 'operator')
    True
    >>> m.phase, m.log[-1].reason
    ('aborted', 'operator')
    """

    def __init__(self, name: str, table: Mapping[str, Iterable[str]], initial: str,
                 final: Iterable[str] = ('done',), abort_phase: str = 'aborted') -> None:
        self.name = name
        self.final = frozenset(final) | {abort_phase}
        self.abort_phase = abort_phase
        allowed = {src: frozenset(dst) for src, dst in table.items()}
        phases = set(allowed) | self.final | {initial}
        for dst in allowed.values():
            phases |= dst
        for src in phases - self.final:
            allowed[src] = allowed.get(src, frozenset()) | {abort_phase}
        for src in self.final:
            if allowed.get(src):
                raise ValueError(f'{name}: final phase {src!r} has transitions')
            allowed[src] = frozenset()
        self.phases = frozenset(phases)
        self.table = allowed
        self.initial = initial
        self.reset()

    def reset(self) -> None:
        """Back to the initial phase with an empty log."""
        self.phase = self.initial
        self.phase_t = 0.0
        self.phase_times: dict[str, float] = {}
        self.log: list[Transition] = []
        self.abort_reason: str | None = None

    @property
    def finished(self) -> bool:
        """True in a final phase (done or aborted)."""
        return self.phase in self.final

    def enter(self, t: float, target: str, reason: str) -> None:
        """Move to ``target`` at plant time ``t`` [s], logging ``reason``.

        Raises
        ------
        IllegalTransitionError
            If the table does not allow the move.
        """
        if target not in self.table[self.phase]:
            raise IllegalTransitionError(
                f'{self.name}: {self.phase} -> {target} is not a declared transition '
                f'({reason})')
        t = float(t)
        self.log.append(Transition(t, self.phase, target, reason))
        self.phase = target
        self.phase_t = t
        self.phase_times[target] = t

    def abort(self, t: float, reason: str) -> bool:
        """Enter the abort phase with ``reason``; False (and nothing logged) once finished."""
        if self.finished:
            return False
        self.abort_reason = reason
        self.enter(t, self.abort_phase, reason)
        return True

    def elapsed(self, t: float) -> float:
        """Time spent in the current phase at plant time ``t`` [s]."""
        return t - self.phase_t
