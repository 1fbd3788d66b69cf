"""TITech rotary double pendulum (Hoshino, Yamakita, Furuta, Sec. III).

A direct-drive motor turns an arm (angle ``theta0`` about the vertical axis); link 1 hangs from
the arm tip on a joint whose axis lies along the arm, and link 2 hangs from the end of link 1 on
a parallel joint, so both links swing in the vertical plane that turns with the arm.

Angles
------
``q = [theta0, theta1, theta2]``. ``theta1`` and ``theta2`` are ABSOLUTE angles of the two links,
both measured in the arm's swing plane from the UPRIGHT vertical (``0`` up, ``pi`` down), the
convention of the single rotary pendulum (:mod:`pendulum_sim.core.furuta`) and the one in which
the paper writes the partial energy of link 2, ``U2 = 1/2 (J2 + m2 l2^2) theta2'^2 +
m2 g l2 (1 + cos theta2)``. The position of the second joint itself (what an encoder on it
reads) is ``theta2 - theta1``; see :func:`relative_angles`. ``JOINT_NAMES`` keep the joint names
for the three rates, but the ``link2_joint`` position published is the absolute ``theta2``.

Geometry (world frame, z up, origin where the motor axis meets the plane of the link pivots):
``e_r = (cos theta0, sin theta0, 0)``, ``e_t = (-sin theta0, cos theta0, 0)``, and the direction
of link ``i`` is ``n_i = sin theta_i e_t + cos theta_i e_z``. Joint 1 is at ``L0 e_r``, joint 2 at
``L0 e_r + L1 n1``, the tip of link 2 at ``L0 e_r + L1 n1 + L2 n2``. The axial offset a real rig
needs between the links (so that link 2 can turn past link 1) is neglected.

Dynamics (Lagrange, full 3-DOF)
-------------------------------
Each link is a rigid axisymmetric body with inertia ``J_i`` about its centre of mass across the
rod and ``Ja_i`` along it; its angular velocity is ``theta0' e_z + theta_i' e_r``, so it
contributes ``J_i sin^2 theta_i + Ja_i cos^2 theta_i`` to the arm inertia (a term the printed
single-pendulum model of seed 000 leaves out). With ``c_i = cos theta_i``, ``s_i = sin theta_i``::

    M00 = J0 + (m1 + m2) L0^2 + (m1 l1^2 + J1) s1^2 + Ja1 c1^2 + m2 (L1 s1 + l2 s2)^2
          + J2 s2^2 + Ja2 c2^2
    M01 = (m1 l1 + m2 L1) L0 c1        M02 = m2 L0 l2 c2
    M11 = J1 + m1 l1^2 + m2 L1^2       M12 = m2 L1 l2 cos(theta1 - theta2)
    M22 = J2 + m2 l2^2
    U   = g (m1 l1 c1 + m2 (L1 c1 + l2 c2))          (zero at pivot height)

``M(q) q'' + c(q, q') + D(q') + G(q) = [u, 0, 0]`` with ``c`` from the Christoffel symbols of
``M`` (so the unforced, frictionless model conserves energy), ``G = dU/dq`` and viscous friction
from the Rayleigh function ``R = 1/2 (d0 theta0'^2 + d1 theta1'^2 + d2 (theta2' - theta1')^2)``:
the second joint's friction acts on the relative rate.

Equilibria (``EQUILIBRIA``, any arm angle): ``DD = [0, pi, pi]``, ``UD = [0, 0, pi]`` (link 1 up,
link 2 down), ``UU = [0, 0, 0]``, ``DU = [0, pi, 0]``, all at rest.
"""

from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import ArrayLike
from pendulum_common.core.spec import (
    Specified,
    document_fields,
    non_negative,
    positive,
)

from pendulum_sim.core.lagrange import accelerations, christoffel_bias

NAME = 'double_furuta'
JOINT_NAMES = ('arm_joint', 'link1_joint', 'link2_joint')
ACTUATED = (0,)

_RHO_AL = 2700.0  # density of aluminium 6061 [kg/m^3]


def rod_properties(length: float, diameter: float, tip_mass: float = 0.0,
                   density: float = _RHO_AL) -> tuple[float, float, float, float]:
    """Mass properties of a solid round rod pinned at one end, with a point mass at the other.

    Parameters
    ----------
    length : float
        Rod length, pivot to far end [m].
    diameter : float
        Rod diameter [m].
    tip_mass : float, optional
        Point mass at the far end (a bearing housing, an encoder) [kg].
    density : float, optional
        Material density [kg/m^3]; aluminium by default.

    Returns
    -------
    m : float
        Total mass [kg].
    l : float
        Pivot to centre of mass [m].
    J : float
        Inertia about the centre of mass, across the rod [kg m^2].
    Ja : float
        Inertia about the rod axis [kg m^2].
    """
    r = 0.5 * diameter
    m_rod = density * math.pi * r * r * length
    m = m_rod + tip_mass
    l = (m_rod * 0.5 * length + tip_mass * length) / m
    # Solid cylinder across its axis about its own centre, then parallel-axis shifts to the
    # common centre of mass; the tip mass is a point.
    J = (m_rod * (3.0 * r * r + length * length) / 12.0 + m_rod * (0.5 * length - l) ** 2
         + tip_mass * (length - l) ** 2)
    Ja = 0.5 * m_rod * r * r
    return m, l, J, Ja


# Link 1: 12 mm aluminium rod, 0.35 m, carrying the second joint at its end (two small ball
# bearings, an encoder and the clamp, lumped as 80 g). Link 2: 10 mm rod, 0.30 m, no tip mass:
# about a third of link 1's mass, so link 2 is "rather less" heavy, as the paper requires.
_M1, _L1C, _J1, _JA1 = rod_properties(0.35, 0.012, tip_mass=0.08)
_M2, _L2C, _J2, _JA2 = rod_properties(0.30, 0.010)


@document_fields
@dataclass(frozen=True)
class DoubleFurutaParams(Specified):
    """Physical parameters of the rotary double pendulum.

    Defaults: the arm of the single rotary pendulum (seed 000, Table 2) and aluminium links
    computed by :func:`rod_properties` (see ``docs/models.md`` for the reasoning). Axial
    inertias may be 0 (the thin-rod limit) and frictions 0 (frictionless); every field is
    validated at construction.
    """

    L0: float = positive(0.408, 'm', 'Arm length, motor axis to joint 1')
    J0: float = positive(1.2305, 'kg m^2', 'Arm (and rotor) inertia about the motor axis')
    L1: float = positive(0.35, 'm', 'Link 1 length, joint 1 to joint 2')
    l1: float = positive(_L1C, 'm', 'Joint 1 to centre of mass of link 1')
    m1: float = positive(_M1, 'kg', 'Mass of link 1')
    J1: float = positive(_J1, 'kg m^2', 'Inertia of link 1 about its centre of mass, across '
                         'the rod')
    Ja1: float = non_negative(_JA1, 'kg m^2', 'Inertia of link 1 about its own axis')
    L2: float = positive(0.30, 'm', 'Link 2 length, joint 2 to tip')
    l2: float = positive(_L2C, 'm', 'Joint 2 to centre of mass of link 2')
    m2: float = positive(_M2, 'kg', 'Mass of link 2')
    J2: float = positive(_J2, 'kg m^2', 'Inertia of link 2 about its centre of mass, across '
                         'the rod')
    Ja2: float = non_negative(_JA2, 'kg m^2', 'Inertia of link 2 about its own axis')
    d0: float = non_negative(2.3214, 'N m s/rad', 'Viscous friction of the arm joint')
    d1: float = non_negative(2.2558e-3, 'N m s/rad', 'Viscous friction of joint 1')
    d2: float = non_negative(1.0e-3, 'N m s/rad', 'Viscous friction of joint 2, on the '
                             "relative rate theta2' - theta1'")
    g: float = positive(9.81, 'm/s^2', 'Gravity')

    @property
    def n_inputs(self) -> int:
        """Number of inputs (the arm motor torque)."""
        return len(ACTUATED)


PARAMETER_SETS = {'titech_aluminium': DoubleFurutaParams()}

EQUILIBRIA = {
    'DD': np.array([0.0, np.pi, np.pi, 0.0, 0.0, 0.0]),
    'UD': np.array([0.0, 0.0, np.pi, 0.0, 0.0, 0.0]),
    'UU': np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
    'DU': np.array([0.0, np.pi, 0.0, 0.0, 0.0, 0.0]),
}


def default_initial_state() -> np.ndarray:
    """Both links hanging at rest (Down-Down), as the rig is at power-on."""
    return EQUILIBRIA['DD'].copy()


def relative_angles(q: ArrayLike) -> np.ndarray:
    """Joint-encoder angles ``[theta0, theta1, theta2 - theta1]`` from the absolute ones [rad]."""
    return np.array([q[0], q[1], q[2] - q[1]])


def absolute_angles(q_rel: ArrayLike) -> np.ndarray:
    """Inverse of :func:`relative_angles` [rad]."""
    return np.array([q_rel[0], q_rel[1], q_rel[2] + q_rel[1]])


def _mass_matrix_and_partials(q, p):
    """``M(q)`` and ``dM/dq_k`` for k = 0, 1, 2 (closed form; ``M`` depends on theta1, theta2)."""
    s1, c1 = math.sin(q[1]), math.cos(q[1])
    s2, c2 = math.sin(q[2]), math.cos(q[2])
    s12, c12 = math.sin(q[1] - q[2]), math.cos(q[1] - q[2])
    k1 = p.m1 * p.l1**2 + p.J1 - p.Ja1  # coefficient of s1^2 beyond the constant Ja1
    k2 = p.J2 - p.Ja2
    h = p.L1 * s1 + p.l2 * s2  # horizontal reach of link 2's centre of mass across the arm
    a1 = (p.m1 * p.l1 + p.m2 * p.L1) * p.L0
    a2 = p.m2 * p.L0 * p.l2
    b = p.m2 * p.L1 * p.l2

    m00 = (p.J0 + (p.m1 + p.m2) * p.L0**2 + p.Ja1 + p.Ja2 + k1 * s1 * s1 + k2 * s2 * s2
           + p.m2 * h * h)
    m01 = a1 * c1
    m02 = a2 * c2
    m11 = p.J1 + p.m1 * p.l1**2 + p.m2 * p.L1**2
    m12 = b * c12
    m22 = p.J2 + p.m2 * p.l2**2
    M = np.array([[m00, m01, m02], [m01, m11, m12], [m02, m12, m22]])

    dM = np.zeros((3, 3, 3))
    d1 = dM[1]
    d1[0, 0] = 2.0 * k1 * s1 * c1 + 2.0 * p.m2 * h * p.L1 * c1
    d1[0, 1] = d1[1, 0] = -a1 * s1
    d1[1, 2] = d1[2, 1] = -b * s12
    d2 = dM[2]
    d2[0, 0] = 2.0 * k2 * s2 * c2 + 2.0 * p.m2 * h * p.l2 * c2
    d2[0, 2] = d2[2, 0] = -a2 * s2
    d2[1, 2] = d2[2, 1] = b * s12
    return M, dM


def mass_matrix(q: ArrayLike, p: DoubleFurutaParams) -> np.ndarray:
    """Joint-space inertia ``M(q)`` (3x3, symmetric positive definite) [kg m^2].

    Parameters
    ----------
    q : array_like
        ``[theta0, theta1, theta2]`` [rad] (a full state is accepted; extra entries ignored).
    p : DoubleFurutaParams

    Returns
    -------
    ndarray, shape (3, 3)
    """
    return _mass_matrix_and_partials(q, p)[0]


def coriolis(q: ArrayLike, dq: ArrayLike, p: DoubleFurutaParams) -> np.ndarray:
    """Coriolis and centrifugal torques ``c(q, dq)`` (no friction) [N m]."""
    M, dM = _mass_matrix_and_partials(q, p)
    return christoffel_bias(dM, np.asarray(dq, dtype=float))


def friction(dq: ArrayLike, p: DoubleFurutaParams) -> np.ndarray:
    """Viscous friction torques ``dR/dq'`` in the absolute coordinates [N m]."""
    rel = dq[2] - dq[1]
    return np.array([p.d0 * dq[0], p.d1 * dq[1] - p.d2 * rel, p.d2 * rel])


def gravity(q: ArrayLike, p: DoubleFurutaParams) -> np.ndarray:
    """Gravity torques ``G(q) = dU/dq`` [N m]."""
    return np.array([
        0.0,
        -p.g * (p.m1 * p.l1 + p.m2 * p.L1) * math.sin(q[1]),
        -p.g * p.m2 * p.l2 * math.sin(q[2]),
    ])


def bias(q: ArrayLike, dq: ArrayLike, p: DoubleFurutaParams) -> np.ndarray:
    """Coriolis/centrifugal plus friction torques ``c(q, dq) + D(dq)`` [N m] (gravity apart)."""
    dq = np.asarray(dq, dtype=float)
    return coriolis(q, dq, p) + friction(dq, p)


def dynamics(t: float, x: ArrayLike, u: ArrayLike, p: DoubleFurutaParams) -> np.ndarray:
    """State derivative of the plant.

    Parameters
    ----------
    t : float
        Time [s] (unused; time-invariant plant).
    x : array_like
        ``[theta0, theta1, theta2, theta0', theta1', theta2']``.
    u : array_like
        ``[arm motor torque]`` [N m].
    p : DoubleFurutaParams

    Returns
    -------
    ndarray, shape (6,)
    """
    x = np.asarray(x, dtype=float)
    q, dq = x[:3], x[3:]
    M, dM = _mass_matrix_and_partials(q, p)
    tau = np.array([float(np.ravel(u)[0]), 0.0, 0.0])
    return np.concatenate((dq, accelerations(M, dM, dq, tau, friction(dq, p), gravity(q, p))))


def potential_energy(q: ArrayLike, p: DoubleFurutaParams) -> float:
    """Gravitational potential energy, zero with both links at pivot height [J]."""
    c1, c2 = math.cos(q[1]), math.cos(q[2])
    return p.g * (p.m1 * p.l1 * c1 + p.m2 * (p.L1 * c1 + p.l2 * c2))


def total_energy(x: ArrayLike, p: DoubleFurutaParams) -> float:
    """Kinetic plus potential energy of arm and links [J]."""
    x = np.asarray(x, dtype=float)
    dq = x[3:]
    return float(0.5 * dq @ mass_matrix(x[:3], p) @ dq + potential_energy(x[:3], p))


def pendulum_energy(x: ArrayLike, p: DoubleFurutaParams) -> float:
    """Energy of the two links with the arm held still, inertias about their pivots [J].

    ``1/2 [theta1', theta2'] M[1:, 1:] [theta1', theta2']^T + U``, i.e. with
    ``J1 + m1 l1^2 + m2 L1^2`` and ``J2 + m2 l2^2`` (not the centre-of-mass inertias) and the
    potential zero at pivot height: ``-g (m1 l1 + m2 (L1 + l2))`` at DD, ``+g (m1 l1 +
    m2 (L1 + l2))`` at UU.
    """
    x = np.asarray(x, dtype=float)
    w = x[4:6]
    return float(0.5 * w @ mass_matrix(x[:3], p)[1:, 1:] @ w + potential_energy(x[:3], p))


def partial_energies(x: ArrayLike, p: DoubleFurutaParams) -> tuple[float, float]:
    """The paper's link energies ``(U1, U2)`` for the energy-control transfers [J].

    ``U1 = 1/2 (J1 + m1 l1^2) theta1'^2 + m1 g l1 (1 + cos theta1)`` (link 1 alone, link 2
    ignored as the paper does for DD -> UD) and ``U2 = 1/2 (J2 + m2 l2^2) theta2'^2 +
    m2 g l2 (1 + cos theta2)`` (Sec. III 2.4). Both are zero hanging at rest, ``2 m_i g l_i``
    upright at rest.
    """
    u1 = 0.5 * (p.J1 + p.m1 * p.l1**2) * x[4] ** 2 + p.m1 * p.g * p.l1 * (1.0 + math.cos(x[1]))
    u2 = 0.5 * (p.J2 + p.m2 * p.l2**2) * x[5] ** 2 + p.m2 * p.g * p.l2 * (1.0 + math.cos(x[2]))
    return float(u1), float(u2)


def joint_positions(q: ArrayLike, p: DoubleFurutaParams) -> np.ndarray:
    """World positions of joint 1, joint 2 and the tip of link 2, shape (3, 3) [m]."""
    c0, s0 = math.cos(q[0]), math.sin(q[0])
    e_r = np.array([c0, s0, 0.0])
    e_t = np.array([-s0, c0, 0.0])
    e_z = np.array([0.0, 0.0, 1.0])
    n1 = math.sin(q[1]) * e_t + math.cos(q[1]) * e_z
    n2 = math.sin(q[2]) * e_t + math.cos(q[2]) * e_z
    j1 = p.L0 * e_r
    j2 = j1 + p.L1 * n1
    return np.array([j1, j2, j2 + p.L2 * n2])


def tip_position(q: ArrayLike, p: DoubleFurutaParams) -> np.ndarray:
    """Tip of link 2, world frame, z up [m]."""
    return joint_positions(q, p)[2]


def linearize_at(x_eq: ArrayLike, p: DoubleFurutaParams) -> tuple[np.ndarray, np.ndarray]:
    """Linearisation ``(A, B)`` of :func:`dynamics` about an equilibrium at zero input.

    Closed form, exact at equilibria: ``A = [[0, I], [-M^-1 dG/dq, -M^-1 dD/dq']]``,
    ``B = [0; M^-1 e_0]`` (the Coriolis terms are quadratic in the rates and drop out).

    Parameters
    ----------
    x_eq : array_like
        An equilibrium state, e.g. ``EQUILIBRIA['UD']``.
    p : DoubleFurutaParams

    Returns
    -------
    A : ndarray, shape (6, 6)
    B : ndarray, shape (6, 1)
    """
    q = np.asarray(x_eq, dtype=float)[:3]
    M = mass_matrix(q, p)
    dG = np.diag([
        0.0,
        -p.g * (p.m1 * p.l1 + p.m2 * p.L1) * math.cos(q[1]),
        -p.g * p.m2 * p.l2 * math.cos(q[2]),
    ])
    D = np.array([[p.d0, 0.0, 0.0], [0.0, p.d1 + p.d2, -p.d2], [0.0, -p.d2, p.d2]])
    Minv = np.linalg.inv(M)
    A = np.zeros((6, 6))
    A[:3, 3:] = np.eye(3)
    A[3:, :3] = -Minv @ dG
    A[3:, 3:] = -Minv @ D
    B = np.zeros((6, 1))
    B[3:, 0] = Minv[:, 0]
    return A, B
