"""Fixed-step integration of plant models written as ``f(t, x, u, params)``.

The plant advances by one control period per tick with the effort held
constant over the step (zero-order hold), as a sampled real rig sees it.
Classic fourth-order Runge-Kutta is used: at the 1.5 ms period of the paper
its local error on the models of this package is far below encoder
resolution, and it is deterministic (bit-identical on reruns).
"""

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike


def rk4_step(f: Callable[[float, np.ndarray, np.ndarray, Any], ArrayLike], t: float,
             x: np.ndarray, u: np.ndarray, dt: float, params: Any) -> np.ndarray:
    """Advance ``x`` by one step of length ``dt`` with the input held at ``u``.

    Parameters
    ----------
    f : callable
        Right-hand side ``f(t, x, u, params) -> dx/dt``.
    t : float
        Time at the start of the step [s].
    x : ndarray
        State at ``t``.
    u : ndarray
        Input, constant over the step.
    dt : float
        Step length [s], > 0.
    params : object
        Model parameters, passed through to ``f``.

    Returns
    -------
    ndarray
        State at ``t + dt``.
    """
    k1 = f(t, x, u, params)
    k2 = f(t + 0.5 * dt, x + 0.5 * dt * k1, u, params)
    k3 = f(t + 0.5 * dt, x + 0.5 * dt * k2, u, params)
    k4 = f(t + dt, x + dt * k3, u, params)
    return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def simulate(f: Callable[[float, np.ndarray, np.ndarray, Any], ArrayLike], x0: ArrayLike,
             params: Any, dt: float, steps: int,
             controller: Callable[[float, np.ndarray], ArrayLike] | None = None,
             substeps: int = 1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integrate ``steps`` periods of length ``dt`` from ``x0``.

    Parameters
    ----------
    f : callable
        Right-hand side ``f(t, x, u, params)``.
    x0 : array_like
        Initial state.
    params : object
        Model parameters.
    dt : float
        Control period [s].
    steps : int
        Number of periods.
    controller : callable, optional
        ``controller(t, x) -> u`` evaluated once per period (zero-order
        hold). ``None`` applies zero input of the size ``f`` expects via
        ``params.n_inputs`` (default 1).
    substeps : int, optional
        Integration steps per period (the input is held over all of them).

    Returns
    -------
    t : ndarray, shape (steps + 1,)
    x : ndarray, shape (steps + 1, n)
    u : ndarray, shape (steps, m)
    """
    x = np.asarray(x0, dtype=float).copy()
    n_inputs = getattr(params, 'n_inputs', 1)
    ts = np.arange(steps + 1) * dt
    xs = np.empty((steps + 1, x.size))
    us = np.empty((steps, n_inputs))
    xs[0] = x
    h = dt / substeps
    for k in range(steps):
        t = ts[k]
        u = np.zeros(n_inputs) if controller is None else np.asarray(controller(t, x), dtype=float)
        for j in range(substeps):
            x = rk4_step(f, t + j * h, x, u, h, params)
        xs[k + 1] = x
        us[k] = u
    return ts, xs, us
