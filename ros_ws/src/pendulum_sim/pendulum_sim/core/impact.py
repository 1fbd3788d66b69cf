"""Impulsive club-head / ball collision for a pendulum whose head strikes a ball at rest.

The collision is short (about 0.5 ms for a golf ball) compared with the pendulum's motion, so it
is an impulse: joint positions do not change, joint velocities jump by
``dq' = -M(q)^-1 J(q)^T P`` where ``P`` is the impulse the head gives the ball (world frame) and
``J`` is the head Jacobian. Gravity, friction and the motor torque are finite and do nothing
during the impulse.

Face and contact frame
    The club face is fixed on the pendulum. Its normal ``n`` is the direction of the swing
    (``t = sign(theta1') dp/dtheta1 / |dp/dtheta1|``, perpendicular to the rod) tilted by the loft
    ``lam`` toward the pivot side, i.e. upward when the pendulum hangs:
    ``n = cos(lam) t - sin(lam) u`` with ``u`` the unit vector pivot -> head. ``t1`` is the
    in-face direction toward the head's sole, ``sin(lam) t + cos(lam) u``, and ``t2 = n x t1``
    (out of the swing plane). The ball touches the face at the head point (distance ``L1``): the
    head's size and the face's offset from that point are neglected.

Effective mass
    ``W = G^T J M^-1 J^T G`` with ``G = [n, t1, t2]`` is the head's compliance (inverse inertia)
    at the contact point in the contact frame. ``M_eff = 1 / W[0, 0] = 1 / (n^T J M^-1 J^T n)``
    is the mass the ball sees along the normal.

Coefficient of restitution
    Penner (2001): ``e = 0.86 - 0.0029 v_n`` with ``v_n`` the normal approach speed
    (``v_c cos(loft)`` in his notation) [m/s], clipped to [0, 1]; or a fixed value.

Impulse (``head='pinned'``, the default)
    The head is rigidly fixed to a rod pinned at its pivot. Newton's restitution along the
    normal and Penner's gripping condition (the ball rolls off the face: no tangential slip at
    separation) give the linear system ``(W + B) P_c = [(1 + e) u_n, u_t1, u_t2]`` with ``u`` the
    head's contact velocity and ``B = diag(1/m, 1/m + r^2/I, 1/m + r^2/I)`` the ball's compliance
    at its surface. The tangential impulse therefore acts on the pendulum too, through ``J^T``;
    but the rod is pinned, so the head is almost rigid along the rod (the pivot takes that
    load, as the bearings of the rig do) and the tangential impulse, mostly along the rod at
    small loft, barely changes the joint rates. With a diagonal ``W = I/M`` (a free head of mass
    ``M``) the system reduces exactly to Penner's relations
    ``v_n = (1 + e) v_c cos(lam) / (1 + m/M)``, ``v_t = v_c sin(lam) / (1 + m/M + m r^2/I)``,
    ``omega = m v_t r / I``.

Impulse (``head='free'``)
    Penner's relations verbatim with ``M = M_eff``: the ball's outcome of a free head of mass
    ``M_eff`` in every direction. The same impulse is then passed to the joints through ``J^T``.
    Kept for comparison: it gives the ball a little less spin than the pinned rod (the free head
    recoils tangentially, the pinned one cannot).

A finite ``friction`` coefficient caps the tangential impulse at ``mu`` times the normal one
(sliding); ``None`` is Penner's unlimited grip, which a golf face gives at lofts below ~40 deg.
"""

from dataclasses import dataclass, replace
import math
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from pendulum_sim.core import furuta
from pendulum_sim.core.ball import Ball

DEFAULT_LOFT = math.radians(12.0)  # the paper's assumed loft (Sec. 4)
PENNER_COR = (0.86, 0.0029)  # e = a - b * v_n [-, s/m]
HEAD_MODES = ('pinned', 'free')


def penner_cor(normal_speed: float) -> float:
    """Penner's (2001) speed-dependent coefficient of restitution, clipped to [0, 1].

    Parameters
    ----------
    normal_speed : float
        Normal approach speed of the face on the ball [m/s].

    Returns
    -------
    float
    """
    a, b = PENNER_COR
    return float(min(1.0, max(0.0, a - b * normal_speed)))


@dataclass(frozen=True)
class ImpactResult:
    """Outcome of :func:`apply_impact`.

    Attributes
    ----------
    pre_state, post_state : ndarray, shape (4,)
        ``[theta0, theta1, theta0', theta1']`` just before and just after the impulse.
    head_speed : float
        Head speed just before impact [m/s].
    ball_speed : float
        Ball launch speed [m/s].
    launch_angle : float
        Launch angle above the horizontal [rad].
    spin : float
        Backspin [rad/s] (the component about the horizontal axis that makes Magnus lift).
    effective_mass : float
        Head mass along the face normal, ``1 / (n^T J M^-1 J^T n)`` [kg].
    cor : float
        Coefficient of restitution used.
    impulse : ndarray, shape (3,)
        Impulse of the head on the ball, world frame [N s].
    normal_impulse, tangential_impulse : float
        Its components along ``n`` and along the face (magnitude) [N s].
    ball_velocity : ndarray, shape (3,)
        Ball velocity, world frame [m/s].
    spin_vector : ndarray, shape (3,)
        Ball angular velocity, world frame [rad/s].
    face_normal : ndarray, shape (3,)
        ``n``, world frame.
    kinetic_energy_pre, kinetic_energy_post, ball_energy : float
        Pendulum kinetic energy before and after, ball kinetic energy (translation + spin) [J].
    """

    pre_state: np.ndarray
    post_state: np.ndarray
    head_speed: float
    ball_speed: float
    launch_angle: float
    spin: float
    effective_mass: float
    cor: float
    impulse: np.ndarray
    normal_impulse: float
    tangential_impulse: float
    ball_velocity: np.ndarray
    spin_vector: np.ndarray
    face_normal: np.ndarray
    kinetic_energy_pre: float
    kinetic_energy_post: float
    ball_energy: float

    @property
    def energy_lost(self) -> float:
        """Energy dissipated by the collision [J] (>= 0 for a physical impact)."""
        return self.kinetic_energy_pre - self.kinetic_energy_post - self.ball_energy


def contact_frame(q: ArrayLike, dq: ArrayLike, p: Any, loft: float = DEFAULT_LOFT,
                  kinematics: ModuleType = furuta) -> np.ndarray:
    """Face normal and in-face directions of the head at ``q``, swinging with rates ``dq``.

    Parameters
    ----------
    q, dq : array_like
        Joint angles [rad] and rates [rad/s]; only the sign of ``dq[1]`` is used (the face looks
        the way the head swings).
    p : object
        Model parameters.
    loft : float, optional
        Face loft [rad].
    kinematics : module, optional
        Provides ``head_jacobian`` and ``head_position`` (default :mod:`furuta`).

    Returns
    -------
    ndarray, shape (3, 3)
        Columns ``[n, t1, t2]`` (orthonormal, world frame).
    """
    J = kinematics.head_jacobian(q, p)
    swing = J[:, 1]
    t = swing / np.linalg.norm(swing) * (1.0 if dq[1] >= 0.0 else -1.0)
    # Pivot -> head; dp/dtheta1 is perpendicular to it, so (t, u) span the swing plane.
    r = kinematics.head_position(q, p) - _pivot(q, p, kinematics)
    u = r / np.linalg.norm(r)
    n = math.cos(loft) * t - math.sin(loft) * u
    t1 = math.sin(loft) * t + math.cos(loft) * u
    return np.column_stack((n, t1, np.cross(n, t1)))


def _pivot(q, p, kinematics):
    # The head at a vanishing pendulum length is the pendulum pivot (the kinematics module
    # exposes no pivot position of its own).
    return kinematics.head_position(q, replace(p, L1=1e-9 * p.L1))


def apply_impact(x_pre: ArrayLike, model: Any, ball: Ball | None = None,
                 loft: float = DEFAULT_LOFT, cor: float | None = None, head: str = 'pinned',
                 friction: float | None = None, kinematics: ModuleType = furuta) -> ImpactResult:
    """Jump the pendulum state across the head-ball impact and launch the ball.

    Parameters
    ----------
    x_pre : array_like, shape (4,)
        State ``[theta0, theta1, theta0', theta1']`` just before contact.
    model : object
        Plant parameters (e.g. :class:`~pendulum_sim.core.furuta.FurutaParams`).
    ball : Ball, optional
        The ball, at rest (default :class:`Ball`).
    loft : float, optional
        Face loft [rad], in [0, pi/2).
    cor : float, optional
        Coefficient of restitution in [0, 1]; ``None`` uses :func:`penner_cor`.
    head : {'pinned', 'free'}, optional
        Head model for the tangential impulse (see module docstring).
    friction : float, optional
        Face friction coefficient capping the tangential impulse; ``None``: full grip.
    kinematics : module, optional
        Provides ``mass_matrix``, ``head_jacobian``, ``head_position`` (default :mod:`furuta`).

    Returns
    -------
    ImpactResult

    Raises
    ------
    ValueError
        Non-finite state, loft or cor out of range, unknown head model, or a head that does not
        move into the ball.
    """
    ball = Ball() if ball is None else ball
    x = np.asarray(x_pre, dtype=float).reshape(-1)
    if x.shape != (4,) or not np.all(np.isfinite(x)):
        raise ValueError(f'x_pre must be 4 finite numbers, got {x_pre!r}')
    if not (math.isfinite(loft) and 0.0 <= loft < 0.5 * math.pi):
        raise ValueError(f'loft must be in [0, pi/2) rad, got {loft!r}')
    if cor is not None and not (math.isfinite(cor) and 0.0 <= cor <= 1.0):
        raise ValueError(f'cor must be in [0, 1], got {cor!r}')
    if head not in HEAD_MODES:
        raise ValueError(f'head must be one of {HEAD_MODES}, got {head!r}')
    if friction is not None and not (math.isfinite(friction) and friction >= 0.0):
        raise ValueError(f'friction must be >= 0, got {friction!r}')

    q, dq = x[:2], x[2:]
    M = kinematics.mass_matrix(q, model)
    J = kinematics.head_jacobian(q, model)
    G = contact_frame(q, dq, model, loft, kinematics)
    v_head = J @ dq
    u = G.T @ v_head  # head velocity in the contact frame; the ball is at rest
    if u[0] <= 0.0:
        raise ValueError('the head does not move into the ball (normal approach speed <= 0)')

    W = G.T @ J @ np.linalg.solve(M, J.T) @ G
    m_eff = 1.0 / W[0, 0]
    e = penner_cor(u[0]) if cor is None else float(cor)
    m, r, inertia = ball.mass, ball.radius, ball.inertia
    b_t = 1.0 / m + r * r / inertia
    if head == 'free':
        W = np.eye(3) / m_eff
    K = W + np.diag([1.0 / m, b_t, b_t])
    rhs = np.array([(1.0 + e) * u[0], u[1], u[2]])
    Pc = np.linalg.solve(K, rhs)
    pt = math.hypot(Pc[1], Pc[2])
    if friction is not None and pt > friction * Pc[0]:
        # Sliding throughout: tangential impulse along the initial slip, mu times the normal.
        ut = math.hypot(u[1], u[2])
        d = np.array([0.0, u[1], u[2]]) / ut if ut > 0.0 else np.zeros(3)
        d[0] = 1.0 / friction if friction > 0.0 else 0.0
        # Normal row of K (P_n e0 + mu P_n d_t) = (1 + e) u_n fixes P_n.
        col = np.array([1.0, friction * d[1], friction * d[2]])
        pn = rhs[0] / (K[0] @ col)
        Pc = pn * col
        pt = friction * pn

    P = G @ Pc
    dq_post = dq - np.linalg.solve(M, J.T @ P)
    v_ball = P / m
    w_ball = np.cross(-r * G[:, 0], P) / inertia  # impulse at the ball's rear surface point
    horiz = np.array([v_ball[0], v_ball[1], 0.0])
    h = np.linalg.norm(horiz)
    if h > 0.0:
        back_axis = np.cross(horiz / h, np.array([0.0, 0.0, 1.0]))
        spin = float(w_ball @ back_axis)
    else:
        spin = 0.0
    x_post = np.concatenate((q, dq_post))
    return ImpactResult(
        pre_state=x.copy(),
        post_state=x_post,
        head_speed=float(np.linalg.norm(v_head)),
        ball_speed=float(np.linalg.norm(v_ball)),
        launch_angle=float(math.atan2(v_ball[2], h)),
        spin=spin,
        effective_mass=float(m_eff),
        cor=e,
        impulse=P,
        normal_impulse=float(Pc[0]),
        tangential_impulse=float(pt),
        ball_velocity=v_ball,
        spin_vector=w_ball,
        face_normal=G[:, 0].copy(),
        kinetic_energy_pre=float(0.5 * dq @ M @ dq),
        kinetic_energy_post=float(0.5 * dq_post @ M @ dq_post),
        ball_energy=float(0.5 * m * v_ball @ v_ball + 0.5 * inertia * w_ball @ w_ball),
    )
