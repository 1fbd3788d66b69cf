"""A per-tick trace of the realtime loop, for the benchmarks (bench/realtime_stack.py).

Only a benchmark switches it on (``PlantNode(tick_trace=path)``, see bench/traced_plant.py):
for every tick the time the state was published and the stamp it carried, and when the loop
thread took the command answering it, all on the loop's own ``perf_counter_ns`` clock, kept in
preallocated arrays (nothing allocated per tick) and written as ``.npz`` when the loop ends.
"""

import os
import time

import numpy as np

CAPACITY = 1 << 19  # ticks kept (13 min at 1.5 ms); later ticks are not traced


class TickTrace:
    """Publication and command times of the realtime loop's ticks.

    Parameters
    ----------
    path : str or os.PathLike
        Where :meth:`save` writes the arrays ``stamp_ns``, ``pub_perf_ns``, ``cmd_perf_ns``
        (0: no answer taken) and ``in_time`` (the answer came before the next state).
    capacity : int, optional
        Ticks kept.
    """

    def __init__(self, path: str | os.PathLike, capacity: int = CAPACITY) -> None:
        self.path = path
        self._i = -1
        self.stamp_ns = np.zeros(capacity, np.int64)
        self.pub_perf_ns = np.zeros(capacity, np.int64)
        self.cmd_perf_ns = np.zeros(capacity, np.int64)
        self.in_time = np.zeros(capacity, bool)

    def state(self, stamp_ns: int) -> None:
        """A state stamped ``stamp_ns`` was just published."""
        if self._i + 1 >= self.stamp_ns.size:
            return
        i = self._i = self._i + 1
        self.pub_perf_ns[i] = time.perf_counter_ns()
        self.stamp_ns[i] = stamp_ns

    def command(self, answers_ns: int) -> None:
        """A command answering the state stamped ``answers_ns`` was just taken."""
        i = self._i
        if i < 0:
            return
        for j, in_time in ((i, True), (i - 1, False)):  # the state just out, or the one before
            if j >= 0 and self.stamp_ns[j] == answers_ns and not self.cmd_perf_ns[j]:
                self.cmd_perf_ns[j] = time.perf_counter_ns()
                self.in_time[j] = in_time
                return

    def save(self) -> None:
        """Write the traced ticks to :attr:`path`."""
        n = self._i + 1
        np.savez(self.path, stamp_ns=self.stamp_ns[:n], pub_perf_ns=self.pub_perf_ns[:n],
                 cmd_perf_ns=self.cmd_perf_ns[:n], in_time=self.in_time[:n])
