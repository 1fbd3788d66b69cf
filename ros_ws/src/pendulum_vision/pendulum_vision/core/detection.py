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

:class:`MarkerTracker` runs the same pipeline on a region of interest around the previous
detection and searches the whole frame only to acquire or re-acquire the marker; its results are
those of :func:`detect_marker` on the whole frame (see the class).

Nothing here imports rclpy.
"""

from dataclasses import dataclass
import math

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
    img = _mono8(image)
    if cfg.threshold == 0:
        med = float(np.median(img[::4, ::4]))  # a sparse sample is plenty for the background
        peak = float(cv2.GaussianBlur(img, (3, 3), 0).max())  # ignore single-pixel noise
        if peak - med < cfg.min_contrast:
            return _not_found('no blob (low contrast)')
        thr, mask = cv2.threshold(img, int(round(0.5 * (med + peak))) - 1, 255, cv2.THRESH_BINARY)
    else:
        thr, mask = _fixed_threshold(img, cfg)
    return _detect_in(img, mask, thr, cfg)


def _mono8(image):
    img = np.asarray(image)
    if img.ndim != 2 or img.dtype != np.uint8:
        raise ValueError(f'expected a mono8 image (H, W) uint8, got {img.dtype} {img.shape}')
    return img


def _fixed_threshold(img, cfg):
    return cv2.threshold(img, int(cfg.threshold) - 1, 255, cv2.THRESH_BINARY)


def _detect_in(img, mask, thr, cfg, origin=(0, 0), frame=None):
    """Steps 2-5 of the pipeline on ``img`` and its thresholded ``mask``.

    ``img`` may be a region of a frame of shape ``frame`` whose corner is at ``origin``
    (u, v) [px]: coordinates are then reported in the frame, and a marker whose working window
    (its bounding box plus 8 px) the region cuts where the frame does not is refused, since
    the window on the whole frame would hold pixels the region does not.
    """
    ou, ov = origin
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
            # In frame coordinates: the float32 circle of a region's coordinates could round
            # differently from the frame's.
            pts = np.vstack([_outline(*_crop(labels == g, stats[g], origin))
                             for g in (*group, k)])
            pts = pts.astype(np.float32)
            (_, _), rad = cv2.minEnclosingCircle(pts)
            if rad <= cfg.merge_radius:
                group.append(k)
            else:
                return _not_found('ambiguous: several blobs', keep.size)
    # Work in a window around the marker: whole-frame array passes would dominate the time.
    x0 = min(stats[g, cv2.CC_STAT_LEFT] for g in group) - 8
    y0 = min(stats[g, cv2.CC_STAT_TOP] for g in group) - 8
    x1 = max(stats[g, cv2.CC_STAT_LEFT] + stats[g, cv2.CC_STAT_WIDTH] for g in group) + 8
    y1 = max(stats[g, cv2.CC_STAT_TOP] + stats[g, cv2.CC_STAT_HEIGHT] for g in group) + 8
    if frame is not None:
        h, w = mask.shape
        if ((x0 < 0 < ou) or (y0 < 0 < ov) or (x1 > w and ou + w < frame[1])
                or (y1 > h and ov + h < frame[0])):
            return _not_found('marker at the border of the region', keep.size)
    x0, y0 = max(x0, 0), max(y0, 0)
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
            # One integer offset to the frame: (u + x0) + ou could round differently.
            return Detection(True, u + (x0 + ou), v + (y0 + ov), area,
                             float(np.sqrt(area / np.pi)), fill, 'centroid', '', keep.size)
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
    return Detection(True, float(u) + (x0 + ou), float(v) + (y0 + ov), area, float(r + 0.5),
                     float(frac * fill), 'circle_fit', '', keep.size)


def _crop(mask, stat, origin=(0, 0)):
    """A component's bounding box of ``mask`` and its (u, v) offset (plus ``origin``)."""
    x, y = stat[cv2.CC_STAT_LEFT], stat[cv2.CC_STAT_TOP]
    w, h = stat[cv2.CC_STAT_WIDTH], stat[cv2.CC_STAT_HEIGHT]
    return mask[y : y + h, x : x + w], (x + origin[0], y + origin[1])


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


# Beyond the marker's bounding box the pipeline reads a window of 8 px (_detect_in), and the
# bounding box reaches a pixel past the radius.
_WINDOW_PAD = 10

# A region covering more of the frame than this share saves nothing worth its bookkeeping: the
# frame is searched whole instead.
_MAX_REGION_SHARE = 0.5

# [px] A 0.5 m rod's tip falling from upright reaches ~4 m/s: 16 px per frame at the camera
# node's default 200 Hz and 800 px per metre (f = 800 px, 1 m above the tip plane), 32 px at the
# spherical experiment's 100 Hz (docs/vision.md).
DEFAULT_ROI_MARGIN = 32.0


def _brightest_outside(img, box):
    """Largest grey level of ``img`` outside ``box`` = (u0, v0, u1, v1), 0 if there is none."""
    u0, v0, u1, v1 = box
    parts = (img[:v0], img[v1:], img[v0:v1, :u0], img[v0:v1, u1:])
    return max(int(part.max()) if part.size else 0 for part in parts)


class MarkerTracker:
    """:func:`detect_marker` on a region of interest around the previous detection.

    The region is a square around the last centre, half-width ``radius + margin`` plus the
    pipeline's working window, so a marker that moved at most ``margin`` px since the last frame
    lies in it with everything the detector reads around it. The whole frame is searched (and the
    result is :func:`detect_marker`'s) when there is no previous detection (the first frame, the
    marker lost in the last one), when the automatic threshold is configured (it depends on the
    whole frame), when the region would cover most of the frame, and whenever the region cannot
    stand for the frame:

    * any pixel at or above the threshold outside the region (the marker left it, a second marker
      or a glint appeared: on the whole frame these make a different marker, an ambiguous or a
      refused frame) -- one pass for the brightest pixel there, far cheaper than the labelling;
    * no marker found in the region;
    * the marker's working window cut by the region's border (not by the frame's).

    With every above-threshold pixel in the region the region's components are the frame's, in
    the same order, and the detector reads the same pixels around them: the detection is the one
    :func:`detect_marker` returns for the whole frame, to the bit.

    Parameters
    ----------
    config : DetectorConfig, optional
    margin : float, optional
        Largest plausible motion of the marker's centre between two frames [px]; 0 searches every
        frame whole.

    Attributes
    ----------
    last : Detection or None
        The previous frame's detection when it found the marker.
    region_frames, full_frames : int
        Frames answered from the region and from a whole-frame search.
    """

    def __init__(self, config: DetectorConfig | None = None,
                 margin: float = DEFAULT_ROI_MARGIN) -> None:
        if not (math.isfinite(margin) and margin >= 0.0):
            raise ValueError(f'MarkerTracker: margin must be a finite number >= 0 px, got '
                             f'{margin!r}')
        self.config = config or DetectorConfig()
        self.margin = float(margin)
        self.last: Detection | None = None
        self.region_frames = 0
        self.full_frames = 0

    def reset(self) -> None:
        """Forget the previous detection: the next frame is searched whole."""
        self.last = None

    def region(self, shape: tuple[int, int]) -> tuple[int, int, int, int] | None:
        """The region ``(u0, v0, u1, v1)`` [px, end exclusive] to search next in a frame of
        ``shape`` (H, W), or None for the whole frame."""
        last = self.last
        if last is None or self.margin <= 0.0 or self.config.threshold == 0:
            return None
        if not all(map(math.isfinite, (last.u, last.v, last.radius))):
            return None
        h, w = shape
        half = math.ceil(last.radius + self.margin) + _WINDOW_PAD
        u, v = int(round(last.u)), int(round(last.v))
        u0, v0 = max(u - half, 0), max(v - half, 0)
        u1, v1 = min(u + half + 1, w), min(v + half + 1, h)
        if u0 >= u1 or v0 >= v1 or (u1 - u0) * (v1 - v0) > _MAX_REGION_SHARE * h * w:
            return None
        return u0, v0, u1, v1

    def detect(self, image: np.ndarray) -> Detection:
        """The marker in one frame (mono8, shape (H, W)); see the class for where it looks.

        Returns
        -------
        Detection
            As :func:`detect_marker` on the whole frame.
        """
        img = _mono8(image)
        box = self.region(img.shape)
        det = None
        if box is not None:
            u0, v0, u1, v1 = box
            if _brightest_outside(img, box) < self.config.threshold:
                # Thresholding is per pixel: the region's mask is the frame's mask cut out.
                crop = img[v0:v1, u0:u1]
                thr, sub = _fixed_threshold(crop, self.config)
                det = _detect_in(crop, sub, thr, self.config, (u0, v0), img.shape)
                if not det.found:
                    det = None
            if det is None:
                det = detect_marker(img, self.config)
                self.full_frames += 1
            else:
                self.region_frames += 1
        else:
            det = detect_marker(img, self.config)
            self.full_frames += 1
        self.last = det if det.found else None
        return det
