"""Camera -> workspace calibration of the tip position (Hoshino, Yamakita, Furuta, eq. (4)).

The pendulum's top stays at a nearly fixed height, so the paper reduces the camera to an affine
map of the image coordinates (u, v) [px] to the workspace coordinates (x, y) [m]::

    x = a11 u + a12 v + a13        (k_xu, k_xv, k_x0 in the paper)
    y = a21 u + a22 v + a23        (k_yu, k_yv, k_y0)

fitted by two independent linear least-squares problems (S_xx and S_yy) over the 25 points the
SCARA tip visits on a 5 x 5 grid.  An affine map is exact only for a camera whose image plane is
parallel to the workspace (and without lens distortion); for a tilted camera the exact plane-to-
plane map is a homography, offered here for comparison (``cv2.findHomography``), together with
a RANSAC affine fit (``cv2.estimateAffine2D``) that tolerates outliers such as a mis-detected
point.

Nothing here imports rclpy.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
import datetime
import math
import os
from typing import Any

import cv2
import numpy as np
from numpy.typing import ArrayLike
import yaml

#: Models understood by :func:`fit`.
MODELS = ('affine', 'homography', 'affine_ransac')

#: Largest accepted condition number of the normalised design matrix [u' v' 1]; above it the
#: points are (nearly) collinear and the direction across the line is not determined.
MAX_CONDITION = 1e6

_YAML_VERSION = 1


class CalibrationError(ValueError):
    """Raised on input that cannot give a trustworthy calibration."""


@dataclass
class Calibration:
    """A fitted camera -> workspace map.

    Attributes
    ----------
    model : str
        'affine' or 'affine_ransac' (``coefficients`` shape (2, 3)), or 'homography' (3, 3).
    coefficients : ndarray
        Affine: [[a11, a12, a13], [a21, a22, a23]]; homography: H with H[2, 2] = 1, mapping
        (u, v, 1) to a multiple of (x, y, 1).
    rms : float
        Root mean square of the position residual |(x, y) - map(u, v)| over the points [m].
    max_error : float
        Largest position residual [m].
    n_points : int
        Number of points used.
    image_size : tuple of int or None
        (width, height) [px] of the images the calibration belongs to.
    residuals : ndarray or None, shape (N, 2)
        Per point residuals (x - x_hat, y - y_hat) [m], as plotted in the paper's Fig. 4.
    inliers : ndarray of bool or None, shape (N,)
        Points kept by a RANSAC fit.
    created : str
        ISO 8601 time stamp (UTC).
    """

    model: str
    coefficients: np.ndarray
    rms: float
    max_error: float
    n_points: int
    image_size: tuple | None = None
    residuals: np.ndarray | None = None
    inliers: np.ndarray | None = None
    created: str = field(
        default_factory=lambda: datetime.datetime.now(datetime.UTC).isoformat(timespec='seconds')
    )

    def __post_init__(self):
        self.coefficients = np.asarray(self.coefficients, dtype=float)
        _check_coefficients(self.model, self.coefficients)

    @property
    def matrix(self) -> np.ndarray:
        """The map as a 3 x 3 homogeneous matrix."""
        if self.coefficients.shape == (3, 3):
            return self.coefficients.copy()
        return np.vstack([self.coefficients, [0.0, 0.0, 1.0]])

    @property
    def flat_coefficients(self) -> list[float]:
        """Coefficients row-major, the layout of ``pendulum_msgs/srv/Calibrate``."""
        return self.coefficients.ravel().tolist()

    def to_workspace(self, u: ArrayLike,
                     v: ArrayLike) -> tuple[float, float] | tuple[np.ndarray, np.ndarray]:
        """Map pixels to workspace coordinates.

        Parameters
        ----------
        u, v : float or array_like
            Image coordinates [px].

        Returns
        -------
        x, y : float or ndarray
            Workspace coordinates [m], same shape as ``u``.
        """
        return _apply(self.matrix, u, v)

    def to_pixels(self, x: ArrayLike,
                  y: ArrayLike) -> tuple[float, float] | tuple[np.ndarray, np.ndarray]:
        """Map workspace coordinates [m] to pixels (the inverse of :meth:`to_workspace`)."""
        return _apply(np.linalg.inv(self.matrix), x, y)

    @property
    def rms_xy(self) -> tuple[float, float]:
        """Per-axis RMS residuals (x, y) [m], the square roots of S_xx / N and S_yy / N."""
        if self.residuals is None:
            return (float('nan'), float('nan'))
        return tuple(float(s) for s in np.sqrt(np.mean(self.residuals**2, axis=0)))

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python dict (YAML/JSON ready)."""
        return {
            'version': _YAML_VERSION,
            'model': self.model,
            'coefficients': self.coefficients.tolist(),
            'rms': float(self.rms),
            'max_error': float(self.max_error),
            'n_points': int(self.n_points),
            'image_size': None if self.image_size is None else [int(s) for s in self.image_size],
            'residuals': None if self.residuals is None else self.residuals.tolist(),
            'created': self.created,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Calibration:
        """Build from :meth:`to_dict` output, validating every field.

        Raises
        ------
        CalibrationError
            On a missing or malformed field.
        """
        if not isinstance(data, dict):
            raise CalibrationError('calibration must be a mapping')
        missing = {'model', 'coefficients', 'rms', 'max_error', 'n_points'} - data.keys()
        if missing:
            raise CalibrationError(f'calibration lacks {sorted(missing)}')
        if data.get('version', _YAML_VERSION) != _YAML_VERSION:
            raise CalibrationError(f'unsupported calibration version {data.get("version")!r}')
        model = data['model']
        if model not in MODELS:
            raise CalibrationError(f'unknown model {model!r}, expected one of {MODELS}')
        try:
            coeffs = np.asarray(data['coefficients'], dtype=float)
            rms, max_error = float(data['rms']), float(data['max_error'])
            n_points = data['n_points']
            if isinstance(n_points, bool) or int(n_points) != n_points:
                raise ValueError('n_points must be an integer')
            res = data.get('residuals')
            res = None if res is None else np.asarray(res, dtype=float).reshape(-1, 2)
            size = data.get('image_size')
            size = None if size is None else tuple(int(s) for s in size)
        except (TypeError, ValueError) as exc:
            raise CalibrationError(f'malformed calibration: {exc}') from None
        if not (math.isfinite(rms) and math.isfinite(max_error) and rms >= 0 and max_error >= 0):
            raise CalibrationError('rms and max_error must be finite and >= 0')
        if n_points < 3:
            raise CalibrationError(f'n_points must be >= 3, got {n_points}')
        if size is not None and (len(size) != 2 or min(size) <= 0):
            raise CalibrationError(f'image_size must be [width, height] > 0, got {size}')
        if res is not None and (len(res) != n_points or not np.all(np.isfinite(res))):
            raise CalibrationError('residuals must be n_points finite (dx, dy) pairs')
        kwargs = {'created': str(data['created'])} if data.get('created') else {}
        return cls(model, coeffs, rms, max_error, int(n_points), size, res, **kwargs)

    def to_yaml_string(self) -> str:
        """YAML text of :meth:`to_dict`."""
        return yaml.safe_dump(self.to_dict(), sort_keys=False)

    @classmethod
    def from_yaml_string(cls, text: str) -> Calibration:
        """Parse and validate YAML text (``yaml.safe_load``)."""
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise CalibrationError(f'invalid YAML: {exc}'.splitlines()[0]) from None
        return cls.from_dict(data)

    def to_yaml(self, path: str | os.PathLike) -> None:
        """Write the calibration to ``path``, atomically (a crash never leaves half a file)."""
        path = os.fspath(path)
        tmp = f'{path}.tmp'
        with open(tmp, 'w', encoding='utf-8') as f:
            f.write(self.to_yaml_string())
        os.replace(tmp, path)

    @classmethod
    def from_yaml(cls, path: str | os.PathLike) -> Calibration:
        """Load and validate a calibration file.

        Raises
        ------
        CalibrationError
            If the file is missing, unreadable, or not a valid calibration.
        """
        try:
            with open(os.fspath(path), encoding='utf-8') as f:
                text = f.read()
        except OSError as exc:
            raise CalibrationError(f'cannot read {path}: {exc.strerror}') from None
        return cls.from_yaml_string(text)


def _check_coefficients(model, c):
    if model not in MODELS:
        raise CalibrationError(f'unknown model {model!r}, expected one of {MODELS}')
    shape = (3, 3) if model == 'homography' else (2, 3)
    if c.shape != shape:
        raise CalibrationError(f'{model} needs coefficients of shape {shape}, got {c.shape}')
    if not np.all(np.isfinite(c)):
        raise CalibrationError('coefficients must be finite')
    m = c if model == 'homography' else np.vstack([c, [0.0, 0.0, 1.0]])
    if np.linalg.cond(m) > 1e12:
        raise CalibrationError('the map is singular (not invertible)')


def _apply(M, a, b):
    a_arr, b_arr = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    p = M @ np.vstack([a_arr.ravel(), b_arr.ravel(), np.ones(a_arr.size)])
    x, y = p[0] / p[2], p[1] / p[2]
    if a_arr.ndim == 0:
        return float(x[0]), float(y[0])
    return x.reshape(a_arr.shape), y.reshape(a_arr.shape)


def _validate(u, v, x, y, min_points):
    try:
        arrs = [np.asarray(a, dtype=float) for a in (u, v, x, y)]
    except (TypeError, ValueError):
        raise CalibrationError('points must be numeric') from None
    if any(a.ndim != 1 for a in arrs):
        raise CalibrationError('u, v, x, y must be one-dimensional')
    lengths = {a.size for a in arrs}
    if len(lengths) != 1:
        raise CalibrationError(f'u, v, x, y have different lengths {[a.size for a in arrs]}')
    n = arrs[0].size
    if n < min_points:
        raise CalibrationError(f'need at least {min_points} points, got {n}')
    if not all(np.all(np.isfinite(a)) for a in arrs):
        raise CalibrationError('points contain NaN or infinite values')
    for name, (p, q) in (('image', arrs[:2]), ('workspace', arrs[2:])):
        cond = _design_condition(p, q)
        if cond > MAX_CONDITION:
            raise CalibrationError(
                f'{name} points are collinear or coincident (condition number {cond:.3g})'
            )
    return arrs


def _design_condition(p, q):
    """Condition number of the design matrix [p q 1] after centring and scaling.

    Normalising first (Hartley) makes the number mean 'how collinear' rather than 'how far from
    the origin the pixels are'.
    """
    pq = np.column_stack([p, q])
    pq = pq - pq.mean(axis=0)
    scale = np.sqrt((pq**2).sum(axis=1).mean())
    if scale == 0:
        return math.inf
    A = np.column_stack([pq / scale, np.ones(len(p))])
    s = np.linalg.svd(A, compute_uv=False)
    return math.inf if s[-1] == 0 else float(s[0] / s[-1])


def _residuals(M, u, v, x, y):
    xh, yh = _apply(M, u, v)
    res = np.column_stack([x - xh, y - yh])
    err = np.hypot(res[:, 0], res[:, 1])
    return res, float(np.sqrt(np.mean(err**2))), float(err.max())


def fit_affine(u: ArrayLike, v: ArrayLike, x: ArrayLike, y: ArrayLike,
               image_size: tuple[int, int] | None = None, min_points: int = 3) -> Calibration:
    """Fit eq. (4) by two independent linear least-squares problems (S_xx and S_yy).

    Parameters
    ----------
    u, v : array_like, shape (N,)
        Image coordinates [px] of the tip.
    x, y : array_like, shape (N,)
        Workspace coordinates [m] of the tip (from the SCARA's kinematics).
    image_size : tuple of int, optional
        (width, height) [px], stored with the result.
    min_points : int
        Fewest points accepted (at least 3: three non-collinear points fix the six unknowns).

    Returns
    -------
    Calibration

    Raises
    ------
    CalibrationError
        Fewer than ``min_points`` points, mismatched lengths, non-finite values, collinear points.
    """
    u, v, x, y = _validate(u, v, x, y, max(3, min_points))
    A = np.column_stack([u, v, np.ones_like(u)])
    ax, *_ = np.linalg.lstsq(A, x, rcond=None)
    ay, *_ = np.linalg.lstsq(A, y, rcond=None)
    C = np.vstack([ax, ay])
    res, rms, mx = _residuals(np.vstack([C, [0, 0, 1]]), u, v, x, y)
    return Calibration('affine', C, rms, mx, u.size, image_size, res)


def fit_homography(u: ArrayLike, v: ArrayLike, x: ArrayLike, y: ArrayLike,
                   image_size: tuple[int, int] | None = None,
                   min_points: int = 4) -> Calibration:
    """Fit a plane-to-plane homography (``cv2.findHomography``, method 0: all points, DLT + LM).

    Exact for a tilted, distortion-free camera viewing the tip plane.  Same arguments and errors
    as :func:`fit_affine`; at least 4 points.
    """
    u, v, x, y = _validate(u, v, x, y, max(4, min_points))
    H, _ = cv2.findHomography(np.column_stack([u, v]), np.column_stack([x, y]), 0)
    if H is None or not np.all(np.isfinite(H)) or abs(H[2, 2]) < 1e-12:
        raise CalibrationError('homography fit failed (degenerate point configuration)')
    H = H / H[2, 2]
    res, rms, mx = _residuals(H, u, v, x, y)
    return Calibration('homography', H, rms, mx, u.size, image_size, res)


def fit_affine_ransac(u: ArrayLike, v: ArrayLike, x: ArrayLike, y: ArrayLike,
                      image_size: tuple[int, int] | None = None, min_points: int = 3,
                      threshold: float = 0.002) -> Calibration:
    """Robust affine fit (``cv2.estimateAffine2D`` with RANSAC, then refined on the inliers).

    Parameters
    ----------
    threshold : float
        Inlier distance in the workspace [m].

    Notes
    -----
    ``rms`` and ``max_error`` are over the inliers; ``residuals`` covers every point so the
    outliers stay visible.
    """
    u, v, x, y = _validate(u, v, x, y, max(3, min_points))
    A, inl = cv2.estimateAffine2D(np.column_stack([u, v]), np.column_stack([x, y]),
                                  method=cv2.RANSAC, ransacReprojThreshold=float(threshold),
                                  maxIters=2000, confidence=0.999, refineIters=10)
    if A is None:
        raise CalibrationError('RANSAC affine fit failed')
    inl = inl.ravel().astype(bool)
    if inl.sum() < 3:
        raise CalibrationError(f'RANSAC kept only {int(inl.sum())} inliers')
    M = np.vstack([A, [0, 0, 1]])
    res, _, _ = _residuals(M, u, v, x, y)
    err = np.hypot(res[inl, 0], res[inl, 1])
    cal = Calibration('affine_ransac', A, float(np.sqrt(np.mean(err**2))), float(err.max()),
                      u.size, image_size, res)
    cal.inliers = inl
    return cal


def fit(u: ArrayLike, v: ArrayLike, x: ArrayLike, y: ArrayLike, model: str = 'affine',
        image_size: tuple[int, int] | None = None, min_points: int = 3,
        **kwargs: Any) -> Calibration:
    """Fit the named model: 'affine' (eq. 4), 'homography' or 'affine_ransac'."""
    fits = {'affine': fit_affine, 'homography': fit_homography, 'affine_ransac': fit_affine_ransac}
    if model not in fits:
        raise CalibrationError(f'unknown model {model!r}, expected one of {MODELS}')
    if model == 'homography':
        min_points = max(4, min_points)
    return fits[model](u, v, x, y, image_size=image_size, min_points=min_points, **kwargs)


def grid_points(n: int = 5,
                extent: tuple[float, float, float, float] = (-0.15, 0.15, -0.15, 0.15)
                ) -> np.ndarray:
    """The n x n grid of workspace targets the SCARA tip visits during calibration.

    Parameters
    ----------
    n : int
        Points per side (5 gives the paper's 25 points).
    extent : tuple of float
        (x_min, x_max, y_min, y_max) [m].

    Returns
    -------
    ndarray, shape (n * n, 2)
        (x, y) [m], row by row (y outer, x inner) so consecutive targets are neighbours.
    """
    if int(n) != n or n < 2:
        raise ValueError(f'n must be an integer >= 2, got {n}')
    x0, x1, y0, y1 = (float(e) for e in extent)
    if not (x1 > x0 and y1 > y0):
        raise ValueError(f'extent must have x_max > x_min and y_max > y_min, got {extent}')
    xs, ys = np.linspace(x0, x1, int(n)), np.linspace(y0, y1, int(n))
    X, Y = np.meshgrid(xs, ys)
    return np.column_stack([X.ravel(), Y.ravel()])


class CalibrationStore:
    """Holds the active calibration; a failed fit or load leaves it untouched.

    Parameters
    ----------
    active : Calibration, optional
    """

    def __init__(self, active: Calibration | None = None) -> None:
        self._active = active
        self._previous = None

    @property
    def active(self) -> Calibration | None:
        """The calibration in use, or None."""
        return self._active

    @property
    def previous(self) -> Calibration | None:
        """The calibration replaced by the last successful update, or None."""
        return self._previous

    def set(self, calibration: Calibration) -> Calibration:
        """Make ``calibration`` active, keeping the old one as :attr:`previous`."""
        if not isinstance(calibration, Calibration):
            raise TypeError('expected a Calibration')
        self._previous, self._active = self._active, calibration
        return calibration

    def fit(self, u: ArrayLike, v: ArrayLike, x: ArrayLike, y: ArrayLike, model: str = 'affine',
            **kwargs: Any) -> Calibration:
        """Fit and activate; on :class:`CalibrationError` the active calibration is kept."""
        return self.set(fit(u, v, x, y, model=model, **kwargs))

    def load(self, path: str | os.PathLike) -> Calibration:
        """Load a YAML file and activate it; on error the active calibration is kept."""
        return self.set(Calibration.from_yaml(path))

    def rollback(self) -> Calibration | None:
        """Reactivate the previous calibration (if any)."""
        if self._previous is not None:
            self._active, self._previous = self._previous, self._active
        return self._active
