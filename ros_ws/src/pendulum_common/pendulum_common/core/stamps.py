"""Header stamps (``builtin_interfaces/Time``, or anything with ``sec`` and ``nanosec``) as numbers.

Duck-typed, no ROS import: the nodes and the bag tools' cores (decoded messages) use it alike.
"""

from typing import Any

NS_PER_S = 1_000_000_000


def to_seconds(stamp: Any) -> float:
    """A stamp as float seconds, ``sec + nanosec * 1e-9`` [s].

    Parameters
    ----------
    stamp : builtin_interfaces.msg.Time or similar
        Has integer ``sec`` and ``nanosec``.

    Returns
    -------
    float
    """
    return stamp.sec + stamp.nanosec * 1e-9


def to_nanoseconds(stamp: Any) -> int:
    """A stamp as integer nanoseconds, exact [ns]."""
    return stamp.sec * NS_PER_S + stamp.nanosec


def set_from_nanoseconds(stamp: Any, ns: int) -> Any:
    """Write ``ns`` [ns] into ``stamp``'s ``sec`` and ``nanosec`` in place (no new message on a
    hot path); returns ``stamp``."""
    stamp.sec, stamp.nanosec = divmod(int(ns), NS_PER_S)
    return stamp
