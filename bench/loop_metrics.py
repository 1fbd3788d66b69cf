"""What a recording says about a closed loop: late periods, answers in time, latency, delay.

Plain numpy on arrays of nanoseconds, no ROS, so every figure of bench/realtime_recorded.py
is unit-tested on synthetic stamps (tests/unit/test_loop_metrics.py). Every time is as the
recorder saw it: a state's stamp (``header.stamp``) and its receipt at the recorder (the bag's
log time), a command's ``state_stamp`` and its receipt at the recorder.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

PERIOD_NS = 1_500_000
LATE_FACTOR = 1.5


class Stream(NamedTuple):
    """One loop's recorded traffic (any order; ns).

    Attributes
    ----------
    state_stamp, state_receipt : ndarray of int64
        Each state's ``header.stamp`` and its receipt at the recorder.
    command_key, command_receipt : ndarray of int64
        Each command's ``state_stamp`` (the state it answers) and its receipt at the recorder.
    """

    state_stamp: np.ndarray
    state_receipt: np.ndarray
    command_key: np.ndarray
    command_receipt: np.ndarray

    @classmethod
    def of(cls, state_stamp: ArrayLike, state_receipt: ArrayLike, command_key: ArrayLike,
           command_receipt: ArrayLike) -> Stream:
        """The four columns as int64 arrays (lengths checked pairwise)."""
        cols = [np.asarray(c, dtype=np.int64).reshape(-1) for c in
                (state_stamp, state_receipt, command_key, command_receipt)]
        if cols[0].size != cols[1].size or cols[2].size != cols[3].size:
            raise ValueError('stamps and receipts must pair up')
        return cls(*cols)


def closed_window(command_receipt: ArrayLike) -> tuple[int, int] | None:
    """The window in which the loop is closed: first to last command receipt, or None."""
    r = np.asarray(command_receipt, dtype=np.int64)
    return (int(r.min()), int(r.max())) if r.size else None


def late_share(stamps_ns: ArrayLike, period_ns: int = PERIOD_NS,
               factor: float = LATE_FACTOR) -> float:
    """Share of the periods between successive stamps (sorted) longer than ``factor`` periods.

    NaN with fewer than two stamps.
    """
    t = np.sort(np.asarray(stamps_ns, dtype=np.int64))
    if t.size < 2:
        return float('nan')
    return float(np.mean(np.diff(t) > factor * period_ns))


def answer_latency(state_stamp: ArrayLike, state_receipt: ArrayLike, command_key: ArrayLike,
                   command_receipt: ArrayLike) -> np.ndarray:
    """Per state, the first receipt of a command answering it minus the state's receipt [ns].

    A command answers the state whose stamp equals its ``state_stamp``; NaN where none does.
    Float array (NaN marks an unanswered state), in the order of ``state_stamp``.
    """
    ss = np.asarray(state_stamp, dtype=np.int64)
    sr = np.asarray(state_receipt, dtype=np.int64)
    ck = np.asarray(command_key, dtype=np.int64)
    cr = np.asarray(command_receipt, dtype=np.int64)
    out = np.full(ss.size, np.nan)
    if ck.size == 0 or ss.size == 0:
        return out
    # The first receipt per key: sort by (key, receipt), keep each key's first row.
    order = np.lexsort((cr, ck))
    keys, first = np.unique(ck[order], return_index=True)
    first_receipt = cr[order][first]
    idx = np.searchsorted(keys, ss)
    found = (idx < keys.size) & (keys[np.minimum(idx, keys.size - 1)] == ss)
    out[found] = (first_receipt[idx[found]] - sr[found]).astype(float)
    return out


def percentiles_ms(values_ns: ArrayLike, qs: tuple[float, ...]) -> dict[str, float]:
    """``{'p<q>_ms': ...}`` of the finite values (NaN when there are none); ``p100`` is
    written ``max``."""
    v = np.asarray(values_ns, dtype=float)
    v = v[np.isfinite(v)]
    out = {}
    for q in qs:
        key = 'max_ms' if q == 100 else f'p{q:g}_ms'
        out[key] = float(np.percentile(v, q) * 1e-6) if v.size else float('nan')
    return out


def loop_figures(stream: Stream, window: tuple[int, int] | None,
                 period_ns: int = PERIOD_NS) -> dict:
    """The benchmark's figures of one loop over ``window`` (state receipts inside it).

    Parameters
    ----------
    stream : Stream
    window : (int, int) or None
        Receipt times [ns], both ends included; None: everything recorded.
    period_ns : int
        The nominal period.

    Returns
    -------
    dict
        ``states``, ``commands`` (in the window), ``late_share`` (stamp periods > 1.5 x
        nominal), ``in_time_share`` (states answered within one period at the recorder; an
        unanswered state is a miss), ``answered_share``, ``latency`` (p50, p99, max [ms]
        of the answered), ``delivery`` (receipt - stamp, p1, p50, p99 [ms]) and
        ``stamps_real`` (False when the delivery's p1 is negative: states received before
        they were stamped, so the stamps are not times of this clock).
    """
    ss, sr, ck, cr = stream
    if window is not None:
        m = (sr >= window[0]) & (sr <= window[1])
        ss, sr = ss[m], sr[m]
        c = (cr >= window[0]) & (cr <= window[1])
        n_commands = int(np.count_nonzero(c))
    else:
        n_commands = int(ck.size)
    # Commands outside the window may still answer a state inside it (the last one's answer).
    lat = answer_latency(ss, sr, ck, cr)
    answered = np.isfinite(lat)
    delivery = sr - ss
    n = int(ss.size)
    figures = {
        'states': n,
        'commands': n_commands,
        'late_share': late_share(ss, period_ns),
        'in_time_share': float(np.mean(answered & (lat <= period_ns))) if n else float('nan'),
        'answered_share': float(np.mean(answered)) if n else float('nan'),
        'latency': percentiles_ms(lat, (50, 99, 100)),
        'delivery': percentiles_ms(delivery, (1, 50, 99)),
    }
    p1 = figures['delivery']['p1_ms']
    figures['stamps_real'] = bool(np.isfinite(p1) and p1 >= 0.0)
    return figures
