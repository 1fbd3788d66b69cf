"""LQ regulator and delayed-measurement state observer for the spherical pendulum (seed 001 §II).

The plant is the linear model of eq. (2) about the upright point ``theta0 = [0, pi/2, pi/2, 0]``
with the outputs of eq. (3), ``y = [theta1, theta2, x_t, y_t]``: the two SCARA angles (encoders,
every control period) and the workspace position of the pendulum top (the camera, at its own
rate and *late*: a frame shows the state of its stamp and reaches the controller some periods
later, after rendering/exposure latency, transport and detection).

Design (documented in ``docs/spherical_balance.md``):

* **Discretisation.** ``(A, B)`` of eq. (2) are discretised with a zero-order hold at the control
  period ``Ts`` (``scipy.linalg.expm`` of the augmented matrix): the command is held over a period.
* **LQ regulator.** ``u_k = -K xhat_k`` with ``K`` from ``scipy.linalg.solve_discrete_are``.
* **Observer.** A fixed-gain Kalman filter in two measurement channels:

  - the joints, every period, gain ``Lj`` from the steady-state (joint-only) Kalman filter;
  - the tip, whenever a frame arrives, gain ``Lt`` from the periodic Riccati recursion of the
    filter with ``Lj`` every period and a tip update every ``m = camera_period / Ts`` periods
    (Joseph form, so the covariance is exact for the fixed ``Lj``).

  The camera delay is handled *exactly* by **re-applying the measurement at its own stamp**
  (the out-of-sequence measurement update): the observer keeps the history of its estimates; a
  tip measurement stamped ``t_j`` corrects the estimate of step ``j`` by
  ``delta_j = Lt (y_tip - Ct xhat_j)``; because everything after step ``j`` is linear with fixed
  gains, replaying the joint updates and inputs since then changes the estimate of every later step
  ``k`` by ``Phi^(k-j) delta_j`` with ``Phi = (I - Lj Cj) Ad`` (``Ad`` over a step whose state
  message was lost), so the current estimate is fixed with a few 8x8 products, whatever the
  delay (it varies: in lockstep the plant time that passes during detection depends on the
  wall-clock speed of the run). The result
  is identical to a filter that had received the frame without delay and then all the later joint
  readings, and is what "augmenting the state with the delay" would give for a known constant
  delay, without fixing the delay in advance.

Nothing here imports rclpy. Units: SI, radians; states are deviations from ``theta0``.
"""

from collections.abc import Sequence
from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import ArrayLike
from pendulum_common.core.spec import (
    Specified,
    document_fields,
    positive,
)
from pendulum_sim.core import spherical_scara as model
import scipy.linalg

#: Joint (encoder) rows and tip (camera) rows of the output matrix of eq. (3).
JOINT_ROWS = (0, 1)
TIP_ROWS = (2, 3)


@document_fields
@dataclass(frozen=True)
class SphericalLqgConfig(Specified):
    """Weights and noise levels of the design (all positive), validated at construction.

    ``joint_noise`` is deliberately above a real encoder's: with a tiny value the joint-only
    filter infers the pendulum from the arm's reaction with gains of ~750 (rad per rad),
    which turns sub-encoder noise into mrad of pendulum error.
    """

    q_arm: float = positive(50.0, '1/rad^2', 'LQ weight on the SCARA angle deviations')
    q_pendulum: float = positive(400.0, '1/rad^2', 'LQ weight on the pendulum angle deviations')
    q_arm_rate: float = positive(1.0, '1/(rad/s)^2', 'LQ weight on the SCARA rates')
    q_pendulum_rate: float = positive(5.0, '1/(rad/s)^2', 'LQ weight on the pendulum rates')
    r_effort: float = positive(1.0, '1/(N m)^2', 'LQ weight on each torque')
    torque_noise: float = positive(0.05, 'N m', 'Process noise: white torque disturbance on '
                                   'every joint (std per period)')
    joint_noise: float = positive(1e-3, 'rad', 'Nominal encoder noise (std)')
    tip_noise: float = positive(5e-4, 'm', 'Camera tip position noise (std)')
    max_effort: float = positive(20.0, 'N m', "Saturation of the regulator's torques")


def continuous_model(p: model.SphericalScaraParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C)`` of eqs. (2)-(3) at the upright point: shapes (8, 8), (8, 2), (4, 8)."""
    A, B = model.linearize_at(model.EQUILIBRIA['upright'], p)
    return A, B, model.output_matrix(p)


def discretize(A: ArrayLike, B: ArrayLike, ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretisation ``(Ad, Bd)`` at period ``ts`` [s]."""
    n, m = B.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n] = A * ts
    big[:n, n:] = B * ts
    e = scipy.linalg.expm(big)
    return e[:n, :n], e[:n, n:]


def lq_gain(Ad: ArrayLike, Bd: ArrayLike, Q: ArrayLike, R: ArrayLike) -> np.ndarray:
    """Discrete LQ state feedback ``K`` (``u = -K x``) via ``solve_discrete_are``."""
    P = scipy.linalg.solve_discrete_are(Ad, Bd, Q, R)
    return np.linalg.solve(R + Bd.T @ P @ Bd, Bd.T @ P @ Ad)


def kalman_gain(Ad: ArrayLike, C: ArrayLike, Qw: ArrayLike,
                Rv: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Steady-state Kalman (measurement-update) gain ``L`` and prior covariance ``P``.

    The filter is ``xhat = xpred + L (y - C xpred)``.
    """
    P = scipy.linalg.solve_discrete_are(Ad.T, C.T, Qw, Rv)
    L = P @ C.T @ np.linalg.inv(C @ P @ C.T + Rv)
    return L, P


def periodic_tip_gain(Ad: np.ndarray, Qw: ArrayLike, Cj: np.ndarray, Rj: ArrayLike,
                      Lj: np.ndarray, Ct: np.ndarray, Rt: ArrayLike, m: int,
                      cycles: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """Tip gain ``Lt`` of the periodic filter: joints (gain ``Lj``) every step, tip every ``m``.

    Iterates the covariance over camera cycles (Joseph form for the fixed ``Lj``) until it
    converges; returns ``(Lt, P_before_tip)``.
    """
    n = Ad.shape[0]
    Ij = np.eye(n) - Lj @ Cj
    P = np.eye(n) * 1e-2
    Lt = np.zeros((n, Ct.shape[0]))
    for _ in range(cycles):
        for _ in range(m):
            P = Ad @ P @ Ad.T + Qw
            P = Ij @ P @ Ij.T + Lj @ Rj @ Lj.T
        S = Ct @ P @ Ct.T + Rt
        Lt_new = P @ Ct.T @ np.linalg.inv(S)
        P_tip = P
        It = np.eye(n) - Lt_new @ Ct
        P = It @ P @ It.T + Lt_new @ Rt @ Lt_new.T
        if np.allclose(Lt_new, Lt, rtol=1e-10, atol=1e-12):
            Lt = Lt_new
            break
        Lt = Lt_new
    return Lt, P_tip


@dataclass
class SphericalDesign:
    """Everything the balancer needs, computed once for a model, period and camera rate."""

    ts: float
    m: int
    Ad: np.ndarray
    Bd: np.ndarray
    C: np.ndarray
    K: np.ndarray
    Lj: np.ndarray
    Lt: np.ndarray
    y0: np.ndarray
    params: object = None

    @property
    def Cj(self) -> np.ndarray:
        return self.C[list(JOINT_ROWS)]

    @property
    def Ct(self) -> np.ndarray:
        return self.C[list(TIP_ROWS)]

    def regulator_poles(self) -> np.ndarray:
        """Eigenvalues of ``Ad - Bd K`` (inside the unit circle)."""
        return np.linalg.eigvals(self.Ad - self.Bd @ self.K)

    def observer_cycle_matrix(self) -> np.ndarray:
        """Error dynamics over one camera period: ``(I - Lt Ct) Phi^m``, ``Phi = (I-LjCj) Ad``."""
        n = self.Ad.shape[0]
        phi = (np.eye(n) - self.Lj @ self.Cj) @ self.Ad
        return (np.eye(n) - self.Lt @ self.Ct) @ np.linalg.matrix_power(phi, self.m)


def design(p: model.SphericalScaraParams, ts: float, camera_period: float,
           config: SphericalLqgConfig | None = None,
           arm_only_joint_gain: bool = True) -> SphericalDesign:
    """The LQ regulator and observer gains for plant ``p``.

    Parameters
    ----------
    p : SphericalScaraParams
        The controller's nominal model.
    ts : float
        Control period [s].
    camera_period : float
        Camera frame period [s]; rounded to a whole number ``m >= 1`` of control periods for the
        design of the tip gain (the run-time update works at any stamp).
    config : SphericalLqgConfig, optional
    """
    config = config or SphericalLqgConfig()
    if not (math.isfinite(ts) and ts > 0):
        raise ValueError(f'control period must be > 0, got {ts!r}')
    if not (math.isfinite(camera_period) and camera_period > 0):
        raise ValueError(f'camera period must be > 0, got {camera_period!r}')
    A, B, C = continuous_model(p)
    Ad, Bd = discretize(A, B, ts)
    c = config
    Q = np.diag([c.q_arm, c.q_arm, c.q_pendulum, c.q_pendulum,
                 c.q_arm_rate, c.q_arm_rate, c.q_pendulum_rate, c.q_pendulum_rate])
    R = np.eye(2) * c.r_effort
    K = lq_gain(Ad, Bd, Q, R)
    # Process noise: a white torque on each joint, held over a period.
    _, Bfull = discretize(A, np.vstack([np.zeros((4, 4)), np.linalg.inv(
        model.linearized_matrices(p)[0])]), ts)
    Qw = Bfull @ Bfull.T * c.torque_noise**2 + np.eye(8) * 1e-12
    Cj, Ct = C[list(JOINT_ROWS)], C[list(TIP_ROWS)]
    Rj = np.eye(2) * c.joint_noise**2
    Rt = np.eye(2) * c.tip_noise**2
    Lj, _ = kalman_gain(Ad, Cj, Qw, Rj)
    if arm_only_joint_gain:
        Lj[[2, 3, 6, 7]] = 0.0
    m = max(1, int(round(camera_period / ts)))
    Lt, _ = periodic_tip_gain(Ad, Qw, Cj, Rj, Lj, Ct, Rt, m)
    y0 = model.outputs(model.EQUILIBRIA['upright'], p)
    return SphericalDesign(ts=ts, m=m, Ad=Ad, Bd=Bd, C=C, K=K, Lj=Lj, Lt=Lt, y0=y0, params=p)


class DelayedTipObserver:
    """Fixed-gain observer with joint updates every period and late tip updates at their stamp.

    Call :meth:`step` once per control period with the plant time and the joint angles (it
    returns the current estimate), :meth:`record_input` with the command applied from that step,
    and :meth:`tip` whenever a camera measurement arrives (with its stamp).

    Parameters
    ----------
    d : SphericalDesign
    history_s : float
        How far back a late measurement is still applied [s]; older ones are dropped (counted).
    """

    def __init__(self, d: SphericalDesign, history_s: float = 0.5) -> None:
        self.d = d
        n = d.Ad.shape[0]
        self.n_hist = max(4, int(math.ceil(history_s / d.ts)) + 1)
        self._phi = (np.eye(n) - d.Lj @ d.Cj) @ d.Ad
        self.reset()

    def reset(self, x0: ArrayLike | None = None) -> None:
        n = self.d.Ad.shape[0]
        self.x = np.zeros(n) if x0 is None else np.array(x0, dtype=float)
        self.u = np.zeros(self.d.Bd.shape[1])
        self._t = np.full(self.n_hist, np.nan)   # ring of step times
        self._x = np.zeros((self.n_hist, n))     # ring of posterior estimates
        self._measured = np.zeros(self.n_hist, dtype=bool)  # joint update at that step
        self._k = -1                             # index of the newest step (monotone counter)
        self.tip_applied = 0
        self.tip_dropped = 0
        self.missed_states = 0
        self.last_tip_delay = math.nan
        self.max_tip_delay = 0.0
        self.started = False

    def step(self, t: float, joints: ArrayLike) -> np.ndarray:
        """Advance to the step at plant time ``t`` [s] with the encoder angles [rad] (absolute).

        Returns the posterior estimate (deviation from ``theta0``), shape (8,).
        """
        d = self.d
        yj = np.asarray(joints, dtype=float)[:2] - d.y0[:2]
        if not self.started:
            # First reading: arm where the encoders say, pendulum assumed upright, at rest.
            self.x[:] = 0.0
            self.x[:2] = yj
            self.started = True
            self._push(t, True)
            return self.x
        # States missed (a realtime subscriber can lose some): predict over the gap with the
        # held command, one stored step per period, without a joint update.
        t_prev = self._t[self._k % self.n_hist]
        gap = int(round((t - t_prev) / d.ts))
        for j in range(1, min(gap, self.n_hist)):
            self.x = d.Ad @ self.x + d.Bd @ self.u
            self._push(t_prev + j * d.ts, False)
        self.x = d.Ad @ self.x + d.Bd @ self.u
        self.x = self.x + d.Lj @ (yj - d.Cj @ self.x)
        self._push(t, True)
        return self.x

    def _push(self, t, measured):
        self._k += 1
        i = self._k % self.n_hist
        self._t[i] = t
        self._x[i] = self.x
        self._measured[i] = measured
        if not measured:
            self.missed_states += 1

    def record_input(self, u: ArrayLike) -> None:
        """The command applied from the newest step on (N m)."""
        self.u = np.asarray(u, dtype=float).copy()

    def tip_innovation(self, x: np.ndarray, xy: ArrayLike) -> np.ndarray:
        """Tip innovation of estimate ``x`` in link 2's frame at theta0 [m].

        The prediction uses the nonlinear eq. (3) (:func:`spherical_scara.outputs`) and the
        residual is turned by ``-(x1 + x2)``: the pendulum angles are relative to link 2, so in
        that frame a tilt shows the same tip offset whatever the arm's heading, which is what the
        linear ``Ct`` at theta0 (and so ``Lt``) assumes. For small deviations this equals
        ``y - y0 - Ct x``; with the arm 0.3 rad off (dry friction) it removes a 30 % cross-talk
        between x3 and x4.
        """
        d = self.d
        y = np.asarray(xy, dtype=float)[:2]
        if d.params is None:
            return y - d.y0[2:] - d.Ct @ x
        q = model.THETA0 + x[:4]
        nu = y - model.tip_position(q, d.params)[:2]
        c, s = math.cos(x[0] + x[1]), math.sin(x[0] + x[1])
        return np.array([c * nu[0] + s * nu[1], -s * nu[0] + c * nu[1]])

    def tip(self, t_stamp: float, xy: ArrayLike) -> bool:
        """Apply a tip measurement (absolute workspace x, y [m]) showing the state at ``t_stamp``.

        Returns True if applied, False if its stamp is not in the history (too old, or newer than
        the newest step).
        """
        if self._k < 0:
            self.tip_dropped += 1
            return False
        d = self.d
        newest = self._k % self.n_hist
        lag = int(round((self._t[newest] - t_stamp) / d.ts))
        if lag < 0 or lag >= min(self.n_hist, self._k + 1):
            self.tip_dropped += 1
            return False
        j = (self._k - lag) % self.n_hist
        if abs(self._t[j] - t_stamp) > 0.5 * d.ts:
            self.tip_dropped += 1
            return False
        delta = d.Lt @ self.tip_innovation(self._x[j], xy)
        # Correct every stored estimate from step j to the newest (so that later, even later
        # measurements see the corrected past), and the current estimate: the correction
        # propagates through Phi = (I - Lj Cj) Ad over steps with a joint update, Ad otherwise.
        for i in range(lag + 1):
            k = (self._k - lag + i) % self.n_hist
            if i > 0:
                delta = (self._phi if self._measured[k] else d.Ad) @ delta
            self._x[k] += delta
        self.x = self._x[newest].copy()
        self.tip_applied += 1
        self.last_tip_delay = lag * d.ts
        self.max_tip_delay = max(self.max_tip_delay, self.last_tip_delay)
        return True


class SphericalBalancer:
    """The regulator of Fig. 5: observer + LQ state feedback, in absolute joint coordinates.

    ``effort = balancer.step(t, joints)`` once per control period; ``balancer.tip(stamp, xy)`` per
    camera measurement. ``x_hat`` holds the deviation estimate.
    """

    def __init__(self, p: model.SphericalScaraParams, ts: float, camera_period: float,
                 config: SphericalLqgConfig | None = None, history_s: float = 0.5) -> None:
        self.config = config or SphericalLqgConfig()
        self.design = design(p, ts, camera_period, self.config)
        self.observer = DelayedTipObserver(self.design, history_s)
        self.effort = np.zeros(2)

    @property
    def x_hat(self) -> np.ndarray:
        return self.observer.x

    def step(self, t: float, joints: ArrayLike) -> np.ndarray:
        x = self.observer.step(t, joints)
        u = -self.design.K @ x
        lim = self.config.max_effort
        u = np.clip(u, -lim, lim)
        if not np.all(np.isfinite(u)):
            u = np.zeros(2)
        self.observer.record_input(u)
        self.effort = u
        return u

    def tip(self, t_stamp: float, xy: ArrayLike) -> bool:
        return self.observer.tip(t_stamp, xy)


def pendulum_deviation(theta: Sequence[float]) -> tuple[float, float]:
    """The paper's Fig. 6 quantities ``(x3, x4)``: pendulum angles minus upright [rad]."""
    theta = np.asarray(theta, dtype=float)
    return theta[2] - model.THETA0[2], theta[3] - model.THETA0[3]
