"""Collocated partial feedback linearisation of the rotary pendulum (paper Sec. 3.2).

With ``M q'' + b(q, q') = [u, 0]`` (``b = C q' + D q' + G``, friction and the full Coriolis
matrix included), eliminating the pendulum row gives the motor torque that makes the base
acceleration exactly ``f``:

    u = (m11 - m12 m21 / m22) f - m12 b2 / m22 + b1,

and the pendulum then obeys ``theta1'' = -(b2 + m21 f) / m22``. This is the paper's formula with
its ``g1, g2`` read as the whole bias vector, which on the rotary model includes the reaction of
the spinning pendulum on the arm (``-m1 L0 l1 sin(theta1) theta1'^2`` in ``b1``, about 137 N m at
35 rad/s with Table 2).
"""

import numpy as np
from numpy.typing import ArrayLike
from pendulum_sim.core import furuta


def pfl_torque(x: ArrayLike, f: float, p: furuta.FurutaParams) -> float:
    """Motor torque [N m] that gives base acceleration ``f`` [rad/s^2] on the model ``p``.

    Parameters
    ----------
    x : array_like
        State ``[theta0, theta1, theta0', theta1']``.
    f : float
        Desired base acceleration [rad/s^2].
    p : FurutaParams

    Returns
    -------
    float
    """
    # The entries as floats: the same numbers as mass_matrix and bias, without building
    # 2x2 arrays every control period.
    m11, m12, m22 = furuta.mass_terms(x[1], p)
    b0, b1 = furuta.bias_terms(x[1], x[2], x[3], p)
    r = m12 / m22
    return float((m11 - r * m12) * f - r * b1 + b0)


def pendulum_acceleration(x: ArrayLike, f: float, p: furuta.FurutaParams) -> float:
    """Pendulum acceleration ``theta1''`` [rad/s^2] when the base accelerates at ``f``."""
    x = np.asarray(x, dtype=float)
    M = furuta.mass_matrix(x[:2], p)
    b = furuta.bias(x[:2], x[2:], p)
    return float(-(b[1] + M[1, 0] * f) / M[1, 1])


def base_acceleration(x: ArrayLike, u: float, p: furuta.FurutaParams) -> float:
    """Base acceleration [rad/s^2] that a motor torque ``u`` [N m] produces (inverse of PFL)."""
    return float(furuta.dynamics(0.0, x, [u], p)[2])
