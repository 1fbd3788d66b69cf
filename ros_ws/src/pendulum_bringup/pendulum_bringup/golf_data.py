"""Time series of a golf shot and the paper's figures drawn from them.

Filled live from the topics (the orchestrator) or from an MCAP recording
(:meth:`GolfData.from_recording`), so a figure can always be redrawn from a bag.
"""

from __future__ import annotations

import math
import pathlib
from typing import TYPE_CHECKING

import numpy as np
from pendulum_common.core.stamps import to_seconds
from pendulum_sim.core import furuta
from pendulum_sim.core.ball_flight import COEFFICIENT_MODELS, fly

from pendulum_bringup.core.session import first_entries

if TYPE_CHECKING:
    from pendulum_msgs.msg import GolfImpact, GolfStatus
    from sensor_msgs.msg import JointState


class GolfData:
    """Joint states, controller status (``pendulum_msgs/GolfStatus``) and the impact of one
    shot (plant time, SI).

    Parameters
    ----------
    params : pendulum_sim.core.furuta.FurutaParams, optional
        The model the head speed is computed with (default: the default parameter set).
    """

    def __init__(self, params: furuta.FurutaParams | None = None) -> None:
        self.params = params or furuta.FurutaParams()
        self.t, self.q, self.dq, self.effort = [], [], [], []
        self.status_t, self.phase, self.energy, self.energy_ref = [], [], [], []
        self.rho, self.sigma = [], []
        self.impact = None

    # -- filling -------------------------------------------------------------
    def add_state(self, msg: JointState) -> None:
        """Append a ``sensor_msgs/JointState``."""
        self.t.append(to_seconds(msg.header.stamp))
        self.q.append(tuple(msg.position[:2]))
        self.dq.append(tuple(msg.velocity[:2]))
        self.effort.append(msg.effort[0] if len(msg.effort) else 0.0)

    def add_status(self, msg: GolfStatus) -> None:
        """Append a ``pendulum_msgs/GolfStatus``."""
        self.status_t.append(to_seconds(msg.header.stamp))
        self.phase.append(msg.phase)
        self.energy.append(msg.energy)
        self.energy_ref.append(msg.energy_reference)
        self.rho.append((msg.rho1, msg.rho2, msg.rho3))
        self.sigma.append(msg.sigma)

    def add_impact(self, msg: GolfImpact) -> None:
        """Keep the ``pendulum_msgs/GolfImpact``."""
        self.impact = msg

    @classmethod
    def from_recording(cls, path: str | pathlib.Path) -> GolfData:
        """Read ``/joint_states``, ``/controller/status`` and ``/golf/impact`` from an MCAP file."""
        from pendulum_bag.core.reader import BagReader
        data = cls()
        handlers = {'/joint_states': data.add_state, '/controller/status': data.add_status,
                    '/golf/impact': data.add_impact}
        for msg, value in BagReader(path).decoded(topics=list(handlers)):
            handlers[msg.topic](value)
        return data

    def last_time(self) -> float:
        """Plant time from the first to the last joint state [s]."""
        return self.t[-1] - self.t[0] if len(self.t) > 1 else 0.0

    def status_time(self) -> float:
        """Plant time from the first to the last controller status [s] (the swing's time)."""
        return self.status_t[-1] - self.status_t[0] if self.status_t else 0.0

    def phase_entries(self) -> dict[str, float]:
        """Time from the swing's start at which each phase was first reported [s]."""
        return first_entries(self.status_t, self.phase)

    # -- figures -------------------------------------------------------------
    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        t = np.asarray(self.t) - (self.t[0] if self.t else 0.0)
        x = np.hstack([np.asarray(self.q), np.asarray(self.dq)]) if self.t else np.zeros((0, 4))
        return t, x

    def head_speed(self) -> np.ndarray:
        _, x = self.arrays()
        return np.array([furuta.head_speed(xi, self.params) for xi in x])

    def figures(self, out_dir: str | pathlib.Path) -> list[pathlib.Path]:
        """Write Fig. 3, 4, 5, 8 and 13 of the paper as PNG into ``out_dir``; return the paths."""
        import matplotlib
        matplotlib.use('Agg')
        import matplotlib.pyplot as plt

        out_dir = pathlib.Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        t, x = self.arrays()
        t_imp = ((to_seconds(self.impact.header.stamp) - self.t[0]) if self.impact and self.t
                 else None)
        paths = []

        def save(fig, name):
            path = out_dir / name
            fig.tight_layout()
            fig.savefig(path, dpi=110)
            plt.close(fig)
            paths.append(path)

        def mark(ax):
            if t_imp is not None:
                ax.axvline(t_imp, color='k', lw=0.8, ls='--', label='impact')

        fig, ax = plt.subplots(figsize=(7, 3.5))
        ax.plot(t, self.head_speed(), lw=0.8)
        mark(ax)
        ax.set(xlabel='time [s]', ylabel='head speed [m/s]',
               title='Fig. 3: head speed during the swing')
        ax.grid(alpha=0.3)
        save(fig, 'fig03_head_speed.png')

        fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
        axes[0].plot(t, x[:, 1], lw=0.8)
        axes[0].set(ylabel=r'$\theta_1$ [rad]',
                    title='Fig. 4: angle and angular velocity of the pendulum')
        axes[1].plot(t, x[:, 3], lw=0.8)
        axes[1].set(xlabel='time [s]', ylabel=r'$\dot\theta_1$ [rad/s]')
        for ax in axes:
            mark(ax)
            ax.grid(alpha=0.3)
        save(fig, 'fig04_pendulum.png')

        fig, axes = plt.subplots(3, 1, figsize=(7, 6), sharex=True)
        ts = np.asarray(self.status_t) - (self.t[0] if self.t else 0.0)
        rho = np.asarray(self.rho) if self.rho else np.zeros((0, 3))
        labels = [r'$\rho_1$ energy', r'$\rho_2$ base', r'$\rho_3$ base rate']
        for i, ax in enumerate(axes):
            ax.plot(ts, rho[:, i] if len(rho) else [], lw=0.8)
            ax.set(ylabel=labels[i])
            mark(ax)
            ax.grid(alpha=0.3)
        axes[0].set_title(r'Fig. 5: regulation errors $\rho_1, \rho_2, \rho_3$ (normalised)')
        axes[-1].set(xlabel='time [s]')
        save(fig, 'fig05_rho.png')

        fig, ax = plt.subplots(figsize=(7, 3.5))
        ax.plot(t, x[:, 0], lw=0.8)
        mark(ax)
        ax.set(xlabel='time [s]', ylabel=r'$\theta_0$ [rad]', title='Fig. 8: base angle')
        ax.grid(alpha=0.3)
        save(fig, 'fig08_base.png')

        if self.impact is not None:
            imp = self.impact
            fig, ax = plt.subplots(figsize=(7, 3.5))
            for model in COEFFICIENT_MODELS:
                flight = fly(imp.ball_speed, imp.launch_angle, imp.spin, model=model)
                ax.plot(flight.x, flight.z, lw=1.0,
                        label=f'{model}: carry {flight.carry:.1f} m')
            ax.set(xlabel='distance [m]', ylabel='height [m]', title=(
                f'Fig. 13: ball trajectory (launch {imp.ball_speed:.1f} m/s, '
                f'{math.degrees(imp.launch_angle):.1f} deg, '
                f'{imp.spin * 60 / (2 * math.pi):.0f} rpm)'))
            ax.set_aspect('equal', adjustable='datalim')
            ax.legend(fontsize=8)
            ax.grid(alpha=0.3)
            save(fig, 'fig13_ball_trajectory.png')
        return paths
