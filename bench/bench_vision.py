"""Time detection + pixel->workspace mapping per 640x480 frame.

Usage: python bench/bench_vision.py [--frames 1000] [--out result.json]

Frames are rendered beforehand (random tip positions, sensor noise sigma 2, 10 mm marker), so only
the vision work is timed.  A share of them (--occluded) carries a dark bar over the marker, which
takes the slower rim-fit path.
"""

import argparse
import platform
import time

from bench_common import loadavg, report
import cv2
import numpy as np
from pendulum_sim.core.camera import PinholeCamera
from pendulum_vision.core.calibration import fit_affine, grid_points
from pendulum_vision.core.detection import detect_marker


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--frames', type=int, default=1000)
    ap.add_argument('--distinct', type=int, default=100, help='distinct frames rendered')
    ap.add_argument('--occluded', type=float, default=0.0, help='fraction of occluded frames')
    ap.add_argument('--out', default=None, help='JSON file to write')
    args = ap.parse_args(argv)

    cam = PinholeCamera()
    rng = np.random.default_rng(0)
    xy = grid_points()
    uv = cam.project(np.column_stack([xy, np.zeros(len(xy))]))
    cal = fit_affine(uv[:, 0], uv[:, 1], xy[:, 0], xy[:, 1])
    tips = np.column_stack([rng.uniform(-0.3, 0.3, args.distinct),
                            rng.uniform(-0.22, 0.22, args.distinct), np.zeros(args.distinct)])
    frames, truth = [], []
    for k, p in enumerate(tips):
        u, v = cam.project(p)[0]
        occ = (u + 3.2, v - 20, u + 30, v + 20) if k < args.occluded * args.distinct else None
        frames.append(cam.render(p, rng, occlusion=occ))
        truth.append(p[:2])
    times, err = [], []
    for i in range(args.frames):
        k = i % args.distinct
        t0 = time.perf_counter()
        d = detect_marker(frames[k])
        x, y = cal.to_workspace(d.u, d.v)
        times.append(time.perf_counter() - t0)
        err.append(np.hypot(x - truth[k][0], y - truth[k][1]))
    # Baseline in the same run: the plainest full-frame detector (threshold, connected
    # components, centroid of the largest blob) and the same mapping.
    base = []
    for i in range(args.frames):
        k = i % args.distinct
        t0 = time.perf_counter()
        _, mask = cv2.threshold(frames[k], 140, 255, cv2.THRESH_BINARY)
        n, _, stats, cents = cv2.connectedComponentsWithStats(mask)
        if n > 1:
            j = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
            cal.to_workspace(cents[j][0], cents[j][1])
        base.append(time.perf_counter() - t0)
    b = np.asarray(base) * 1e3
    t = np.asarray(times) * 1e3
    res = {
        'frames': args.frames,
        'image': [cam.width, cam.height],
        'occluded_fraction': args.occluded,
        'mean_ms': float(t.mean()),
        'p50_ms': float(np.percentile(t, 50)),
        'p99_ms': float(np.percentile(t, 99)),
        'max_ms': float(t.max()),
        'workspace_error_mean_mm': float(np.nanmean(err) * 1e3),
        'workspace_error_max_mm': float(np.nanmax(err) * 1e3),
        'baseline_full_frame_threshold_components': {
            'mean_ms': float(b.mean()), 'p50_ms': float(np.percentile(b, 50)),
            'p99_ms': float(np.percentile(b, 99)), 'max_ms': float(b.max())},
        'loadavg': loadavg(),
        'python': platform.python_version(),
        'opencv': cv2.__version__,
        'numpy': np.__version__,
        'machine': platform.machine(),
        'cv2_threads': cv2.getNumThreads(),
    }
    return report(res, print_result, args.out)


def print_result(res, log=print):
    log(f"Benchmark 5 - vision ({res['frames']} frames {res['image'][0]}x{res['image'][1]}, "
        f"{res['occluded_fraction']:.0%} occluded, load {res['loadavg']})")
    log(f"  {'detector':<44} {'mean':>7} {'p50':>7} {'p99':>7} {'max':>7}  [ms per frame]")
    b = res['baseline_full_frame_threshold_components']
    log(f"  {'detect_marker + mapping':<44} {res['mean_ms']:7.3f} {res['p50_ms']:7.3f} "
        f"{res['p99_ms']:7.3f} {res['max_ms']:7.3f}")
    log(f"  {'baseline: full-frame threshold + components':<44} {b['mean_ms']:7.3f} "
        f"{b['p50_ms']:7.3f} {b['p99_ms']:7.3f} {b['max_ms']:7.3f}")
    log(f"  workspace error mean {res['workspace_error_mean_mm']:.2f} mm, "
        f"max {res['workspace_error_max_mm']:.2f} mm")


if __name__ == '__main__':
    main()
