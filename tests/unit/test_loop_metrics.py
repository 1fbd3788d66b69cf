"""bench/loop_metrics.py: the recorded-loop figures on synthetic stamps with known answers."""

import importlib.util
import math
import pathlib

import numpy as np
import pytest

BENCH = pathlib.Path(__file__).resolve().parents[2] / 'bench'
_spec = importlib.util.spec_from_file_location('loop_metrics', BENCH / 'loop_metrics.py')
lm = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(lm)

T = lm.PERIOD_NS
MS = 1_000_000


def grid(n, t0=10**12):
    return t0 + T * np.arange(n, dtype=np.int64)


@pytest.mark.parametrize(('periods', 'share'), [
    ([T] * 10, 0.0),
    ([T] * 9 + [2 * T], 0.1),
    ([T, 3 * T, T, 3 * T], 0.5),
    ([int(1.5 * T)] * 4, 0.0),          # exactly 1.5 x is not late
    ([int(1.5 * T) + 1] * 4, 1.0),
])
def test_late_share_counts_periods_over_one_and_a_half(periods, share):
    stamps = np.concatenate([[0], np.cumsum(periods)])
    rng = np.random.default_rng(0)
    assert lm.late_share(rng.permutation(stamps)) == pytest.approx(share)


@pytest.mark.parametrize('n', [0, 1])
def test_late_share_needs_two_stamps(n):
    assert math.isnan(lm.late_share(grid(n)))


@pytest.mark.parametrize(('delays_ms', 'expected_ms'), [
    ([0.5, 1.0, 2.0], [0.5, 1.0, 2.0]),
    ([0.1, None, 3.0], [0.1, None, 3.0]),
    ([None, None, None], [None, None, None]),
])
def test_answer_latency_pairs_by_state_stamp(delays_ms, expected_ms):
    ss = grid(3)
    sr = ss + MS // 10
    keys = [s for s, d in zip(ss, delays_ms, strict=True) if d is not None]
    rec = [r + int(d * MS) for r, d in zip(sr, delays_ms, strict=True) if d is not None]
    lat = lm.answer_latency(ss, sr, keys[::-1], rec[::-1])   # order does not matter
    want = np.array([np.nan if e is None else e * MS for e in expected_ms])
    np.testing.assert_array_equal(np.isnan(lat), np.isnan(want))
    np.testing.assert_allclose(lat[~np.isnan(lat)], want[~np.isnan(want)])


def test_answer_latency_takes_the_first_of_repeated_answers():
    ss = grid(2)
    lat = lm.answer_latency(ss, ss, [ss[0], ss[0], ss[1]], [ss[0] + 3 * MS, ss[0] + MS,
                                                           ss[1] + 2 * MS])
    np.testing.assert_allclose(lat, [MS, 2 * MS])


def test_closed_window_spans_first_to_last_command():
    assert lm.closed_window([5, 2, 9]) == (2, 9)
    assert lm.closed_window([]) is None


def stream(n=100, delivery_ms=0.2, latency_ms=1.0, answered_every=1, late_every=0):
    ss = grid(n)
    if late_every:
        ss = ss + T * (np.arange(n) // late_every)   # one missed period every late_every
    sr = ss + int(delivery_ms * MS)
    keep = np.arange(n) % answered_every == 0
    return lm.Stream.of(ss, sr, ss[keep], sr[keep] + int(latency_ms * MS))


@pytest.mark.parametrize(('kwargs', 'in_time', 'answered', 'late'), [
    ({}, 1.0, 1.0, 0.0),
    ({'latency_ms': 1.5}, 1.0, 1.0, 0.0),              # within the period: in time
    ({'latency_ms': 1.6}, 0.0, 1.0, 0.0),
    ({'answered_every': 4}, 0.25, 0.25, 0.0),          # unanswered states are misses
    ({'late_every': 10}, 1.0, 1.0, 9 / 99),
])
def test_loop_figures_known_answers(kwargs, in_time, answered, late):
    f = lm.loop_figures(stream(**kwargs), None)
    assert f['states'] == 100
    assert f['in_time_share'] == pytest.approx(in_time)
    assert f['answered_share'] == pytest.approx(answered)
    assert f['late_share'] == pytest.approx(late)
    lat = kwargs.get('latency_ms', 1.0)
    assert f['latency'] == pytest.approx({'p50_ms': lat, 'p99_ms': lat, 'max_ms': lat})
    assert f['delivery']['p1_ms'] == pytest.approx(0.2) and f['stamps_real']


@pytest.mark.parametrize(('delivery_ms', 'real'), [(0.0, True), (0.3, True), (-0.1, False)])
def test_stamps_received_before_they_were_made_are_flagged(delivery_ms, real):
    f = lm.loop_figures(stream(delivery_ms=delivery_ms), None)
    assert f['delivery']['p50_ms'] == pytest.approx(delivery_ms)
    assert f['stamps_real'] is real


def test_the_window_keeps_the_states_received_in_it():
    s = stream(100)
    window = (int(s.state_receipt[10]), int(s.state_receipt[59]))
    f = lm.loop_figures(s, window)
    assert f['states'] == 50
    # The answers of the states just before the window's end fall after it; they count.
    assert f['in_time_share'] == 1.0
    assert f['commands'] == 50 - 1


def test_an_empty_window_gives_nan_not_errors():
    f = lm.loop_figures(stream(10), (0, 1))
    assert f['states'] == 0 and math.isnan(f['in_time_share'])
    assert math.isnan(f['latency']['p50_ms']) and not f['stamps_real']


def test_stream_columns_must_pair():
    with pytest.raises(ValueError, match='pair'):
        lm.Stream.of([1, 2], [1], [], [])
