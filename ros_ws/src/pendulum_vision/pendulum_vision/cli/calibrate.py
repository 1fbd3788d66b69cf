"""``calibrate``: fit the camera -> workspace map from a CSV of corresponding points.

Usage::

    calibrate --points points.csv --out calibration.yaml [--model affine|homography|affine_ransac]

The CSV has a header ``u,v,x,y`` (pixels, metres; any column order) and one point per row.  The
fit (coefficients, RMS and max residual, per point residuals) is printed as JSON on stdout and
the calibration written as YAML.  Bad input exits with status 2 and a one-line message on stderr.
"""

import argparse
import csv
import json
import math
import os
import sys

from pendulum_vision.core.calibration import MODELS, CalibrationError, fit

_COLUMNS = ('u', 'v', 'x', 'y')


class _InputError(Exception):
    pass


def read_points(path: str | os.PathLike) -> list[list[float]]:
    """Read a ``u,v,x,y`` CSV; returns four lists of floats.

    Raises
    ------
    _InputError
        Missing file, bad header, wrong row length, non-numeric or non-finite value.
    """
    try:
        with open(path, newline='', encoding='utf-8') as f:
            rows = list(csv.reader(f))
    except OSError as exc:
        raise _InputError(f'cannot read {path}: {exc.strerror}') from None
    except UnicodeDecodeError:
        raise _InputError(f'{path} is not a text CSV file') from None
    rows = [r for r in rows if r and any(c.strip() for c in r)]
    if not rows:
        raise _InputError(f'{path} is empty')
    header = [c.strip().lower() for c in rows[0]]
    if sorted(header) != sorted(_COLUMNS):
        raise _InputError(f'{path}: header must be u,v,x,y, got {",".join(header)}')
    idx = [header.index(c) for c in _COLUMNS]
    cols = [[] for _ in _COLUMNS]
    for lineno, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise _InputError(f'{path}:{lineno}: expected {len(header)} fields, got {len(row)}')
        for col, i in zip(cols, idx, strict=True):
            try:
                val = float(row[i])
            except ValueError:
                raise _InputError(f'{path}:{lineno}: not a number: {row[i]!r}') from None
            if not math.isfinite(val):
                raise _InputError(f'{path}:{lineno}: not finite: {row[i]!r}')
            col.append(val)
    return cols


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        # One line, like the other input errors, rather than argparse's usage block.
        self.exit(2, f'{self.prog}: error: {message}\n')


def _parser():
    p = _Parser(
        prog='calibrate', description='Fit the camera-to-workspace map (eq. 4) from u,v,x,y points.'
    )
    p.add_argument('--points', required=True, help='CSV with header u,v,x,y (px, px, m, m)')
    p.add_argument('--out', required=True, help='calibration YAML to write')
    p.add_argument('--model', default='affine', choices=MODELS, help='map to fit (default affine)')
    p.add_argument('--width', type=int, default=None, help='image width [px], stored')
    p.add_argument('--height', type=int, default=None, help='image height [px], stored')
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (0 success, 2 bad input)."""
    args = _parser().parse_args(argv)
    size = (args.width, args.height) if args.width and args.height else None
    try:
        u, v, x, y = read_points(args.points)
        cal = fit(u, v, x, y, model=args.model, image_size=size)
        cal.to_yaml(args.out)
    except (_InputError, CalibrationError) as exc:
        print(f'calibrate: error: {exc}', file=sys.stderr)
        return 2
    except OSError as exc:
        print(f'calibrate: error: cannot write {args.out}: {exc.strerror}', file=sys.stderr)
        return 2
    out = {
        'model': cal.model,
        'coefficients': cal.flat_coefficients,
        'rms': cal.rms,
        'max_error': cal.max_error,
        'rms_xy': list(cal.rms_xy),
        'n_points': cal.n_points,
        'residuals': cal.residuals.tolist(),
        'out': args.out,
    }
    if cal.inliers is not None:
        out['inliers'] = cal.inliers.tolist()
    print(json.dumps(out))
    return 0


if __name__ == '__main__':
    sys.exit(main())
