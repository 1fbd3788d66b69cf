"""Lyapunov regulation of pendulum energy and base position (paper Sec. 3.2, eq. 3-4).

The paper works on the normalised model (eq. 3)

    x1' = x2,  x2' = sin x1 + cos x1 u,  x3' = x4,  x4' = u,

with ``rho1 = x2^2 + 2 cos x1 + c`` (energy error), ``rho2 = x3`` (base position error),
``rho3 = x4`` (base velocity), ``V = k1 rho1^2 + k2 rho2^2 + k3 rho3^2`` and the law

    u = -4 k1 rho1 x2 cos x1 - kp rho2 - 2 k3 rho3,

for which ``dV/dt <= 0`` wherever ``rho2 (rho2 + 8 k2 / kp^2 rho3) <= 0``. Elsewhere the switching
law ``u = -kp rho2 - kd rho3`` drives ``(rho2, rho3)`` to the line ``sigma = k rho2 + rho3 = 0``,
``k (kd - k) / kp = 1``, which needs ``0 < 2 sqrt(kp) < kd``.

Mapping to the rotary pendulum (:class:`Scaling`). Under partial feedback linearisation the
pendulum obeys ``m22 theta1'' = m1 g l1 sin theta1 - m1 L0 l1 cos theta1 f (+ small terms)``.
With the time scale ``tau = omega0 t``, ``omega0^2 = m1 g l1 / m22``, this IS eq. 3 with

    x1 = theta1,  x2 = theta1' / omega0,  u = -L0 f / g,
    x3 = -beta theta0,  x4 = -beta theta0' / omega0,  beta = m1 L0 l1 / m22,

and then ``rho1 = 2 (E - E_ref) / (m1 g l1)`` with ``E`` the pendulum energy about its pivot.
Base gains come out in real units as ``f = -omega0^2 kp e - omega0 kd e'`` for a base error ``e``,
so ``kp`` and ``kd`` are dimensionless and the same numbers as in the paper's analysis. The small
terms neglected above (centrifugal coupling of the base rate, pendulum friction) are handled by
the PFL in torque, not by the Lyapunov argument.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike
from pendulum_common.core.spec import Specified, document_fields, positive

if TYPE_CHECKING:
    from pendulum_sim.core.furuta import FurutaParams


@document_fields
@dataclass(frozen=True)
class RegulationGains(Specified):
    """Gains of the normalised regulation law (all dimensionless), ``0 < 2 sqrt(kp) < kd``."""

    k1: float = positive(0.005, '', 'Weight of V on the energy error')
    k2: float = positive(100.0, '', 'Weight of V on the base position error')
    k3: float = positive(2.5, '', 'Weight of V on the base velocity')
    kp: float = positive(4.0, '', 'Position gain')
    kd: float = positive(5.0, '', 'Velocity gain')

    def __post_init__(self):
        super().__post_init__()
        check_gain_condition(self.kp, self.kd)

    @property
    def k(self) -> float:
        """Slope of the switching line ``sigma = k rho2 + rho3`` (see :func:`switching_slope`)."""
        return switching_slope(self.kp, self.kd)


def check_gain_condition(kp: float, kd: float) -> None:
    """Raise ``ValueError`` unless ``0 < 2 sqrt(kp) < kd``."""
    if not (kp > 0.0 and 2.0 * math.sqrt(kp) < kd):
        raise ValueError(
            f'regulation gains need 0 < 2*sqrt(kp) < kd, got kp={kp!r}, kd={kd!r}'
        )


def switching_slope(kp: float, kd: float) -> float:
    """Slope ``k`` of the switching line solving ``k (kd - k) / kp = 1``.

    Both roots ``(kd -+ sqrt(kd^2 - 4 kp)) / 2`` are closed-loop eigen-directions of the PD law;
    the smaller (slow) root is returned because trajectories of the overdamped loop approach
    the origin along it, so the line is reached and followed rather than crossed.
    """
    check_gain_condition(kp, kd)
    return 0.5 * (kd - math.sqrt(kd * kd - 4.0 * kp))


def lyapunov_value(rho: Sequence[float], gains: RegulationGains) -> float:
    """``V = k1 rho1^2 + k2 rho2^2 + k3 rho3^2``."""
    r1, r2, r3 = rho
    return gains.k1 * r1 * r1 + gains.k2 * r2 * r2 + gains.k3 * r3 * r3


def lyapunov_rate(x: Sequence[float], u: float, gains: RegulationGains, c: float) -> float:
    """``dV/dt`` along eq. 3 for input ``u`` (normalised state ``x = [x1, x2, x3, x4]``).

    ``rho2 = x3`` and ``rho3 = x4``; ``c`` is the energy offset in ``rho1``.
    """
    x1, x2, x3, x4 = x
    rho1 = x2 * x2 + 2.0 * math.cos(x1) + c
    return (4.0 * gains.k1 * rho1 * x2 * math.cos(x1) + 2.0 * gains.k3 * x4) * u + (
        2.0 * gains.k2 * x3 * x4
    )


def in_decrease_region(rho2: float, rho3: float, gains: RegulationGains) -> bool:
    """Whether the second term of eq. 4 is non-positive: ``rho2 (rho2 + 8 k2/kp^2 rho3) <= 0``."""
    return rho2 * (rho2 + 8.0 * gains.k2 / gains.kp**2 * rho3) <= 0.0


def lyapunov_control(rho1: float, rho2: float, rho3: float, x1: float, x2: float,
                     gains: RegulationGains) -> float:
    """``u = -4 k1 rho1 x2 cos x1 - kp rho2 - 2 k3 rho3`` (normalised)."""
    return (
        -4.0 * gains.k1 * rho1 * x2 * math.cos(x1) - gains.kp * rho2 - 2.0 * gains.k3 * rho3
    )


def switching_control(rho2: float, rho3: float, gains: RegulationGains) -> float:
    """``u = -kp rho2 - kd rho3`` (normalised)."""
    return -gains.kp * rho2 - gains.kd * rho3


def sigma(rho2: float, rho3: float, gains: RegulationGains) -> float:
    """Switching function ``sigma = k rho2 + rho3``."""
    return gains.k * rho2 + rho3


def regulate(rho: Sequence[float], x1: float, x2: float,
             gains: RegulationGains) -> tuple[float, str]:
    """The combined law: Lyapunov law in the decrease region, switching law outside.

    Returns
    -------
    u : float
        Normalised input.
    mode : str
        ``'lyapunov'`` or ``'switching'``.
    """
    rho1, rho2, rho3 = rho
    if in_decrease_region(rho2, rho3, gains):
        return lyapunov_control(rho1, rho2, rho3, x1, x2, gains), 'lyapunov'
    return switching_control(rho2, rho3, gains), 'switching'


def normalised_dynamics(t: float, x: Sequence[float], u: ArrayLike,
                        params: object = None) -> np.ndarray:
    """Eq. 3 of the paper as ``f(t, x, u, params)`` (``params`` unused)."""
    x1, x2, _, x4 = x
    uu = float(np.ravel(u)[0])
    return np.array([x2, math.sin(x1) + math.cos(x1) * uu, x4, uu])


@dataclass(frozen=True)
class Scaling:
    """Map between the rotary pendulum and the paper's normalised model (see module doc).

    Attributes
    ----------
    omega0 : float
        ``sqrt(m1 g l1 / m22)``, the time scale [rad/s].
    beta : float
        ``m1 L0 l1 / m22``, the base-to-``x3`` scale.
    energy_unit : float
        ``m1 g l1`` [J]; ``rho1 = 2 (E - E_ref) / energy_unit``.
    accel_unit : float
        ``g / L0`` [rad/s^2]; ``f = -accel_unit * u``.
    """

    omega0: float
    beta: float
    energy_unit: float
    accel_unit: float

    @classmethod
    def from_model(cls, p: FurutaParams) -> Scaling:
        """Build from :class:`pendulum_sim.core.furuta.FurutaParams`."""
        m22 = p.J1 + p.m1 * p.l1**2
        mgl = p.m1 * p.g * p.l1
        return cls(
            omega0=math.sqrt(mgl / m22),
            beta=p.m1 * p.L0 * p.l1 / m22,
            energy_unit=mgl,
            accel_unit=p.g / p.L0,
        )

    def rho(self, E: float, E_ref: float, base_error: float,
            base_rate_error: float) -> tuple[float, float, float]:
        """Normalised ``(rho1, rho2, rho3)`` from energies [J] and base errors [rad, rad/s]."""
        return (
            2.0 * (E - E_ref) / self.energy_unit,
            -self.beta * base_error,
            -self.beta * base_rate_error / self.omega0,
        )

    def x2(self, dtheta1: float) -> float:
        """Normalised pendulum rate."""
        return dtheta1 / self.omega0

    def base_acceleration(self, u: float) -> float:
        """Base acceleration [rad/s^2] for the normalised input ``u``."""
        return -self.accel_unit * u

    def normalised_input(self, f: float) -> float:
        """Normalised input for the base acceleration ``f`` [rad/s^2]."""
        return -f / self.accel_unit
