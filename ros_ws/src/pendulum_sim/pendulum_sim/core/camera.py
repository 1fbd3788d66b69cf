"""Pinhole camera model and tip-marker renderer for the spherical pendulum experiment.

The camera of Hoshino, Yamakita and Furuta (§II, Fig. 3) is a CCD camera above the SCARA
workspace looking down at the pendulum's top.  This module models it as an OpenCV pinhole camera
(``plumb_bob`` distortion: k1, k2, p1, p2, k3) and renders the bright tip marker into 8-bit mono
frames, so the vision stack can be exercised without hardware.

Conventions
-----------
* World (workspace) frame: x, y horizontal, z up, metres.
* Camera frame: OpenCV optical frame (x right, y down, z along the optical axis).
* Pixels: OpenCV convention, the *centre* of pixel (i, j) is at (u, v) = (j, i).

Nothing here imports rclpy.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
import math
from typing import Any

import cv2
import numpy as np
from numpy.typing import ArrayLike

#: Rotation world -> camera for a camera looking straight down (optical z = world -z) with the
#: image x axis along world x; det = +1, so it is a proper rotation.
_LOOK_DOWN = np.diag([1.0, -1.0, -1.0])


@dataclass
class PinholeCamera:
    """A pinhole camera above the workspace, optionally tilted, with OpenCV distortion.

    Parameters
    ----------
    fx, fy : float
        Focal lengths [px].
    cx, cy : float
        Principal point [px].
    width, height : int
        Image size [px].
    position : array_like, shape (3,)
        Optical centre in the world frame [m].
    tilt : array_like, shape (2,)
        Rotations [rad] about the camera's own x then y axis applied after the look-down pose;
        zero is a camera looking straight down.
    dist : array_like, shape (5,)
        OpenCV ``plumb_bob`` coefficients (k1, k2, p1, p2, k3); zeros for an ideal lens.
    background_level, background_contrast : float
        Mean grey level and amplitude of the background texture.
    marker_level : float
        Grey level of the marker disc.
    noise_sigma : float
        Standard deviation of the additive Gaussian sensor noise [grey levels].
    texture_seed : int
        Seed of the (static) background texture; the scene does not change from frame to frame,
        only the sensor noise does.
    """

    fx: float = 800.0
    fy: float = 800.0
    cx: float = 319.5
    cy: float = 239.5
    width: int = 640
    height: int = 480
    position: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    tilt: np.ndarray = field(default_factory=lambda: np.zeros(2))
    dist: np.ndarray = field(default_factory=lambda: np.zeros(5))
    background_level: float = 70.0
    background_contrast: float = 25.0
    marker_level: float = 230.0
    noise_sigma: float = 2.0
    texture_seed: int = 7

    def __post_init__(self):
        self.position = np.asarray(self.position, dtype=float).reshape(3)
        self.tilt = np.asarray(self.tilt, dtype=float).reshape(2)
        self.dist = np.asarray(self.dist, dtype=float).reshape(5)
        if self.width <= 0 or self.height <= 0:
            raise ValueError('image size must be positive')
        if self.fx <= 0 or self.fy <= 0:
            raise ValueError('focal lengths must be positive')
        self._texture = None

    @classmethod
    def looking_at(cls, position: ArrayLike, target: ArrayLike, **kwargs: Any) -> PinholeCamera:
        """A camera at ``position`` [m] whose optical axis passes through ``target`` [m].

        The tilt is solved from the look-down pose: with d0 the viewing direction expressed in
        that pose, Ry(b) Rx(a) d0 = e_z gives b = -asin(d0_x), a = atan2(d0_y, d0_z).
        """
        position = np.asarray(position, dtype=float)
        d = np.asarray(target, dtype=float) - position
        d0 = _LOOK_DOWN @ (d / np.linalg.norm(d))
        tilt = np.array([np.arctan2(d0[1], d0[2]), -np.arcsin(np.clip(d0[0], -1.0, 1.0))])
        return cls(position=position, tilt=tilt, **kwargs)

    # -- geometry -------------------------------------------------------------------------------

    @property
    def K(self) -> np.ndarray:
        """Intrinsic matrix, shape (3, 3)."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def R(self) -> np.ndarray:
        """Rotation world -> camera, shape (3, 3)."""
        rx, _ = cv2.Rodrigues(np.array([self.tilt[0], 0.0, 0.0]))
        ry, _ = cv2.Rodrigues(np.array([0.0, self.tilt[1], 0.0]))
        return ry @ rx @ _LOOK_DOWN

    @property
    def t(self) -> np.ndarray:
        """Translation world -> camera [m], shape (3,)."""
        return -self.R @ self.position

    def to_camera(self, points_world: ArrayLike) -> np.ndarray:
        """Points in the camera optical frame [m], shape (N, 3)."""
        p = np.atleast_2d(np.asarray(points_world, dtype=float))
        return p @ self.R.T + self.t

    def project(self, points_world: ArrayLike) -> np.ndarray:
        """Project world points to pixels, with the lens distortion.

        Parameters
        ----------
        points_world : array_like, shape (N, 3) or (3,)
            Points in the workspace frame [m]; they must lie in front of the camera.

        Returns
        -------
        ndarray, shape (N, 2)
            Pixel coordinates (u, v).
        """
        p = np.atleast_2d(np.asarray(points_world, dtype=float)).reshape(-1, 3)
        if np.any(self.to_camera(p)[:, 2] <= 0.0):
            raise ValueError('point behind the camera')
        rvec, _ = cv2.Rodrigues(self.R)
        uv, _ = cv2.projectPoints(p, rvec, self.t, self.K, self.dist)
        return uv.reshape(-1, 2)

    def pixel_radius(self, points_world: ArrayLike, radius: float) -> np.ndarray:
        """Approximate image radius [px] of a sphere of ``radius`` [m] at each point.

        The pinhole scale f / depth; it ignores the slight ellipticity of off-axis spheres and the
        local scale of the distortion, both well below a pixel for the marker sizes used here.
        """
        depth = self.to_camera(points_world)[:, 2]
        return 0.5 * (self.fx + self.fy) * radius / depth

    def camera_info(self) -> dict[str, Any]:
        """The ``sensor_msgs/CameraInfo`` fields of this camera as plain Python lists.

        Returns
        -------
        dict
            ``width``, ``height``, ``distortion_model`` ('plumb_bob'), ``d`` (5), ``k`` (9),
            ``r`` (9, identity: monocular), ``p`` (12, [K | 0]); upper-case aliases K, D, R, P.
        """
        K = self.K
        P = np.hstack([K, np.zeros((3, 1))])
        info = {
            'width': int(self.width),
            'height': int(self.height),
            'distortion_model': 'plumb_bob',
            'd': self.dist.tolist(),
            'k': K.ravel().tolist(),
            'r': np.eye(3).ravel().tolist(),
            'p': P.ravel().tolist(),
        }
        info.update({'D': info['d'], 'K': info['k'], 'R': info['r'], 'P': info['p']})
        return info

    # -- rendering ------------------------------------------------------------------------------

    def background(self) -> np.ndarray:
        """The static textured background, float32 (H, W), cached."""
        if self._texture is None:
            rng = np.random.default_rng(self.texture_seed)
            vv, uu = np.mgrid[0 : self.height, 0 : self.width].astype(np.float32)
            tex = np.zeros((self.height, self.width), np.float32)
            # A few oblique gratings give structure at the marker's scale (a detector must not
            # rely on a flat background) while staying well below the marker's brightness.
            for _ in range(4):
                k = rng.uniform(0.02, 0.12, size=2) * rng.choice([-1, 1], size=2)
                tex += np.sin(k[0] * uu + k[1] * vv + rng.uniform(0, 2 * np.pi)).astype(np.float32)
            blob = cv2.GaussianBlur(rng.standard_normal(tex.shape).astype(np.float32), (0, 0), 3)
            tex = tex / 4.0 + blob / (blob.std() + 1e-9) * 0.5
            tex = tex / (np.abs(tex).max() + 1e-9)
            self._texture = self.background_level + self.background_contrast * tex
        return self._texture

    def render(self, marker_world_xyz: ArrayLike, rng: np.random.Generator, radius: float = 0.01,
               occlusion: tuple[float, ...] | None = None,
               noise_sigma: float | None = None) -> np.ndarray:
        """Render the tip marker(s) as bright anti-aliased discs in an 8-bit mono frame.

        Parameters
        ----------
        marker_world_xyz : array_like, shape (3,) or (N, 3)
            Marker centre(s) in the workspace frame [m]; several markers make ambiguous frames.
        rng : numpy.random.Generator
            Source of the sensor noise; the same seed gives the same frame.
        radius : float
            Marker radius [m]; its projected size follows from the depth.
        occlusion : tuple of float, optional
            A dark bar (u0, v0, u1, v1) [px], drawn over the marker, e.g. a part of the rig.
        noise_sigma : float, optional
            Override of the camera's sensor noise.

        Returns
        -------
        ndarray, uint8, shape (height, width)
        """
        img = self.background().copy()
        pts = np.atleast_2d(np.asarray(marker_world_xyz, dtype=float)).reshape(-1, 3)
        if len(pts):
            centres = self.project(pts)
            radii = self.pixel_radius(pts, radius)
            for (u, v), r in zip(centres, radii, strict=True):
                self._draw_disc(img, u, v, r, self.marker_level)
        if occlusion is not None:
            u0, v0, u1, v1 = occlusion
            i0, i1 = np.clip([np.floor(v0), np.ceil(v1)], 0, self.height).astype(int)
            j0, j1 = np.clip([np.floor(u0), np.ceil(u1)], 0, self.width).astype(int)
            img[i0:i1, j0:j1] = 10.0
        sigma = self.noise_sigma if noise_sigma is None else noise_sigma
        if sigma > 0:
            img += rng.normal(0.0, sigma, size=img.shape).astype(np.float32)
        return np.clip(np.rint(img), 0, 255).astype(np.uint8)

    def _draw_disc(self, img, u, v, r, level):
        """Blend a disc of radius r [px] centred at (u, v) into img, anti-aliased.

        The coverage of a pixel by the disc is approximated by a linear ramp one pixel wide
        across the edge, clip(r + 0.5 - d, 0, 1): radially symmetric, so the intensity centroid of
        the disc stays at its centre to a few hundredths of a pixel.
        """
        j0, j1 = int(np.floor(u - r - 2)), int(np.ceil(u + r + 2)) + 1
        i0, i1 = int(np.floor(v - r - 2)), int(np.ceil(v + r + 2)) + 1
        j0, i0 = max(j0, 0), max(i0, 0)
        j1, i1 = min(j1, self.width), min(i1, self.height)
        if j0 >= j1 or i0 >= i1:
            return
        vv, uu = np.mgrid[i0:i1, j0:j1].astype(np.float32)
        d = np.hypot(uu - u, vv - v)
        cov = np.clip(r + 0.5 - d, 0.0, 1.0)
        patch = img[i0:i1, j0:j1]
        img[i0:i1, j0:j1] = patch * (1.0 - cov) + level * cov


# The camera node's defaults: 640 x 480 px, f = 800 px, above the operating point's tip
# ((a1, a2) = (0.35, 0.30) at theta0 with the 0.5 m rod).
CAMERA_DEFAULTS = dict(width=640, height=480, fx=800.0, fy=800.0, cx=-1.0, cy=-1.0,
                       position=[0.35, 0.30, 1.5], tilt=[0.0, 0.0],
                       distortion=[0.0, 0.0, 0.0, 0.0, 0.0], noise_sigma=2.0)


class FastRenderer:
    """Frames of a :class:`PinholeCamera` with a bank of pre-drawn noise (no rclpy)."""

    def __init__(self, camera: PinholeCamera, rng: np.random.Generator, noise_sigma: float,
                 bank: int = 8) -> None:
        self.camera = camera
        self.rng = rng
        self.sigma = float(noise_sigma)
        bg = camera.background()
        self._bank = []
        for _ in range(int(bank)):
            noise = rng.normal(0.0, self.sigma, bg.shape) if self.sigma > 0 else 0.0
            self._bank.append(np.clip(np.rint(bg + noise), 0, 255).astype(np.uint8))
        self._bg = bg

    def render(self, xyz: ArrayLike, radius: float) -> np.ndarray:
        """One uint8 frame with the marker at ``xyz`` [m] (world); out of view: no marker."""
        cam = self.camera
        img = self._bank[int(self.rng.integers(len(self._bank)))].copy()
        pts = np.asarray(xyz, dtype=float).reshape(1, 3)
        if cam.to_camera(pts)[0, 2] <= 0.0:
            return img
        (u, v), = cam.project(pts)
        r = float(cam.pixel_radius(pts, radius)[0])
        j0, j1 = max(int(math.floor(u - r - 2)), 0), min(int(math.ceil(u + r + 2)) + 1, cam.width)
        i0, i1 = max(int(math.floor(v - r - 2)), 0), min(int(math.ceil(v + r + 2)) + 1,
                                                          cam.height)
        if j0 >= j1 or i0 >= i1:
            return img
        vv, uu = np.mgrid[i0:i1, j0:j1].astype(np.float32)
        cov = np.clip(r + 0.5 - np.hypot(uu - u, vv - v), 0.0, 1.0)
        patch = self._bg[i0:i1, j0:j1] * (1.0 - cov) + cam.marker_level * cov
        if self.sigma > 0:
            patch = patch + self.rng.normal(0.0, self.sigma, patch.shape)
        img[i0:i1, j0:j1] = np.clip(np.rint(patch), 0, 255).astype(np.uint8)
        return img


def camera_from_params(values: Mapping[str, Any]) -> PinholeCamera:
    """The :class:`PinholeCamera` of the camera node's parameters (a mapping; missing: defaults).

    Used by the node and by the orchestrator (which renders the calibration grid with the
    camera of the parameter file).
    """
    v = dict(CAMERA_DEFAULTS)
    v.update(values)
    w, h = int(v['width']), int(v['height'])
    pos, tilt, dist = list(v['position']), list(v['tilt']), list(v['distortion'])
    if len(pos) != 3 or len(tilt) != 2 or len(dist) != 5:
        raise ValueError('camera: position needs 3 values, tilt 2, distortion 5')
    return PinholeCamera(
        fx=float(v['fx']), fy=float(v['fy']),
        cx=(w - 1) / 2 if v['cx'] < 0 else float(v['cx']),
        cy=(h - 1) / 2 if v['cy'] < 0 else float(v['cy']), width=w, height=h, position=pos,
        tilt=tilt, dist=dist, noise_sigma=float(v['noise_sigma']))
