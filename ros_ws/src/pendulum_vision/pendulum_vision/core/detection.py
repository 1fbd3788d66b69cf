"""Detection of the bright tip marker in a mono8 frame, with a sub-pixel centre.

Pipeline (OpenCV throughout):

1. threshold the frame (a fixed grey level, or Otsu) and label the connected components
   (``cv2.connectedComponentsWithStats``);
2. drop components smaller than ``min_area`` (noise, specular glints) and refuse frames with no
   component, a too large one, or several far-apart candidates of comparable size (ambiguous:
   reporting either would risk a wrong position, which is worse for the regulator than a missed
   frame the observer can bridge);
3. components close enough to be one marker cut by an occluder are merged;
4. the centre is the intensity-weighted centroid of the background-subtracted grey levels in a
   window around the blob (the anti-aliased rim carries the sub-pixel information a binary
   centroid throws away);
5. if the blob is not round (fill ratio of its enclosing circle too low: partial occlusion), the
   centre comes instead from a RANSAC circle fit to the blob's outline, whose occluded edge is an
   outlier to the circle through the visible rim.

Nothing here imports rclpy.
"""

from dataclasses import dataclass

import cv2
import numpy as np
from pendulum_common.core.spec import Specified, document_fields, field_spec


@document_fields
@dataclass(frozen=True)
class DetectorConfig(Specified):
    """Tuning of :func:`detect_marker`, validated at construction.

    ``threshold = 0`` selects an automatic threshold half-way between the frame's median
    (background) and its peak, provided the peak stands ``min_contrast`` above the median.
    (Otsu's method does not fit: the marker is a few hundred pixels of a 300 000-pixel frame,
    and Otsu splits the background.) ``min_area < max_area`` is required too.
    """

    threshold: int = field_spec(140, range=(0, 255), description=(
        'Grey level separating marker from background (1-255); 0 = automatic'))
    min_area: int = field_spec(12, unit='px', range=(1, None), description=(
        'Smallest accepted marker area'))
    max_area: int = field_spec(20000, unit='px', range=(1, None), description=(
        'Largest accepted marker area'))
    ambiguity_ratio: float = field_spec(0.2, range=(0.0, 1.0), open='low', description=(
        'A second candidate above this fraction of the largest makes the frame ambiguous'))
    merge_radius: float = field_spec(40.0, unit='px', range=(0.0, None), description=(
        'Candidates all inside a circle of this radius are one occluded marker'))
    min_fill: float = field_spec(0.75, range=(0.0, 1.0), open='low', description=(
        'Blob area over its enclosing circle area below which the marker counts as occluded '
        'and its centre is fitted to the visible rim'))
    min_inlier_fraction: float = field_spec(0.5, range=(0.0, 1.0), open='low', description=(
        'Fraction of the outline the rim circle must explain for an occluded marker'))
    max_rim_deviation: float = field_spec(1.5, unit='px', range=(0.0, None), open='low',
                                          description=('Largest distance of a rim pixel from '
                                                       'the median rim radius, whole marker'))
    min_arc: float = field_spec(np.pi, unit='rad', range=(0.0, 2 * np.pi), open='low',
                                description=("Angle of the rim the circle's inliers must span "
                                             '(pi: at least half the rim seen)'))
    min_contrast: int = field_spec(50, range=(0, 255), description=(
        'Peak-over-median grey levels required by the automatic threshold'))

    def __post_init__(self):
        super().__post_init__()
        if not self.min_area < self.max_area:
            raise ValueError(f'DetectorConfig: need min_area < max_area, got {self.min_area}, '
                             f'{self.max_area}')

    def validate(self) -> 'DetectorConfig':
        """The configuration itself (it is validated at construction; kept for callers)."""
        return self


@dataclass(frozen=True)
class Detection:
    """Result of :func:`detect_marker`.

    Attributes
    ----------
    found : bool
        False when no trustworthy marker was seen; ``u``, ``v`` are then NaN.
    u, v : float
        Sub-pixel centre [px] (OpenCV convention: pixel centres at integers).
    area : float
        Blob area above threshold [px].
    radius : float
        Estimated marker radius [px].
    quality : float
        0..1; the fill ratio for a round blob, the rim-fit inlier fraction (times the fill ratio)
        for an occluded one; 0 when not found.
    method : str
        'centroid', 'circle_fit' or '' (not found).
    reason : str
        Why the marker was not found ('' when found).
    n_candidates : int
        Number of blobs above ``min_area``.
    """

    found: bool
    u: float = float('nan')
    v: float = float('nan')
    area: float = 0.0
    radius: float = 0.0
    quality: float = 0.0
    method: str = ''
    reason: str = ''
    n_candidates: int = 0


def _not_found(reason, n=0, area=0.0):
    return Detection(found=False, reason=reason, n_candidates=n, area=float(area))


def detect_marker(image: np.ndarray, config: DetectorConfig | None = None) -> Detection:
    """Find the tip marker and its sub-pixel centre.

    Parameters
    ----------
    image : ndarray, uint8, shape (H, W)
        Mono8 frame.
    config : DetectorConfig, optional

    Returns
    -------
    Detection
    """
    cfg = config or DetectorConfig()
    img = np.asarray(image)
    if img.ndim != 2 or img.dtype != np.uint8:
        raise ValueError(f'expected a mono8 image (H, W) uint8, got {img.dtype} {img.shape}')
    if cfg.threshold == 0:
        med = float(np.median(img[::4, ::4]))  # a sparse sample is plenty for the background
        peak = float(cv2.GaussianBlur(img, (3, 3), 0).max())  # ignore single-pixel noise
        if peak - med < cfg.min_contrast:
            return _not_found('no blob (low contrast)')
        thr, mask = cv2.threshold(img, int(round(0.5 * (med + peak))) - 1, 255, cv2.THRESH_BINARY)
    else:
        thr, mask = cv2.threshold(img, int(cfg.threshold) - 1, 255, cv2.THRESH_BINARY)
    n, labels, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8)
    areas = stats[1:, cv2.CC_STAT_AREA]
    keep = np.flatnonzero(areas >= cfg.min_area) + 1
    if keep.size == 0:
        return _not_found('no blob' if n <= 1 else 'blob too small', 0, areas.max(initial=0))
    keep = keep[np.argsort(-stats[keep, cv2.CC_STAT_AREA])]
    if stats[keep[0], cv2.CC_STAT_AREA] > cfg.max_area:
        return _not_found('blob too large', keep.size, stats[keep[0], cv2.CC_STAT_AREA])

    group = [keep[0]]
    if keep.size > 1:
        # Pieces of one marker split by a thin occluder lie within a marker's size of each other;
        # separate markers (or reflections) do not.
        rivals = keep[1:][stats[keep[1:], cv2.CC_STAT_AREA] >= cfg.ambiguity_ratio
                          * stats[keep[0], cv2.CC_STAT_AREA]]
        for k in rivals:
            pts = np.vstack([_outline(*_crop(labels == g, stats[g])) for g in (*group, k)])
            pts = pts.astype(np.float32)
            (_, _), rad = cv2.minEnclosingCircle(pts)
            if rad <= cfg.merge_radius:
                group.append(k)
            else:
                return _not_found('ambiguous: several blobs', keep.size)
    # Work in a window around the marker: whole-frame array passes would dominate the time.
    x0 = max(min(stats[g, cv2.CC_STAT_LEFT] for g in group) - 8, 0)
    y0 = max(min(stats[g, cv2.CC_STAT_TOP] for g in group) - 8, 0)
    x1 = max(stats[g, cv2.CC_STAT_LEFT] + stats[g, cv2.CC_STAT_WIDTH] for g in group) + 8
    y1 = max(stats[g, cv2.CC_STAT_TOP] + stats[g, cv2.CC_STAT_HEIGHT] for g in group) + 8
    win = labels[y0:y1, x0:x1]
    img = img[y0:y1, x0:x1]
    blob = np.isin(win, group) if len(group) > 1 else win == group[0]
    area = float(blob.sum())
    outline = _outline(blob)
    (_, _), r_enc = cv2.minEnclosingCircle(outline.astype(np.float32))
    # The outline runs through the centres of the rim pixels: half a pixel inside the edge.
    r_enc += 0.5
    fill = min(1.0, area / (np.pi * r_enc**2))

    if fill >= cfg.min_fill and len(group) == 1:
        u, v = _weighted_centroid(img, blob, thr)
        # A bite out of the rim hardly changes the fill ratio but leaves rim pixels much closer
        # to the centroid than the others: then the centroid is biased and the rim fit is used.
        radii = np.hypot(outline[:, 0] - u, outline[:, 1] - v)
        if np.abs(radii - np.median(radii)).max() <= cfg.max_rim_deviation:
            return Detection(True, u + x0, v + y0, area, float(np.sqrt(area / np.pi)), fill,
                             'centroid', '', keep.size)
        fill = min(fill, cfg.min_fill - 1e-3)  # quality below a whole marker's

    fit = _ransac_circle(outline.astype(float), tol=0.9, seed=int(area))
    if fit is None:
        return _not_found('occluded: no rim circle', keep.size, area)
    # The outline is quantised to whole pixels; move each point to where the grey level crosses
    # half-way between background and marker along the ray from the rough centre, then refit.
    rim = _subpixel_rim(img, blob, outline.astype(float), fit[0])
    refit = _ransac_circle(rim, tol=0.35, seed=int(area) + 1) if rim is not None else None
    if refit is not None:
        fit = (refit[0], refit[1] - 0.5, *refit[2:])
    (u, v), r, inliers, arc = fit
    frac = inliers / len(outline)
    if frac < cfg.min_inlier_fraction or r > 2.0 * r_enc or np.pi * r**2 < cfg.min_area:
        return _not_found('occluded: rim circle not trusted', keep.size, area)
    if arc < cfg.min_arc:
        return _not_found('occluded: too little rim visible', keep.size, area)
    # Every piece must lie inside the circle: two markers merged by proximity do not.
    ys, xs = np.nonzero(blob)
    if np.mean(np.hypot(xs - u, ys - v) <= r + 1.5) < 0.98:
        return _not_found('ambiguous: blobs not on one circle', keep.size, area)
    return Detection(True, float(u) + x0, float(v) + y0, area, float(r + 0.5), float(frac * fill),
                     'circle_fit', '', keep.size)


def _crop(mask, stat):
    """A component's bounding box of ``mask`` and its (u, v) offset."""
    x, y = stat[cv2.CC_STAT_LEFT], stat[cv2.CC_STAT_TOP]
    w, h = stat[cv2.CC_STAT_WIDTH], stat[cv2.CC_STAT_HEIGHT]
    return mask[y : y + h, x : x + w], (x, y)


def _outline(mask, offset=(0, 0)):
    """Outer contour pixels of a binary mask, shape (M, 2) as (u, v)."""
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_NONE, offset=tuple(int(o) for o in offset))
    return np.vstack([c.reshape(-1, 2) for c in contours])


def _weighted_centroid(img, blob, thr):
    """Intensity-weighted centroid of the blob and its anti-aliased rim.

    The weights are grey level minus the local background (median of a ring around the blob),
    clipped at zero, over the blob dilated by two pixels: the rim pixels partly covered by the
    marker carry the sub-pixel position.
    """
    x, y, w, h = cv2.boundingRect(blob.astype(np.uint8))
    pad = 4
    i0, i1 = max(y - pad, 0), min(y + h + pad, img.shape[0])
    j0, j1 = max(x - pad, 0), min(x + w + pad, img.shape[1])
    sub = img[i0:i1, j0:j1].astype(np.float64)
    m = blob[i0:i1, j0:j1].astype(np.uint8)
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (5, 5))
    near = cv2.dilate(m, kernel).astype(bool)
    ring = cv2.dilate(m, kernel, iterations=2).astype(bool) & ~near
    bg = float(np.median(sub[ring])) if ring.any() else 0.0
    wgt = np.where(near, np.clip(sub - bg, 0.0, None), 0.0)
    mom = cv2.moments(wgt.astype(np.float32), binaryImage=False)
    if mom['m00'] <= 0:
        ys, xs = np.nonzero(m)
        return float(xs.mean() + j0), float(ys.mean() + i0)
    return float(mom['m10'] / mom['m00'] + j0), float(mom['m01'] / mom['m00'] + i0)


def _subpixel_rim(img, blob, outline, centre):
    """Sub-pixel rim points: the half-level crossing along rays from ``centre``.

    Returns an (M, 2) array, or None when the levels cannot be estimated.
    """
    inner = img[cv2.erode(blob.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)]
    x, y, w, h = cv2.boundingRect(blob.astype(np.uint8))
    i0, i1 = max(y - 6, 0), min(y + h + 6, img.shape[0])
    j0, j1 = max(x - 6, 0), min(x + w + 6, img.shape[1])
    sub = img[i0:i1, j0:j1]
    out = ~cv2.dilate(blob[i0:i1, j0:j1].astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    if inner.size < 3 or not out.any():
        return None
    hi = float(np.median(inner))
    lo = float(np.median(sub[out]))
    level = 0.5 * (hi + lo)
    d = outline - centre
    n = d / np.maximum(np.hypot(*d.T), 1e-9)[:, None]
    s = np.arange(-2.0, 2.01, 0.25)
    pts = outline[:, None, :] + s[None, :, None] * n[:, None, :]
    vals = cv2.remap(img.astype(np.float32), pts[..., 0].astype(np.float32),
                     pts[..., 1].astype(np.float32), cv2.INTER_LINEAR,
                     borderMode=cv2.BORDER_REPLICATE)
    rim = []
    for k in range(len(outline)):
        prof = vals[k]
        # First descending crossing of the half level walking outwards along the ray.
        idx = np.flatnonzero((prof[:-1] >= level) & (prof[1:] < level))
        if idx.size == 0:
            continue
        j = idx[0]
        f = (prof[j] - level) / (prof[j] - prof[j + 1])
        rim.append(pts[k, j] + f * (pts[k, j + 1] - pts[k, j]))
    return np.asarray(rim) if len(rim) >= 6 else None


def _circle_lsq(p):
    """Algebraic (Kasa) circle fit; returns centre (2,), radius or None if degenerate."""
    A = np.column_stack([2 * p[:, 0], 2 * p[:, 1], np.ones(len(p))])
    b = (p**2).sum(axis=1)
    sol, *_ = np.linalg.lstsq(A, b, rcond=None)
    r2 = sol[2] + sol[0] ** 2 + sol[1] ** 2
    if not np.isfinite(r2) or r2 <= 0:
        return None
    return sol[:2], float(np.sqrt(r2))


def _ransac_circle(p, iters=60, tol=0.9, seed=0):
    """RANSAC circle through the outline points; the occluder's straight edge is the outlier."""
    if len(p) < 6:
        return None
    rng = np.random.default_rng(seed)
    best = None
    for _ in range(iters):
        s = p[rng.choice(len(p), 3, replace=False)]
        fit = _circle_lsq(s)
        if fit is None:
            continue
        c, r = fit
        inl = np.abs(np.hypot(*(p - c).T) - r) < tol
        if best is None or inl.sum() > best.sum():
            best = inl
    if best is None or best.sum() < 6:
        return None
    fit = _circle_lsq(p[best])
    if fit is None:
        return None
    c, r = fit
    # Angle the inliers span around the centre: 2 pi minus the largest gap between them.
    ang = np.sort(np.arctan2(*(p[best] - c).T[::-1]))
    gaps = np.diff(np.r_[ang, ang[0] + 2 * np.pi])
    return c, r, int(best.sum()), float(2 * np.pi - gaps.max())
