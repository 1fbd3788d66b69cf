"""Spherical inverted pendulum on a 2-DOF SCARA arm (Hoshino, Yamakita, Furuta, Sec. II).

Kinematics
----------
Denavit-Hartenberg (standard convention, ``A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``),
Table 1 of the paper as reconstructed in ``docs/models.md``:

====  =====  =====  ========  ========
 i     a_i    d_i   alpha_i   theta_i
====  =====  =====  ========  ========
 1     a1     0      0         theta1    SCARA shoulder, vertical axis
 2     a2     0      pi/2      theta2    SCARA elbow, vertical axis
 3     0      0     -pi/2      theta3    pendulum joint, horizontal, across link 2
 4     l      0      0         theta4    pendulum joint, perpendicular to joint 3
====  =====  =====  ========  ========

Frame 0 is the world frame (z up, origin on the shoulder axis at the height of the arm, where
all ``d_i = 0`` put the pendulum pivot too). The pendulum's two joint axes intersect at the tip
of link 2 (``a3 = epsilon = 0``): a Cardan (universal) joint, the two angles of a spherical
pendulum. With ``phi = theta1 + theta2`` the heading of link 2, ``h = (cos phi, sin phi, 0)``
and ``w = (-sin phi, cos phi, 0)``, the pendulum points along::

    n = cos theta3 cos theta4 h + sin theta4 w + sin theta3 cos theta4 e_z

so the paper's operating point ``theta = [0, pi/2, pi/2, 0]`` (elbow square, pendulum upright)
is upright, and ``theta3 = -pi/2, theta4 = 0`` hangs. At the upright point joint 3 turns about
the world ``+x`` axis and joint 4 about ``-y``. The parametrisation is singular (gimbal lock)
for ``cos theta4 = 0``, the pendulum lying horizontal across link 2.

Dynamics
--------
Eq. (1), ``M(theta) theta'' + C(theta, theta') + V theta' + F(theta') + G(theta) = [tau1, tau2,
0, 0]``, derived by Lagrange. Link 1 enters only through ``J1`` (inertia about the shoulder,
everything it carries included); link 2 through ``m2``, its centre of mass ``lc2`` from the elbow
and ``J2`` about the elbow; the pendulum (a rod) through ``mp``, ``lp``, ``Jp`` about its bottom
across the rod and ``Jpa`` about its own axis. The kinetic energy is written in the rates
``u = [theta1', phi', theta3', theta4']`` as ``T = 1/2 u^T N u`` (see :func:`_n_matrix`) and
``M = T_u^T N T_u``. ``C`` comes from the Christoffel symbols (energy-conserving), ``V`` is
viscous joint friction and ``F`` optional smoothed Coulomb friction in the SCARA joints,
``F_i = Fc_i tanh(theta_i' / v_coulomb)``, which the paper blames for the low-frequency
oscillation of its Fig. 6. The potential is ``U = mp g lp sin theta3 cos theta4``.

Outputs (eq. 3): the two SCARA angles and the workspace position of the pendulum top
(:func:`outputs`, :func:`tip_position`).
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

NAME = 'spherical_scara'
JOINT_NAMES = ('scara_shoulder_joint', 'scara_elbow_joint', 'pendulum_x_joint',
               'pendulum_y_joint')
ACTUATED = (0, 1)

# DH table (a, d, alpha) per joint; the theta_i are the joint variables. A string names the
# parameter lengths a1, a2 and l, filled from the parameters.
DH_TABLE = (
    ('a1', 0.0, 0.0),
    ('a2', 0.0, math.pi / 2),
    (0.0, 0.0, -math.pi / 2),
    ('l', 0.0, 0.0),
)

# u = T_U @ theta': the rates in which the kinetic energy is simplest (phi = theta1 + theta2).
_T_U = np.array([[1.0, 0.0, 0.0, 0.0], [1.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0],
                 [0.0, 0.0, 0.0, 1.0]])


def _default_values():
    """The default parameter set, computed from the assumed hardware (docs/models.md)."""
    rho = 2700.0  # aluminium [kg/m^3]
    a1, a2 = 0.35, 0.30
    # Link 1: 40 x 20 mm aluminium bar about the shoulder, plus the elbow direct-drive motor
    # (3.5 kg, a 60 mm radius housing) carried at its end, plus the shoulder rotor.
    m_bar1 = rho * 0.040 * 0.020 * a1
    m_motor, r_motor = 3.5, 0.06
    J1 = (m_bar1 * (a1**2 / 3.0 + 0.040**2 / 12.0) + m_motor * (a1**2 + 0.5 * r_motor**2)
          + 0.01)
    # Link 2: 30 x 15 mm bar, the elbow rotor and hub (0.3 kg at the axis, 0.004 kg m^2) and
    # the pendulum's Cardan block (80 g) at its end.
    m_bar2, m_hub, J_hub, m_cardan = rho * 0.030 * 0.015 * a2, 0.3, 0.004, 0.08
    m2 = m_bar2 + m_hub + m_cardan
    lc2 = (m_bar2 * 0.5 * a2 + m_cardan * a2) / m2
    J2 = m_bar2 * (a2**2 / 3.0 + 0.030**2 / 12.0) + J_hub + m_cardan * a2**2
    # Pendulum: solid aluminium rod, 10 mm diameter, 0.5 m.
    l, r = 0.5, 0.005
    mp = rho * math.pi * r * r * l
    return {
        'a1': a1, 'a2': a2, 'J1': J1, 'm2': m2, 'lc2': lc2, 'J2': J2,
        'mp': mp, 'l': l, 'lp': 0.5 * l, 'Jp': mp * (l * l / 3.0 + r * r / 4.0),
        'Jpa': 0.5 * mp * r * r,
    }


_D = _default_values()


@document_fields
@dataclass(frozen=True)
class SphericalScaraParams(Specified):
    """Physical parameters of the SCARA arm and spherical pendulum (paper's Table 2 symbols).

    The paper gives no numbers; the defaults describe a plausible rig (``docs/models.md``).
    The mass of link 1 (``m1`` of the paper) is not a parameter: link 1 turns in the horizontal
    plane about a fixed axis, so only its inertia ``J1`` about that axis enters the dynamics.
    ``Jpa = 0`` is the thin-rod limit that the paper's ``M0`` assumes; a fixed-step integrator
    needs ``dt`` below about ``2.5 v_coulomb J_min / Fc``. Every field is validated at
    construction.
    """

    a1: float = positive(_D['a1'], 'm', 'Length of SCARA link 1, joint axis to joint axis')
    a2: float = positive(_D['a2'], 'm', 'Length of SCARA link 2, joint axis to joint axis')
    J1: float = positive(_D['J1'], 'kg m^2', 'Inertia of link 1 and everything it carries '
                         'about the shoulder axis')
    m2: float = positive(_D['m2'], 'kg', 'Mass of link 2')
    lc2: float = positive(_D['lc2'], 'm', 'Elbow axis to the centre of mass of link 2')
    J2: float = positive(_D['J2'], 'kg m^2', 'Inertia of link 2 about the elbow axis')
    mp: float = positive(_D['mp'], 'kg', 'Pendulum mass')
    l: float = positive(_D['l'], 'm', 'Pendulum length, pivot to top (the marker the camera '
                        'sees)')
    lp: float = positive(_D['lp'], 'm', 'Pivot to pendulum centre of mass (l / 2 for a '
                         'uniform rod)')
    Jp: float = positive(_D['Jp'], 'kg m^2', 'Pendulum inertia about its bottom, across the rod')
    Jpa: float = non_negative(_D['Jpa'], 'kg m^2', 'Pendulum inertia about its own axis')
    V1: float = non_negative(0.15, 'N m s/rad', 'Viscous friction of the shoulder')
    V2: float = non_negative(0.08, 'N m s/rad', 'Viscous friction of the elbow')
    Vp: float = non_negative(0.0, 'N m s/rad', "Viscous friction of each pendulum joint (0 in "
                             "the paper's eq. 2)")
    Fc1: float = non_negative(0.0, 'N m', 'Coulomb (dry) friction torque of the shoulder '
                              '(0: off)')
    Fc2: float = non_negative(0.0, 'N m', 'Coulomb (dry) friction torque of the elbow (0: off)')
    v_coulomb: float = positive(0.01, 'rad/s', 'Velocity scale of the tanh smoothing of the '
                                'Coulomb friction')
    g: float = positive(9.81, 'm/s^2', 'Gravity')

    @property
    def n_inputs(self) -> int:
        """Number of inputs (the shoulder and elbow torques)."""
        return len(ACTUATED)


PARAMETER_SETS = {
    'aluminium_rod': SphericalScaraParams(),
    # The same rig with dry friction in the direct-drive joints, to reproduce the persistent
    # low-frequency oscillation of the paper's Fig. 6.
    'aluminium_rod_dry_friction': SphericalScaraParams(Fc1=0.1, Fc2=0.05),
}

THETA0 = np.array([0.0, math.pi / 2, math.pi / 2, 0.0])  # the paper's upright operating point

EQUILIBRIA = {
    'upright': np.concatenate((THETA0, np.zeros(4))),
    'hanging': np.array([0.0, math.pi / 2, -math.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0]),
}


def default_initial_state() -> np.ndarray:
    """Upright at rest with a small tilt (0.02 rad, -0.01 rad): the rod placed by hand."""
    x = EQUILIBRIA['upright'].copy()
    x[2] += 0.02
    x[3] -= 0.01
    return x


def dh_transform(a: float, d: float, alpha: float, theta: float) -> np.ndarray:
    """Homogeneous transform of one standard DH row, ``Rz(theta) Tz(d) Tx(a) Rx(alpha)``."""
    ct, st = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    return np.array([
        [ct, -st * ca, st * sa, a * ct],
        [st, ct * ca, -ct * sa, a * st],
        [0.0, sa, ca, d],
        [0.0, 0.0, 0.0, 1.0],
    ])


def forward_kinematics(q: ArrayLike, p: SphericalScaraParams) -> np.ndarray:
    """Frames ``T_0^i`` (i = 1..4) of the DH chain, shape (4, 4, 4).

    ``T[3][:3, 3]`` is the pendulum top, ``T[3][:3, 0]`` the pendulum direction ``n``.
    """
    T = np.eye(4)
    out = np.empty((4, 4, 4))
    for i, (a, d, alpha) in enumerate(DH_TABLE):
        a = getattr(p, a) if isinstance(a, str) else a
        T = T @ dh_transform(a, d, alpha, q[i])
        out[i] = T
    return out


def pendulum_pivot(q: ArrayLike, p: SphericalScaraParams) -> np.ndarray:
    """The Cardan joint at the end of link 2, world frame [m]."""
    phi = q[0] + q[1]
    return np.array([p.a1 * math.cos(q[0]) + p.a2 * math.cos(phi),
                     p.a1 * math.sin(q[0]) + p.a2 * math.sin(phi), 0.0])


def pendulum_direction(q: ArrayLike) -> np.ndarray:
    """Unit vector from the pendulum pivot to its top, world frame."""
    phi = q[0] + q[1]
    c3, s3, c4, s4 = math.cos(q[2]), math.sin(q[2]), math.cos(q[3]), math.sin(q[3])
    cp, sp = math.cos(phi), math.sin(phi)
    return np.array([c3 * c4 * cp - s4 * sp, c3 * c4 * sp + s4 * cp, s3 * c4])


def tip_position(q: ArrayLike, p: SphericalScaraParams) -> np.ndarray:
    """Top of the pendulum (the camera's marker), world frame, z up [m]."""
    return pendulum_pivot(q, p) + p.l * pendulum_direction(q)


def outputs(x: ArrayLike, p: SphericalScaraParams) -> np.ndarray:
    """Measurements of eq. (3): ``[theta1, theta2, x_t, y_t]`` (rad, rad, m, m)."""
    x = np.asarray(x, dtype=float)
    tip = tip_position(x[:4], p)
    return np.array([x[0], x[1], tip[0], tip[1]])


def output_matrix(p: SphericalScaraParams) -> np.ndarray:
    """Linearised eq. (3) at the upright point: ``y - y0 = C [x; x']``, shape (4, 8).

    Derived: ``x_t = -a2 x1 - a2 x2 - l x4``, ``y_t = a1 x1 - l x3`` (see ``docs/models.md``
    for how this differs from the printed matrix).
    """
    C = np.zeros((4, 8))
    C[0, 0] = C[1, 1] = 1.0
    C[2, :4] = [-p.a2, -p.a2, 0.0, -p.l]
    C[3, :4] = [p.a1, 0.0, -p.l, 0.0]
    return C


def _n_matrix(q, p):
    """Kinetic-energy matrix ``N`` in ``u = [theta1', phi', theta3', theta4']`` and ``dN/dq_k``.

    ``N`` depends on theta2, theta3, theta4 only; returns ``N`` (4x4) and ``dN`` (4 x 4x4)
    with ``dN[k] = dN/dq_k``.
    """
    C2, S2 = math.cos(q[1]), math.sin(q[1])
    c3, s3 = math.cos(q[2]), math.sin(q[2])
    c4, s4 = math.cos(q[3]), math.sin(q[3])
    a1, a2, lp, mp = p.a1, p.a2, p.lp, p.mp
    Jp, Jpa = p.Jp, p.Jpa
    dJ = Jp - Jpa
    k = p.m2 * a1 * p.lc2 + mp * a1 * a2  # elbow coupling of link 2 and the pendulum pivot
    e = mp * lp * a1
    f = mp * lp * a2

    n01 = k * C2 + e * (C2 * c3 * c4 - S2 * s4)
    n02 = -e * S2 * s3 * c4
    n03 = e * (C2 * c4 - S2 * c3 * s4)
    n11 = (p.J2 + mp * a2 * a2 + 2.0 * f * c3 * c4 + Jp * (s4 * s4 + c3 * c3 * c4 * c4)
           + Jpa * s3 * s3 * c4 * c4)
    n12 = dJ * s3 * s4 * c4
    n13 = f * c4 + Jp * c3
    n22 = Jp * c4 * c4 + Jpa * s4 * s4
    N = _sym(p.J1 + (p.m2 + mp) * a1 * a1, n01, n02, n03, n11, n12, n13, n22, 0.0, Jp)

    d_theta2 = _sym(0.0, -k * S2 - e * (S2 * c3 * c4 + C2 * s4), -e * C2 * s3 * c4,
                    -e * (S2 * c4 + C2 * c3 * s4), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    d_theta3 = _sym(0.0, -e * C2 * s3 * c4, -e * S2 * c3 * c4, e * S2 * s3 * s4,
                    -2.0 * f * s3 * c4 - 2.0 * dJ * s3 * c3 * c4 * c4, dJ * c3 * s4 * c4,
                    -Jp * s3, 0.0, 0.0, 0.0)
    d_theta4 = _sym(0.0, -e * (C2 * c3 * s4 + S2 * c4), e * S2 * s3 * s4,
                    -e * (C2 * s4 + S2 * c3 * c4),
                    -2.0 * f * c3 * s4 + 2.0 * dJ * s3 * s3 * s4 * c4,
                    dJ * s3 * (c4 * c4 - s4 * s4), -f * s4, -2.0 * dJ * s4 * c4, 0.0, 0.0)
    dN = np.array([np.zeros((4, 4)), d_theta2, d_theta3, d_theta4])
    return N, dN


def _sym(n00, n01, n02, n03, n11, n12, n13, n22, n23, n33):
    """Symmetric 4x4 array from its upper triangle."""
    return np.array([[n00, n01, n02, n03], [n01, n11, n12, n13], [n02, n12, n22, n23],
                     [n03, n13, n23, n33]])


def _mass_matrix_and_partials(q, p):
    N, dN = _n_matrix(q, p)
    S = np.concatenate((N[None], dN))
    # M = T_U^T N T_U with phi' = theta1' + theta2': add column 1 to column 0, then row 1 to
    # row 0 (the same for every partial); cheaper than two 4x4 products per matrix.
    S[:, :, 0] += S[:, :, 1]
    S[:, 0, :] += S[:, 1, :]
    return S[0], S[1:]


def mass_matrix(q: ArrayLike, p: SphericalScaraParams) -> np.ndarray:
    """Joint-space inertia ``M(theta)`` (4x4, symmetric positive definite) [kg m^2].

    Parameters
    ----------
    q : array_like
        ``[theta1, theta2, theta3, theta4]`` [rad] (a full state is accepted).
    p : SphericalScaraParams

    Returns
    -------
    ndarray, shape (4, 4)
    """
    return _mass_matrix_and_partials(q, p)[0]


def coriolis(q: ArrayLike, dq: ArrayLike, p: SphericalScaraParams) -> np.ndarray:
    """Coriolis and centrifugal torques ``C(theta, theta')`` of eq. (1) [N m]."""
    M, dM = _mass_matrix_and_partials(q, p)
    return christoffel_bias(dM, np.asarray(dq, dtype=float))


def friction(dq: ArrayLike, p: SphericalScaraParams) -> np.ndarray:
    """Joint friction ``V theta' + F(theta')``: viscous everywhere, smoothed Coulomb in the SCARA.

    The ``tanh`` replaces ``sign`` so that the right-hand side stays smooth for the
    integrator; it departs from true stiction below about ``v_coulomb``.
    """
    return np.array([
        p.V1 * dq[0] + p.Fc1 * math.tanh(dq[0] / p.v_coulomb),
        p.V2 * dq[1] + p.Fc2 * math.tanh(dq[1] / p.v_coulomb),
        p.Vp * dq[2],
        p.Vp * dq[3],
    ])


def gravity(q: ArrayLike, p: SphericalScaraParams) -> np.ndarray:
    """Gravity torques ``G(theta) = dU/dtheta``, ``U = mp g lp sin theta3 cos theta4`` [N m]."""
    w = p.mp * p.g * p.lp
    return np.array([0.0, 0.0, w * math.cos(q[2]) * math.cos(q[3]),
                     -w * math.sin(q[2]) * math.sin(q[3])])


def bias(q: ArrayLike, dq: ArrayLike, p: SphericalScaraParams) -> np.ndarray:
    """Coriolis/centrifugal plus friction torques ``C + V theta' + F`` [N m] (gravity apart)."""
    dq = np.asarray(dq, dtype=float)
    return coriolis(q, dq, p) + friction(dq, p)


def dynamics(t: float, x: ArrayLike, u: ArrayLike, p: SphericalScaraParams) -> np.ndarray:
    """State derivative of the plant, eq. (1).

    Parameters
    ----------
    t : float
        Time [s] (unused; time-invariant plant).
    x : array_like
        ``[theta1..theta4, theta1'..theta4']``.
    u : array_like
        ``[tau1, tau2]``, shoulder and elbow torques [N m].
    p : SphericalScaraParams

    Returns
    -------
    ndarray, shape (8,)
    """
    x = np.asarray(x, dtype=float)
    q, dq = x[:4], x[4:]
    u = np.ravel(u)
    M, dM = _mass_matrix_and_partials(q, p)
    tau = np.array([float(u[0]), float(u[1]), 0.0, 0.0])
    return np.concatenate((dq, accelerations(M, dM, dq, tau, friction(dq, p), gravity(q, p))))


def potential_energy(q: ArrayLike, p: SphericalScaraParams) -> float:
    """Gravitational potential energy, zero with the pendulum's centre at pivot height [J]."""
    return p.mp * p.g * p.lp * math.sin(q[2]) * math.cos(q[3])


def total_energy(x: ArrayLike, p: SphericalScaraParams) -> float:
    """Kinetic plus potential energy of arm and pendulum [J]."""
    x = np.asarray(x, dtype=float)
    dq = x[4:]
    return float(0.5 * dq @ mass_matrix(x[:4], p) @ dq + potential_energy(x[:4], p))


def pendulum_energy(x: ArrayLike, p: SphericalScaraParams) -> float:
    """Energy of the pendulum with the arm held still, inertia about its bottom [J].

    ``1/2 [theta3', theta4'] M[2:, 2:] [theta3', theta4']^T + mp g lp n_z``: the block of ``M``
    carries ``Jp`` about the pivot (not about the centre of mass). ``+mp g lp`` upright at rest,
    ``-mp g lp`` hanging.
    """
    x = np.asarray(x, dtype=float)
    w = x[6:8]
    return float(0.5 * w @ mass_matrix(x[:4], p)[2:, 2:] @ w + potential_energy(x[:4], p))


def linearized_matrices(p: SphericalScaraParams,
                        q0: ArrayLike = THETA0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(M0, V0, G0)`` of eq. (2): inertia, viscous friction and gravity stiffness at ``q0``.

    ``G0 = dG/dtheta``; the Coulomb friction is left out (its smoothed slope at zero velocity,
    ``Fc / v_coulomb``, is an artefact of the smoothing, not a damping a design should count on).
    """
    q0 = np.asarray(q0, dtype=float)
    c3, s3, c4, s4 = math.cos(q0[2]), math.sin(q0[2]), math.cos(q0[3]), math.sin(q0[3])
    w = p.mp * p.g * p.lp
    G0 = np.zeros((4, 4))
    G0[2, 2] = -w * s3 * c4
    G0[2, 3] = G0[3, 2] = -w * c3 * s4
    G0[3, 3] = -w * s3 * c4
    V0 = np.diag([p.V1, p.V2, p.Vp, p.Vp])
    return mass_matrix(q0, p), V0, G0


def linearize_at(x_eq: ArrayLike, p: SphericalScaraParams) -> tuple[np.ndarray, np.ndarray]:
    """Linearisation ``(A, B)`` about an equilibrium at zero input, in the form of eq. (2).

    ``A = [[0, I], [-M0^-1 G0, -M0^-1 V0]]``, ``B = [0; M0^-1 [I2; 0]]``.

    Parameters
    ----------
    x_eq : array_like
        An equilibrium state, e.g. ``EQUILIBRIA['upright']``.
    p : SphericalScaraParams

    Returns
    -------
    A : ndarray, shape (8, 8)
    B : ndarray, shape (8, 2)
    """
    M0, V0, G0 = linearized_matrices(p, np.asarray(x_eq, dtype=float)[:4])
    Minv = np.linalg.inv(M0)
    A = np.zeros((8, 8))
    A[:4, 4:] = np.eye(4)
    A[4:, :4] = -Minv @ G0
    A[4:, 4:] = -Minv @ V0
    B = np.zeros((8, 2))
    B[4:, :] = Minv[:, :2]
    return A, B
