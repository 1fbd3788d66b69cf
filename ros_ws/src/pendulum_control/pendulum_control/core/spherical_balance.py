"""The spherical balance experiment's per-tick logic (seed 001 §II), shared by its node and loop.

:class:`SphericalController` is the :class:`~pendulum_control.core.loop.ControllerCore` of the
experiment: the phases on a :class:`~pendulum_control.core.phases.PhaseMachine` around the LQ
regulator and delayed-measurement observer of :mod:`pendulum_control.core.spherical_lqg`.
The controller node (:mod:`pendulum_control.experiments.spherical_balance`) calls it from its
callbacks; :func:`~pendulum_control.core.loop.run_closed_loop` calls it offline
(``scripts/robustness_spherical.py``), so both judge a fall by the same rule.

Phases (:data:`TABLE`)::

    idle --arm--> armed --first state--> balancing --estimate beyond fall_angle--> fallen
                    |                        |                                       |
                    +--------stop------------+------------------stop-----------------+--> stopped

* ``idle``: not commanding (no effort is published).
* ``armed``: started, waiting for its first state (the time the balance is counted from).
* ``balancing``: the regulator acts on the observer's estimate; the fall is judged on the
  estimate, as the rig can only judge it (the true state is the simulator's).
* ``fallen``: zero effort, still answering, so that a lockstep plant goes on.
* ``stopped``: the stop service (final). Arming again starts a new run (new log).

Nothing here imports rclpy.
"""

from collections.abc import Sequence
import math
from typing import NamedTuple

import numpy as np

from pendulum_control.core.loop import Answer
from pendulum_control.core.phases import PhaseMachine
from pendulum_control.core.spherical_lqg import SphericalBalancer

#: Estimated pendulum angle (either of x3, x4, from upright) that counts as fallen [rad].
FALL_ANGLE = 0.3

#: Declared transitions; ``stopped`` (the abort phase) is allowed from every other phase.
TABLE = {
    'idle': ['armed'],
    'armed': ['balancing'],
    'balancing': ['fallen'],
    'fallen': [],
}

#: Phases in which the controller commands (publishes an effort for every state).
COMMANDING = frozenset({'armed', 'balancing', 'fallen'})

#: Phases after which the run's result is due (:attr:`Answer.finished`).
ENDED = frozenset({'fallen', 'stopped'})


class TipMeasurement(NamedTuple):
    """A camera reading of the pendulum top: the plant time the frame shows [s], x, y [m]."""

    stamp: float
    xy: tuple[float, float]


def fall_reason(x_hat: np.ndarray, fall_angle: float) -> str:
    """Why the estimate ``x_hat`` (deviations from upright) counts as fallen ('' if it does not).

    Parameters
    ----------
    x_hat : ndarray, shape (8,)
        The observer's estimate; ``x_hat[2:4]`` are the pendulum angles' deviations [rad].
    fall_angle : float
        Largest deviation of either pendulum angle that is not a fall [rad].

    Returns
    -------
    str
        The reason for the phase log, or '' while balanced.
    """
    if not np.all(np.isfinite(x_hat)):
        return 'estimate not finite'
    if max(abs(x_hat[2]), abs(x_hat[3])) > fall_angle:
        return (f'estimate {x_hat[2]:+.3f}, {x_hat[3]:+.3f} rad beyond fall_angle '
                f'{fall_angle:g} rad')
    return ''


class SphericalController:
    """The experiment's phases around a :class:`SphericalBalancer` (a ``ControllerCore``).

    Parameters
    ----------
    balancer : SphericalBalancer
        The LQ regulator and observer (designed on the controller's nominal model).
    fall_angle : float
        Estimated pendulum angle beyond which the pendulum counts as fallen [rad].

    Attributes
    ----------
    machine : PhaseMachine
        The phases of the current run and their log (plant times, reasons).
    t_last : float or None
        Plant time of the newest state answered [s] (armed or not).
    tips : int
        Tip measurements the observer applied in this run.

    Examples
    --------
    >>> from pendulum_sim.core import spherical_scara as model
    >>> from pendulum_sim.core.models import make_params
    >>> core = SphericalController(SphericalBalancer(make_params(model, ''), 0.005, 0.01))
    >>> core.arm('autostart')
    True
    >>> core.answer(0.0, model.THETA0, [0.0] * 4).finished, core.phase
    (False, 'balancing')
    """

    def __init__(self, balancer: SphericalBalancer, fall_angle: float = FALL_ANGLE) -> None:
        if not (math.isfinite(fall_angle) and fall_angle > 0):
            raise ValueError(f'fall_angle must be a positive angle [rad]; got {fall_angle!r}')
        self.balancer = balancer
        self.fall_angle = float(fall_angle)
        self.machine = PhaseMachine('spherical_balance', TABLE, 'idle', final=(),
                                    abort_phase='stopped')
        self.t_last: float | None = None
        self.tips = 0

    @property
    def phase(self) -> str:
        """The current phase."""
        return self.machine.phase

    @property
    def armed(self) -> bool:
        """Whether the controller commands: armed, balancing or fallen (not idle or stopped)."""
        return self.machine.phase in COMMANDING

    @property
    def t0(self) -> float | None:
        """Plant time of the first state balanced in this run [s] (None before it)."""
        return self.machine.phase_times.get('balancing')

    def balanced_time(self) -> float:
        """Plant time from the first state balanced to the newest state answered [s] (0 before).

        It goes on counting after a fall or a stop; the phase log says when those happened.
        """
        if self.t0 is None or self.t_last is None:
            return 0.0
        return self.t_last - self.t0

    def arm(self, reason: str) -> bool:
        """Start a new run (observer reset, new phase log); False if already commanding.

        The transition is logged at the newest plant time seen (0 before any state): a start
        request carries no plant time of its own.
        """
        if self.armed:
            return False
        self.balancer.observer.reset()
        self.machine.reset()
        self.tips = 0
        self.machine.enter(self.t_last if self.t_last is not None else 0.0, 'armed', reason)
        return True

    def stop(self, reason: str) -> bool:
        """Stop commanding (phase ``stopped``); False if it was not commanding."""
        if not self.armed:
            return False
        return self.machine.abort(self.t_last if self.t_last is not None else 0.0, reason)

    def answer(self, t: float, position: Sequence[float], velocity: Sequence[float]) -> Answer:
        """The torques answering the state stamped ``t`` [s].

        Balancing, the balancer steps on the two encoder angles ``position[:2]`` and the fall is
        judged on its estimate; in every other phase the effort is zero and the law does not
        step (idle and stopped: the owner publishes nothing, see :attr:`armed`).
        """
        self.t_last = t
        if self.machine.phase == 'armed':
            self.machine.enter(t, 'balancing', 'first state')
        u = np.zeros(2)
        if self.machine.phase == 'balancing':
            u = self.balancer.step(t, (position[0], position[1]))
            reason = fall_reason(self.balancer.x_hat, self.fall_angle)
            if reason:
                self.machine.enter(t, 'fallen', reason)
                u = np.zeros(2)
        return Answer(effort=(float(u[0]), float(u[1])),
                      finished=self.machine.phase in ENDED)

    def notify(self, event: TipMeasurement) -> bool:
        """Apply a tip measurement at its stamp, if commanding; True if the observer used it."""
        if self.armed and self.balancer.tip(event.stamp, event.xy):
            self.tips += 1
            return True
        return False
