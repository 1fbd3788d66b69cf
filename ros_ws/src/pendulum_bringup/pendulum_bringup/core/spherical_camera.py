"""The spherical experiment's camera chain without the transport: a sensor for the closed loop.

In a ROS run the camera node renders the plant's true pendulum top (:class:`FastRenderer`), the
vision node finds the marker (:func:`detect_marker`), maps it to the workspace with the affine
calibration of eq. (4) and publishes the tip on ``/vision/tip`` stamped with the plant time of
the frame, and the controller applies it at that stamp. :class:`CameraTipSensor` is that chain
for :func:`pendulum_control.core.loop.run_closed_loop`: every camera period it exposes a frame
of the true plant and reports the :class:`TipMeasurement` due ``latency`` later in plant time,
the controller's :meth:`~pendulum_control.core.spherical_balance.SphericalController.notify`
applies it. :func:`calibrate_commanded_grid` fits the calibration as the rig fits it.

It lives here because it needs the simulator's camera (``pendulum_sim``) and the vision core
(``pendulum_vision``): the controller package does not depend on the vision package (a
controller for a real rig reads ``/vision/tip``), nor the vision package on the simulator; the
orchestration package depends on all three.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from pendulum_control.core.spherical_balance import TipMeasurement
from pendulum_sim.core import spherical_scara as model
from pendulum_sim.core.camera import FastRenderer
from pendulum_vision.core.calibration import Calibration, fit_affine, grid_points
from pendulum_vision.core.detection import DetectorConfig, detect_marker
from scipy.optimize import least_squares

if TYPE_CHECKING:
    from pendulum_sim.core.hardware import SimulatedPlant


def calibrate_commanded_grid(renderer: FastRenderer, detector: DetectorConfig,
                             nominal: model.SphericalScaraParams,
                             true_params: model.SphericalScaraParams, grid_n: int,
                             half_width: float, marker_radius: float) -> Calibration:
    """Eq. (4) fitted as the rig would fit it, over the orchestrator's grid.

    The arm is *commanded* to the grid points (joint angles from the nominal kinematics,
    pendulum upright) and the camera sees where the true arm puts the marker; with exact
    kinematics these are the orchestrator's points
    (:func:`pendulum_bringup.spherical_run.calibration_points`).

    Parameters
    ----------
    renderer : FastRenderer
        The camera's frames (its noise generator advances).
    detector : DetectorConfig
        The vision node's marker detector settings.
    nominal, true_params : SphericalScaraParams
        The kinematics the arm is commanded with, and the rig's true ones.
    grid_n : int
        Grid points per side.
    half_width : float
        Half the grid's side, around the upright tip [m].
    marker_radius : float
        Radius of the tip's marker [m].

    Returns
    -------
    Calibration
        The affine map fitted to the points whose marker was found.
    """
    tip0 = model.tip_position(model.THETA0, nominal)
    xy = grid_points(int(grid_n), (-half_width, half_width, -half_width, half_width)) + tip0[:2]

    def pose(q01):
        return np.array([q01[0], q01[1], *model.THETA0[2:]])
    uv, kept = [], []
    for i, target in enumerate(xy):
        q01 = least_squares(lambda q, goal: model.tip_position(pose(q), nominal)[:2] - goal,
                            model.THETA0[:2], args=(target,), xtol=1e-12).x
        seen = model.tip_position(pose(q01), true_params)
        d = detect_marker(renderer.render(seen, marker_radius), detector)
        if d.found:
            uv.append((d.u, d.v))
            kept.append(i)
    uv = np.array(uv).reshape(-1, 2)
    return fit_affine(uv[:, 0], uv[:, 1], xy[kept, 0], xy[kept, 1])


class CameraTipSensor:
    """The camera + vision chain as a :class:`pendulum_control.core.loop.Sensor`.

    Parameters
    ----------
    renderer : FastRenderer
        The camera's frames of the true plant.
    detector : DetectorConfig
        The vision node's marker detector settings.
    calibration : Calibration
        Pixels to workspace (eq. (4)).
    marker_radius : float
        Radius of the tip's marker [m].
    period : float
        The plant's period [s].
    rate : float
        Camera frame rate [Hz] in plant time; rounded to a frame every whole number of periods.
    latency : float
        Exposure to delivery [s]; rounded up to whole periods (a measurement is never early).

    Attributes
    ----------
    lost_frames : int
        Frames in which no marker was found (nothing reported).
    frames : int
        Frames exposed.
    """

    def __init__(self, renderer: FastRenderer, detector: DetectorConfig,
                 calibration: Calibration, marker_radius: float, period: float, rate: float,
                 latency: float) -> None:
        if not (period > 0 and rate > 0 and latency >= 0):
            raise ValueError(f'CameraTipSensor: period and rate must be > 0 and latency >= 0; '
                             f'got {period!r}, {rate!r}, {latency!r}')
        self.renderer = renderer
        self.detector = detector
        self.calibration = calibration
        self.marker_radius = float(marker_radius)
        self.frame_every = max(1, int(round(1.0 / (rate * period))))
        # The small margin keeps a latency of exactly k periods at k despite rounding.
        self.latency_ticks = int(math.ceil(latency / period - 1e-9))
        self.lost_frames = 0
        self.frames = 0

    def observe(self, plant: SimulatedPlant, tick: int,
                previous: tuple[float, np.ndarray] | None) -> list[tuple[int, TipMeasurement]]:
        """A frame of the true plant every ``frame_every`` ticks: its tip, due after the latency.

        The measurement is stamped with the plant time the frame shows, as the vision node
        stamps ``/vision/tip`` with the image's time.
        """
        if tick % self.frame_every:
            return []
        self.frames += 1
        tip = model.tip_position(plant.x[:4], plant.params)
        d = detect_marker(self.renderer.render(tip, self.marker_radius), self.detector)
        if not d.found:
            self.lost_frames += 1
            return []
        x, y = self.calibration.to_workspace(d.u, d.v)
        return [(tick + self.latency_ticks, TipMeasurement(float(plant.t), (float(x), float(y))))]
