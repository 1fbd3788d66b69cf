"""Small statistics for seeded Monte Carlo runs (no ROS, no numpy needed).

Used by ``scripts/robustness_golf.py``: the spread of a figure over the runs and a confidence
interval on a success rate.
"""

from collections.abc import Iterable, Sequence
import math


def spread(values: Iterable[float | None]) -> dict[str, float | int | None]:
    """Mean, standard deviation, extremes and percentiles of the finite ``values``.

    Returns
    -------
    dict
        ``n`` (finite values counted), ``mean``, ``std`` (sample, ``ddof=1``; 0 for one value),
        ``min``, ``p5``, ``median``, ``p95``, ``max``; the statistics are ``None`` when no
        value is finite.
    """
    xs = sorted(float(v) for v in values if v is not None and math.isfinite(float(v)))
    n = len(xs)
    out = {'n': n}
    if n == 0:
        out.update(dict.fromkeys(('mean', 'std', 'min', 'p5', 'median', 'p95', 'max')))
        return out
    mean = math.fsum(xs) / n
    var = math.fsum((x - mean) ** 2 for x in xs) / (n - 1) if n > 1 else 0.0
    out.update(mean=mean, std=math.sqrt(var), min=xs[0], p5=percentile(xs, 5.0),
               median=percentile(xs, 50.0), p95=percentile(xs, 95.0), max=xs[-1])
    return out


def percentile(sorted_values: Sequence[float], q: float) -> float:
    """Linear-interpolation percentile ``q`` in [0, 100] of an ascending non-empty sequence."""
    if not sorted_values:
        raise ValueError('percentile of no values')
    if not 0.0 <= q <= 100.0:
        raise ValueError(f'percentile q must be in [0, 100], got {q!r}')
    pos = (len(sorted_values) - 1) * q / 100.0
    lo = math.floor(pos)
    hi = min(lo + 1, len(sorted_values) - 1)
    return sorted_values[lo] + (sorted_values[hi] - sorted_values[lo]) * (pos - lo)


def wilson_interval(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (95 % by default).

    Returns
    -------
    tuple
        ``(low, high)``; ``(0.0, 1.0)`` for ``n == 0``.
    """
    if n < 0 or not 0 <= successes <= n:
        raise ValueError(f'need 0 <= successes <= n, got {successes!r} of {n!r}')
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)
