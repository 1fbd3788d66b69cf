"""Offline closed-loop golf shot: the state machine of :mod:`golf` on the rotary model.

The plant is :func:`pendulum_sim.core.furuta.dynamics` advanced by RK4 over each control period
with the torque held (zero-order hold), as the plant node does. The ball is touched when the
head passes the bottom (``theta1 = pi`` mod 2 pi) while the base is within the contact window of
the ball; the first touch calls ``impact_fn`` to jump the state and tells the machine (the
paper's photo sensor). Later passages find no ball.
"""

from dataclasses import dataclass, field
import math

import numpy as np
from pendulum_sim.core import furuta
from pendulum_sim.core.angles import wrap
from pendulum_sim.core.integrate import rk4_step

from pendulum_control.core.golf import GolfSwing


@dataclass
class GolfRun:
    """Result of :func:`simulate_golf`.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times [s].
    x : ndarray, shape (N, 4)
        States at ``t`` (after the impact jump where one occurred in the preceding period).
    u : ndarray, shape (N,)
        Torque commanded at ``t`` (after plant saturation) [N m].
    phase : list of str
        Machine phase when ``u[k]`` was computed.
    status : list of dict
        ``GolfSwing.status()`` after each step.
    passages : list of tuple
        Every bottom passage ``(t, base error to the ball [rad], phase)``.
    impact_time : float or None
        Time of the contact [s].
    impact_pre, impact_post : ndarray or None
        State just before and after the impact.
    impact_result : object or None
        What ``impact_fn`` returned, when it returned more than a state.
    machine : GolfSwing
        The machine, with its transitions log.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    phase: list
    status: list
    passages: list = field(default_factory=list)
    impact_time: float = None
    impact_pre: np.ndarray = None
    impact_post: np.ndarray = None
    impact_result: object = None
    machine: GolfSwing = None

    @property
    def peak_effort(self):
        """Largest ``|u|`` [N m]."""
        return float(np.max(np.abs(self.u))) if self.u.size else 0.0

    def phase_entry(self, name):
        """Time the machine entered phase ``name`` (None if never)."""
        return self.machine.phase_times.get(name)


def _default_impact_fn(model):
    try:
        from pendulum_sim.core.impact import apply_impact
    except ImportError as exc:  # the impact model lives in another module of the stack
        raise ValueError('impact_fn is required: pendulum_sim.core.impact is not available') \
            from exc
    return lambda x_pre: apply_impact(x_pre, model)


def _passed_bottom(x_prev, x_new):
    a = wrap(x_prev[1] - math.pi)
    b = wrap(x_new[1] - math.pi)
    # A sign change of the wrapped offset, excluding the wrap-around at the top.
    return (a < 0.0 <= b or b < 0.0 <= a) and abs(a - b) < math.pi


def _make_contact_check(config):
    try:
        from pendulum_sim.core.contact import ContactDetector
    except ImportError:
        ContactDetector = None
    if ContactDetector is not None:
        det = ContactDetector(ball_position=config.ball_position, window=config.contact_window)
        return det.check

    def check(x_prev, x_new):
        return _passed_bottom(x_prev, x_new) and (
            abs(wrap(x_new[0] - config.ball_position)) < config.contact_window
        )

    return check


def simulate_golf(model, config, dt=0.0015, t_max=12.0, impact_fn=None, x0=None,
                  stop_when_done=True, max_effort=None, plant=None):
    """Run a golf shot offline.

    Parameters
    ----------
    model : FurutaParams
        Model used by the controller (and by the plant unless ``plant`` is given).
    config : GolfConfig
    dt : float, optional
        Control period [s] (the paper's 1.5 ms).
    t_max : float, optional
        Simulated time limit [s].
    impact_fn : callable, optional
        ``impact_fn(x_pre) -> x_post`` (or an object with ``post_state``). Default:
        :func:`pendulum_sim.core.impact.apply_impact` on ``model``.
    x0 : array_like, optional
        Initial state (default: hanging at rest at ``ball_position + park_offset``).
    stop_when_done : bool, optional
        Stop at done/aborted.
    max_effort : float, optional
        Plant torque saturation [N m] (default ``config.max_effort``).
    plant : FurutaParams, optional
        Plant parameters when they differ from the controller's model.

    Returns
    -------
    GolfRun
    """
    plant = model if plant is None else plant
    impact_fn = _default_impact_fn(model) if impact_fn is None else impact_fn
    contact = _make_contact_check(config)
    u_max = config.max_effort if max_effort is None else max_effort
    machine = GolfSwing(model, config)
    if x0 is None:
        # Hanging at rest at the park point: hanging at the ball would already touch it.
        x = furuta.default_initial_state()
        x[0] = wrap(config.ball_position + config.park_offset)
    else:
        x = np.asarray(x0, dtype=float).copy()
    steps = int(round(t_max / dt))
    ts, xs, us, phases, stats, passages = [], [], [], [], [], []
    run = GolfRun(t=None, x=None, u=None, phase=phases, status=stats, passages=passages,
                  machine=machine)
    machine.start(0.0)
    ball_present = True
    for k in range(steps):
        t = k * dt
        u = machine.step(t, x)
        u = min(max(u, -u_max), u_max)
        ts.append(t)
        xs.append(x.copy())
        us.append(u)
        phases.append(machine.phase)
        stats.append(machine.status())
        if stop_when_done and machine.phase in ('done', 'aborted'):
            break
        x_new = rk4_step(furuta.dynamics, t, x, np.array([u]), dt, plant)
        if _passed_bottom(x, x_new):
            passages.append((t + dt, wrap(x_new[0] - config.ball_position), machine.phase))
        if ball_present and contact(x, x_new):
            ball_present = False
            out = impact_fn(x_new)
            post = np.asarray(getattr(out, 'post_state', out), dtype=float)
            run.impact_time = t + dt
            run.impact_pre = x_new.copy()
            run.impact_post = post.copy()
            run.impact_result = None if post is out else out
            machine.notify_impact(t + dt, x_new, post)
            x_new = post
        x = x_new
    run.t = np.asarray(ts)
    run.x = np.asarray(xs)
    run.u = np.asarray(us)
    return run
