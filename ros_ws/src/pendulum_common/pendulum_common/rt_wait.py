"""Taking messages on a thread of one's own: a private wait set instead of the executor.

rclpy's executors rebuild their wait set in Python on every ``spin_once`` (every
subscription, timer, service, guard condition and waitable of every node), which costs
several hundred microseconds a message on the project's machines: more than a third of the
1.5 ms period. A control path that must answer every message at once waits on a wait set of
just its own subscriptions and takes the messages itself.

The subscriptions handed to :class:`SubscriptionWaiter` must not be waited on by an executor
at the same time (the plant takes its command subscription out of the node's list while its
loop runs; a callback of a mutually exclusive group is excluded from the executor's wait
set while it runs).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
import time
from typing import TYPE_CHECKING, Any

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

if TYPE_CHECKING:
    from rclpy.context import Context
    from rclpy.node import Node
    from rclpy.subscription import Subscription


class SubscriptionWaiter:
    """Wait on a few subscriptions and take their messages directly."""

    def __init__(self, context: Context, subscriptions: Iterable[Subscription]) -> None:
        self.subscriptions = tuple(subscriptions)
        self._context = context
        self._ws = _rclpy.WaitSet(len(self.subscriptions), 0, 0, 0, 0, 0, context.handle)
        self._handles = tuple(s.handle for s in self.subscriptions)
        self._range = range(len(self.subscriptions))

    def wait(self, timeout_ns: int) -> list[bool]:
        """Block until a subscription has data or ``timeout_ns`` passed (0: poll).

        Returns the list of ready flags, one per subscription.
        """
        ws = self._ws
        ws.clear_entities()
        for h in self._handles:
            ws.add_subscription(h)
        ws.wait(int(timeout_ns))
        return [ws.is_ready('subscription', i) for i in self._range]

    def take(self, index: int = 0) -> Any | None:
        """The next message of subscription ``index``, or None."""
        sub = self.subscriptions[index]
        with sub.handle:
            info = sub.handle.take_message(sub.msg_type, sub.raw)
        return None if info is None else info[0]


class InlineTaker:
    """Inside a subscription callback: take the node's next messages without the executor.

    ``callbacks`` are bound methods the node subscribed with; the first is the primary one.
    :meth:`next` runs the callbacks of the others for every message they have waiting, and
    returns the primary subscription's next message (or None after the timeout). Only for
    callbacks of one mutually exclusive callback group, called from within one of them (the
    executor is then not waiting on these subscriptions).
    """

    def __init__(self, node: Node, callbacks: Sequence[Callable[[Any], object]]) -> None:
        subs = []
        for cb in callbacks:
            sub = next((s for s in node.subscriptions if s.callback == cb), None)
            if sub is None:
                raise LookupError(f'no subscription with callback {cb!r}')
            subs.append(sub)
        self._context = node.context
        self._waiter = SubscriptionWaiter(node.context, subs)
        self._others = tuple(enumerate(callbacks))[1:]

    def next(self, timeout_ns: int) -> Any | None:
        """The primary's next message within ``timeout_ns``, or None (also once the context
        is shut down or an entity destroyed: the executor then ends as it would)."""
        try:
            return self._next(timeout_ns)
        except (_rclpy.RCLError, _rclpy.InvalidHandle):  # shutting down
            return None

    def _next(self, timeout_ns):
        waiter = self._waiter
        ok = self._context.ok
        end = time.perf_counter_ns() + timeout_ns
        while ok():
            for i, cb in self._others:
                m = waiter.take(i)
                while m is not None:
                    cb(m)
                    m = waiter.take(i)
            m = waiter.take(0)
            if m is not None:
                return m
            remaining = end - time.perf_counter_ns()
            if remaining <= 0:
                return None
            waiter.wait(remaining)
        return None
