"""The ``player`` node: republishes a recording with its original timing.

Messages go out in log-time order, spaced by their log times divided by ``rate``; playback can
start ``start_offset`` seconds into the bag, loop, be limited to some topics, and publish the
bag's time on ``/clock`` (rosgraph_msgs/Clock) so nodes with ``use_sim_time`` follow the bag.
Publishers offer the QoS recorded in the channel metadata (history ``unknown`` becomes
keep-last 10, as with ``ros2 bag play``). Raw CDR bytes are republished unchanged.
"""

from collections.abc import Sequence
import os
import sys
import threading
import time
from typing import Any

from pendulum_common.node_main import run_node
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from .core import qos as qos_mod
from .core.errors import BagError
from .core.reader import BagReader
from .ros_types import MessageTypeError, message_class, profile_to_rclpy, spin_until_shutdown

# The last ~0.3 ms before a deadline are waited by spinning: sleep overshoots by about that.
_SPIN_NS = 300_000


class PlayerError(BagError):
    """The recording cannot be played (no summary, unimportable types, nothing to play)."""


class Player:
    """Republish a recording on ``node``'s publishers from a background thread.

    Construction opens the file and creates the publishers (so a test can wait for them to
    match its subscribers); :meth:`start` begins playback.

    Parameters
    ----------
    node : rclpy.node.Node
    input : path-like
        A cleanly closed ``.mcap`` (salvage a crashed one first).
    rate : float
        Playback speed factor, > 0.
    start_offset : float
        Seconds after the bag's first message to start from, >= 0.
    loop : bool
        Start again at the end.
    topics : list of str, optional
        Play only these topics.
    clock : bool
        Publish the bag time on ``/clock``.
    clock_frequency : float
        ``/clock`` rate in Hz (of wall time).
    default_depth : int
        History depth where the recording has none (``unknown``).

    Raises
    ------
    PlayerError
        Bad arguments, a file without summary, topics not in the file, a message type that
        cannot be imported.
    BagError
        If the file is missing or not MCAP.
    """

    def __init__(self, node: Node, input: str | os.PathLike, rate: float = 1.0,
                 start_offset: float = 0.0, loop: bool = False,
                 topics: Sequence[str] | None = None, clock: bool = False,
                 clock_frequency: float = 100.0, default_depth: int = 10) -> None:
        if not rate > 0:
            raise PlayerError(None, f'rate must be > 0, not {rate}')
        if start_offset < 0:
            raise PlayerError(None, f'start_offset must be >= 0, not {start_offset}')
        if clock and not clock_frequency > 0:
            raise PlayerError(None, 'clock_frequency must be > 0')
        self._node = node
        self.reader = BagReader(input)
        summary = self.reader.summary()
        if summary is None or summary.statistics is None:
            raise PlayerError(str(input), 'no summary (recording not closed cleanly); '
                                          'run "bag salvage" first')
        self.rate = float(rate)
        self.loop = bool(loop)
        self.start_ns = summary.statistics.message_start_time + int(start_offset * 1e9)
        self.end_ns = summary.statistics.message_end_time
        channels = {c.topic: c for c in summary.channels.values()}
        if topics:
            missing = sorted(set(topics) - set(channels))
            if missing:
                raise PlayerError(str(input), f'topics not in the recording: {missing}')
            channels = {t: c for t, c in channels.items() if t in set(topics)}
        self.topics = sorted(channels)
        self.publishers = {}
        errors = []
        for topic, channel in channels.items():
            schema = summary.schemas.get(channel.schema_id)
            type_name = schema.name if schema else ''
            try:
                msg_class = message_class(type_name)
            except MessageTypeError as exc:
                errors.append(f'{topic}: {exc}')
                continue
            profiles = qos_mod.profiles_from_yaml(channel.metadata.get('offered_qos_profiles'))
            qos = profile_to_rclpy(qos_mod.replay_profile(profiles, default_depth))
            self.publishers[topic] = node.create_publisher(msg_class, topic, qos)
        if errors:
            for pub in self.publishers.values():
                node.destroy_publisher(pub)
            self.publishers = {}
            raise PlayerError(str(input), '; '.join(errors) + ' (or leave them out with topics)')
        if not self.publishers:
            raise PlayerError(str(input), 'nothing to play')
        self._clock_pub = None
        self._clock_period = 1.0 / clock_frequency if clock else None
        if clock:
            # Clock subscribers (rclpy's TimeSource) ask for best effort, depth 1.
            self._clock_pub = node.create_publisher(
                Clock, '/clock', QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
        self.published = 0
        self.loops_done = 0
        self.error = None
        self._stop = threading.Event()
        self._done = threading.Event()
        self._thread = None
        self._lock = threading.Lock()
        self._bag_ns = self.start_ns  # bag time being played, for /clock
        self._wall_ns = None  # wall time at which _bag_ns is reached

    # -- timing --------------------------------------------------------------------------
    def bag_now_ns(self) -> int:
        """The bag time playback has reached now (for ``/clock``)."""
        with self._lock:
            if self._wall_ns is None:
                return self._bag_ns
            return self._bag_ns + int((time.perf_counter_ns() - self._wall_ns) * self.rate)

    def _sleep_until(self, deadline_ns):
        while True:
            remaining = deadline_ns - time.perf_counter_ns()
            if remaining <= 0 or self._stop.is_set():
                return
            if remaining > _SPIN_NS:
                self._stop.wait((remaining - _SPIN_NS) * 1e-9)

    def _play_once(self):
        wall0 = time.perf_counter_ns()
        with self._lock:
            self._bag_ns, self._wall_ns = self.start_ns, wall0
        for msg in self.reader.messages(topics=self.topics, start_time_ns=self.start_ns):
            if self._stop.is_set():
                return
            target = wall0 + int((msg.log_time_ns - self.start_ns) / self.rate)
            self._sleep_until(target)
            if self._stop.is_set():
                return
            publisher = self.publishers.get(msg.topic)
            if publisher is not None:
                publisher.publish(msg.data)
                self.published += 1

    def _run(self):
        try:
            while not self._stop.is_set():
                self._play_once()
                self.loops_done += 1
                if not self.loop:
                    break
        except Exception as exc:  # surfaced to the caller through .error
            self.error = exc
        finally:
            self._done.set()

    def _run_clock(self):
        while not self._done.is_set() and not self._stop.is_set():
            ns = self.bag_now_ns()
            msg = Clock()
            msg.clock.sec, msg.clock.nanosec = divmod(ns, 1_000_000_000)
            self._clock_pub.publish(msg)
            self._stop.wait(self._clock_period)

    # -- control -------------------------------------------------------------------------
    def start(self) -> None:
        """Begin playback in a background thread (once)."""
        if self._thread is not None:
            return
        self._thread = threading.Thread(target=self._run, name='player', daemon=True)
        self._thread.start()
        if self._clock_pub is not None:
            threading.Thread(target=self._run_clock, name='player-clock', daemon=True).start()

    @property
    def done(self) -> bool:
        """Whether playback has ended (or failed: see :attr:`error`)."""
        return self._done.is_set()

    def wait(self, timeout: float | None = None) -> bool:
        """Wait for the end of playback; returns whether it ended."""
        return self._done.wait(timeout)

    def stop(self) -> None:
        """Stop playback and wait for the thread."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)

    def close(self) -> None:
        """Stop and destroy the publishers."""
        self.stop()
        for pub in self.publishers.values():
            self._node.destroy_publisher(pub)
        self.publishers = {}
        if self._clock_pub is not None:
            self._node.destroy_publisher(self._clock_pub)
            self._clock_pub = None


class PlayerNode(Node):
    """The ``player`` node: declares and validates parameters, owns a :class:`Player`.

    Parameters
    ----------
    **kwargs
        Passed to :class:`rclpy.node.Node`.
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('player', **kwargs)
        d = ParameterDescriptor
        self.declare_parameter('input', '', d(description='recording to play', read_only=True))
        self.declare_parameter('rate', 1.0, d(description='speed factor (> 0)', read_only=True))
        self.declare_parameter('start_offset', 0.0, d(description='seconds to skip',
                                                      read_only=True))
        self.declare_parameter('loop', False, d(description='play again at the end',
                                                read_only=True))
        self.declare_parameter('topics', [''], d(description='topics to play; empty = all',
                                                 read_only=True))
        self.declare_parameter('clock', False, d(description='publish /clock', read_only=True))
        self.declare_parameter('clock_frequency', 100.0, d(description='/clock rate, Hz',
                                                           read_only=True))
        self.declare_parameter('start_delay_s', 0.5, d(
            description='wait before playing so subscribers can match', read_only=True))
        get = self.get_parameter
        if not get('input').value:
            raise PlayerError(None, 'parameter input is required')
        if get('start_delay_s').value < 0:
            raise PlayerError(None, 'parameter start_delay_s must be >= 0')
        self.start_delay_s = get('start_delay_s').value
        self.player = Player(
            self, get('input').value, rate=get('rate').value,
            start_offset=get('start_offset').value, loop=get('loop').value,
            topics=[t for t in get('topics').value if t] or None,
            clock=get('clock').value, clock_frequency=get('clock_frequency').value)


def _play(executor, node: PlayerNode) -> None:
    started = time.monotonic()
    spin_until_shutdown(executor, lambda: time.monotonic() - started >= node.start_delay_s)
    node.player.start()
    spin_until_shutdown(executor, lambda: node.player.done)
    if node.player.error is not None:
        raise node.player.error
    print(f'player: published {node.player.published} messages', flush=True)


def _close(node: PlayerNode, code: int) -> int:
    node.player.close()
    return code


def main(args: list[str] | None = None) -> int:
    """Entry point of the ``player`` executable."""
    return run_node('player', PlayerNode, args, spin=_play, close=_close, failures=(BagError,))

if __name__ == '__main__':
    sys.exit(main())
