"""The Lagrangian equations of motion shared by the multi-link models.

A model gives its inertia ``M(q)`` with the partial derivatives ``dM[k] = dM/dq_k``, its
friction and its gravity torques; :func:`accelerations` solves
``M(q) q'' = tau - c(q, q') - friction - gravity`` with the Coriolis and centrifugal torques
``c`` of :func:`christoffel_bias`. (The rotary pendulum's closed form, printed in the paper, is
written out in :mod:`pendulum_sim.core.furuta`.)
"""

import numpy as np


def christoffel_bias(dM: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """Coriolis/centrifugal torques ``sum_jk (dM_ij/dq_k - 1/2 dM_jk/dq_i) dq_j dq_k`` [N m].

    Parameters
    ----------
    dM : ndarray, shape (n, n, n)
        ``dM[k] = dM/dq_k`` [kg m^2/rad].
    dq : ndarray, shape (n,)
        Joint rates [rad/s].
    """
    dM_dq = dM @ dq  # [k, i] = sum_j dM_ij/dq_k dq_j
    # dM/dt dq  minus  1/2 dq^T (dM/dq_i) dq (dM_ij/dq_k is symmetric in i, j).
    return dq @ dM_dq - 0.5 * dM_dq @ dq


def accelerations(M: np.ndarray, dM: np.ndarray, dq: np.ndarray, tau: np.ndarray,
                  friction: np.ndarray, gravity: np.ndarray) -> np.ndarray:
    """Joint accelerations ``q''`` [rad/s^2] of ``M q'' = tau - c(q, q') - friction - gravity``."""
    return np.linalg.solve(M, tau - christoffel_bias(dM, dq) - friction - gravity)
