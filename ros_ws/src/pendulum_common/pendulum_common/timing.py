"""Keeping a period on a non-real-time machine, and measuring how well it was kept."""

from __future__ import annotations

import os
import threading
import time
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from rclpy.impl.rcutils_logger import RcutilsLogger

# Sleep until this much before the deadline, then spin: the kernel's wake-up
# latency on a loaded 2-core machine is typically 50-150 us, and spinning the
# rest is what holds the p99 near the period (see docs/benchmarks.md).
SPIN_MARGIN_NS = 250_000


def deadline_sleep(deadline_ns: int, margin_ns: int = SPIN_MARGIN_NS) -> None:
    """Return at ``deadline_ns`` (``time.perf_counter_ns`` scale): sleep, then spin."""
    remaining = deadline_ns - time.perf_counter_ns()
    if remaining > margin_ns:
        time.sleep((remaining - margin_ns) * 1e-9)
    while time.perf_counter_ns() < deadline_ns:
        # sleep(0) drops the GIL: a bare busy loop would hold it for the whole
        # switch interval (5 ms) and starve the executor thread of the same process.
        time.sleep(0)


def try_realtime(priority: int, cpu: int,
                 logger: RcutilsLogger | None = None) -> dict[str, bool | int | None]:
    """Ask for SCHED_FIFO at ``priority`` and pin to ``cpu`` for the calling thread.

    Either may be refused (no privilege, a container, another OS); the loop then
    runs with normal scheduling and a warning says so. Returns what was granted.
    """
    granted = {'sched_fifo': False, 'cpu': None}
    if priority > 0:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
            granted['sched_fifo'] = True
        except (AttributeError, PermissionError, OSError) as exc:
            if logger is not None:
                logger.warning(f'SCHED_FIFO {priority} refused ({exc}); normal scheduling')
    if cpu >= 0:
        try:
            os.sched_setaffinity(0, {cpu})
            granted['cpu'] = cpu
        except (AttributeError, OSError) as exc:
            if logger is not None:
                logger.warning(f'CPU affinity {cpu} refused ({exc})')
    return granted


def promote_other_threads(priority: int, logger: RcutilsLogger | None = None) -> int:
    """Give every other thread of this process SCHED_FIFO at ``priority`` (Linux).

    A real-time thread of a Python process still needs the GIL: if a normal thread of the
    same process (the executor, a DDS receive thread) holds it and is preempted by the load of
    other processes, the real-time thread waits for it (priority inversion through the GIL,
    seen as 100+ ms periods on a loaded machine). Raising the process's other threads just
    below the loop lets them finish and release it. Returns how many threads were raised;
    refusals only warn.
    """
    me = threading.get_native_id()
    raised = 0
    try:
        tids = [int(t) for t in os.listdir('/proc/self/task')]
    except (OSError, ValueError):
        return 0
    for tid in tids:
        if tid == me:
            continue
        try:
            os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(priority))
            raised += 1
        except (AttributeError, PermissionError, OSError) as exc:
            if logger is not None:
                logger.warning(f'SCHED_FIFO {priority} for thread {tid} refused ({exc})')
    return raised


class PeriodStats:
    """Running statistics of measured periods over a ring of the latest samples [s]."""

    def __init__(self, size: int = 8192) -> None:
        self._buf = np.zeros(size)
        self._n = 0

    def add(self, period_s: float) -> None:
        self._buf[self._n % self._buf.size] = period_s
        self._n += 1

    def summary(self) -> tuple[float, float, float]:
        """``(mean, p99, max)`` of the stored periods [s]; zeros before two ticks."""
        if self._n == 0:
            return 0.0, 0.0, 0.0
        data = self._buf[:min(self._n, self._buf.size)]
        return float(data.mean()), float(np.percentile(data, 99)), float(data.max())
