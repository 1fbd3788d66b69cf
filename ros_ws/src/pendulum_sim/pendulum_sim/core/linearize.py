"""Numerical linearisation of ``f(t, x, u, params)`` about an operating point."""

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike


def linearize(f: Callable[[float, np.ndarray, np.ndarray, Any], ArrayLike], x0: ArrayLike,
              u0: ArrayLike, params: Any, t: float = 0.0,
              eps: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians ``A = df/dx`` and ``B = df/du`` by central differences.

    Parameters
    ----------
    f : callable
        Right-hand side ``f(t, x, u, params)``.
    x0, u0 : array_like
        Operating point (usually an equilibrium, where ``f(x0, u0) = 0``).
    params : object
        Model parameters.
    t : float, optional
        Time passed to ``f``.
    eps : float, optional
        Relative perturbation; central differences make the error O(eps**2).

    Returns
    -------
    A : ndarray, shape (n, n)
    B : ndarray, shape (n, m)
    """
    x0 = np.asarray(x0, dtype=float)
    u0 = np.atleast_1d(np.asarray(u0, dtype=float))
    n, m = x0.size, u0.size
    A = np.empty((n, n))
    B = np.empty((n, m))
    for i in range(n):
        h = eps * max(1.0, abs(x0[i]))
        dx = np.zeros(n)
        dx[i] = h
        A[:, i] = (f(t, x0 + dx, u0, params) - f(t, x0 - dx, u0, params)) / (2 * h)
    for j in range(m):
        h = eps * max(1.0, abs(u0[j]))
        du = np.zeros(m)
        du[j] = h
        B[:, j] = (f(t, x0, u0 + du, params) - f(t, x0, u0 - du, params)) / (2 * h)
    return A, B
