"""Is the state stream still the one the controller was driving?

A plant that restarts, is reset by someone else, or stalls sends states that do
not continue the previous ones: time steps back or leaps ahead, or an angle jumps
further than its rate allows. A controller that kept commanding through such a
break would apply efforts computed for a different situation, so it disarms and
waits to be armed again.

One sample may come twice: a lockstep plant re-offers its current state until the
first command reaches it (the command's publisher may not be matched yet). An exact
repeat is not a break; :meth:`StateContinuity.classify` tells it apart, and the
controller answers it again without stepping its law.
"""

import math

from numpy.typing import ArrayLike


class StateContinuity:
    """Checks consecutive ``(t, q, dq)`` samples of a joint-state stream.

    Parameters
    ----------
    max_gap : float
        Longest acceptable time between two states [s].
    max_jump : float
        Largest acceptable change of any angle beyond what its mean rate
        explains over the step [rad].
    jump_horizon : float
        Steps longer than this [s] are not checked for jumps: over a long gap the
        mean of the end rates no longer predicts the motion of a swinging pendulum
        (a late delivery on a loaded machine is not a reset).
    """

    def __init__(self, max_gap: float = 0.25, max_jump: float = 0.2,
                 jump_horizon: float = 0.02) -> None:
        if not (max_gap > 0 and max_jump > 0):
            raise ValueError('max_gap and max_jump must be > 0')
        self.max_gap = float(max_gap)
        self.max_jump = float(max_jump)
        self.jump_horizon = float(jump_horizon)
        self.reset()

    def reset(self) -> None:
        """Forget the previous sample (the next one is accepted as a new start)."""
        self._prev = None

    def check(self, t: float, q: ArrayLike, dq: ArrayLike) -> str:
        """Return ``''`` if the sample continues the stream (or repeats the last one exactly),
        else the reason it does not."""
        return self.classify(t, q, dq)[1]

    def classify(self, t: float, q: ArrayLike, dq: ArrayLike) -> tuple[str, str]:
        """``('new', '')``, ``('repeat', '')`` (the previous sample again, exactly) or
        ``('broken', reason)``."""
        sample = (t, tuple(q), tuple(dq))
        prev, self._prev = self._prev, sample
        if prev is None:
            return 'new', ''
        if sample == prev:
            return 'repeat', ''
        reason = self._break(prev, t, q, dq)
        return ('broken', reason) if reason else ('new', '')

    def _break(self, prev, t, q, dq):
        t0, q0, dq0 = prev
        dt = t - t0
        if dt <= 0.0:
            return f'state time went back or stood still ({dt * 1e3:+.3f} ms)'
        if dt > self.max_gap:
            return f'no state for {dt:.3f} s'
        if dt > self.jump_horizon:
            return ''
        for i, (a, b) in enumerate(zip(q0, q, strict=False)):
            expected = 0.5 * (dq0[i] + dq[i]) * dt if i < len(dq) and i < len(dq0) else 0.0
            jump = abs((b - a) - expected)
            if not math.isfinite(jump) or jump > self.max_jump:
                return f'joint {i} jumped by {b - a:+.3f} rad in {dt * 1e3:.2f} ms'
        return ''
