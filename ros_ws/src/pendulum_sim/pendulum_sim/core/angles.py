"""Angle arithmetic shared by the models, the contact sensor and the controllers."""

import math


def wrap(a: float) -> float:
    """Angle ``a`` wrapped to ``[-pi, pi)`` [rad].

    Parameters
    ----------
    a : float
        Any angle [rad].

    Returns
    -------
    float
        ``a + 2 pi k`` for the integer ``k`` that puts it in ``[-pi, pi)``.
    """
    return (a + math.pi) % (2.0 * math.pi) - math.pi
