"""A writer of MCAP files in the form rosbag2's MCAP storage (Jazzy) writes them.

Built on :class:`mcap.writer.Writer` directly (``mcap_ros2``'s writer drops channel metadata and
re-encodes messages): profile ``ros2``, one ``ros2msg`` schema per type, one ``cdr`` channel per
topic with ``offered_qos_profiles`` and ``topic_type_hash`` metadata, raw CDR messages with
integer-nanosecond log and publish times. Each file also carries a metadata record
``LOSS_METADATA``: topic -> messages the middleware reported lost before they reached the
recorder while that file was open (rosbag2 has no such record; readers that do not know it skip
it).

Data reaches the OS only when a chunk is finished, so the writer finishes the chunk in progress
at least every ``flush_interval_s`` (on a write, or on :meth:`BagWriter.poll` from a timer): a
crash loses about that much. The ``mcap`` writer is not thread-safe; this class serialises
every call with a lock, so a recorder may call it from any callback group.
"""

from numbers import Integral
import os
from pathlib import Path
import threading
import time
from typing import Any

from mcap.writer import CompressionType, Writer

from . import qos as qos_mod
from .schema import schema_text as lookup_schema_text
from .schema import split_type_name
from .schema import type_hash as lookup_type_hash

LIBRARY = 'pendulum_bag'
LOSS_METADATA = 'pendulum_bag.lost_messages'
MAX_TIME_NS = 2**64 - 1  # MCAP stores uint64 times
_COMPRESSION = {'zstd': CompressionType.ZSTD, 'none': CompressionType.NONE,
                'lz4': CompressionType.LZ4}


def validate_time_ns(value: int, name: str) -> int:
    """Check a timestamp before it reaches the ``mcap`` writer.

    The ``mcap`` writer updates its statistics before encoding the record, so a bad value
    (negative, float, too large) would leave it inconsistent; this raises first.

    Parameters
    ----------
    value : int
        Nanoseconds since the Unix epoch.
    name : str
        Used in the message.

    Returns
    -------
    int

    Raises
    ------
    ValueError
        If ``value`` is not an integer in ``[0, 2**64)``.
    """
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise ValueError(f'{name} must be integer nanoseconds, not {type(value).__name__}')
    value = int(value)
    if not 0 <= value <= MAX_TIME_NS:
        raise ValueError(f'{name} out of range [0, 2**64): {value}')
    return value


class BagWriter:
    """Write a recording as one MCAP file, or a sequence of split files.

    Parameters
    ----------
    path : path-like
        The output file. With splitting, files are ``<stem>_0.mcap``, ``<stem>_1.mcap``, ...
        beside it.
    compression : {'zstd', 'none', 'lz4'}
        Chunk compression (zstd needs the ``zstandard`` package, a dependency of ``mcap``).
    chunk_size : int
        Uncompressed bytes after which a chunk is finished (rosbag2's default 768 KiB).
    flush_interval_s : float
        Longest time data stays in memory; ``0`` finishes a chunk after every message.
    split_size : int, optional
        Start a new file when the current one reaches this many bytes.
    split_duration : float, optional
        Start a new file when the current one spans this many seconds of log time.
    overwrite : bool
        Replace existing files instead of refusing.

    Attributes
    ----------
    received : int
        Messages passed to :meth:`write` (including rejected ones).
    written : int
        Messages accepted into the file.
    written_by_topic : dict of str to int
        The same, per topic.
    rejected : int
        Messages refused by validation.
    lost : dict of str to int
        Messages of each declared topic that the middleware reported lost before they reached
        the recorder (:meth:`note_lost`); stored in every file (metadata ``LOSS_METADATA``).
    paths : list of pathlib.Path
        The files written so far.
    """

    def __init__(self, path: str | os.PathLike, compression: str = 'zstd',
                 chunk_size: int = 768 * 1024, flush_interval_s: float = 1.0,
                 split_size: int | None = None, split_duration: float | None = None,
                 overwrite: bool = False) -> None:
        if compression not in _COMPRESSION:
            raise ValueError(f'compression must be one of {sorted(_COMPRESSION)}')
        if int(chunk_size) <= 0:
            raise ValueError('chunk_size must be positive')
        if flush_interval_s is None or float(flush_interval_s) < 0:
            raise ValueError('flush_interval_s must be >= 0')
        if split_size is not None and int(split_size) <= 0:
            raise ValueError('split_size must be positive (or None)')
        if split_duration is not None and float(split_duration) <= 0:
            raise ValueError('split_duration must be positive (or None)')
        self.path = Path(path)
        if self.path.suffix != '.mcap':
            self.path = self.path.with_name(self.path.name + '.mcap')
        self.compression = compression
        self.chunk_size = int(chunk_size)
        self.flush_interval_s = float(flush_interval_s)
        self.split_size = int(split_size) if split_size else None
        self.split_duration_ns = int(float(split_duration) * 1e9) if split_duration else None
        self._overwrite = overwrite
        self._lock = threading.RLock()
        self._topics = {}  # topic -> (type_name, schema_text, metadata)
        self._schema_texts = {}  # type name -> text, looked up once per type
        self._schema_ids = {}  # per file
        self._channel_ids = {}  # per file
        self._file = None
        self._writer = None
        self._file_start_ns = None
        self._last_flush = time.monotonic()
        self._closed = False
        self.received = 0
        self.written = 0
        self.rejected = 0
        self.written_by_topic = {}
        self.lost = {}
        self._file_lost = {}  # losses while the current file is open
        self.paths = []
        self._open_next()

    # -- files -------------------------------------------------------------------------------
    def _next_path(self):
        if self.split_size is None and self.split_duration_ns is None:
            return self.path
        return self.path.with_name(f'{self.path.stem}_{len(self.paths)}.mcap')

    def _open_next(self):
        path = self._next_path()
        if path.exists() and not self._overwrite:
            raise FileExistsError(f'{path}: exists (refusing to overwrite a recording)')
        path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(path, 'wb')
        self._writer = Writer(self._file, chunk_size=self.chunk_size,
                              compression=_COMPRESSION[self.compression])
        self._writer.start(profile='ros2', library=LIBRARY)
        self._schema_ids = {}
        self._channel_ids = {}
        self._file_start_ns = None
        self.paths.append(path)
        # Split files stand alone: each gets the schemas and channels it uses, on first use.

    def _finish_current(self):
        if self._writer is not None:
            # Every topic gets an entry, zeros included: a file without the record was not
            # counted, a zero says nothing was lost.
            self._writer.add_metadata(LOSS_METADATA, {
                topic: str(self._file_lost.get(topic, 0)) for topic in sorted(self._topics)})
            self._file_lost = {}
            self._writer.finish()
            self._file.flush()
            os.fsync(self._file.fileno())
            self._file.close()
            self._writer = None
            self._file = None

    # -- topics ------------------------------------------------------------------------------
    def add_topic(self, topic: str, type_name: str,
                  offered_qos: list[dict[str, Any]] | str | None = None,
                  type_hash: str | None = None, schema_text: str | None = None) -> None:
        """Declare a topic before writing its messages.

        Parameters
        ----------
        topic : str
            Fully qualified topic name.
        type_name : str
            ``pkg/msg/Type``.
        offered_qos : list of dict or str, optional
            The publishers' profiles (see :mod:`pendulum_bag.core.qos`) or ready YAML text.
        type_hash : str, optional
            ``RIHS01_...``; default: from the installed type description, else ``''``.
        schema_text : str, optional
            The ``ros2msg`` text; default: assembled from the installed ``.msg`` files.

        Raises
        ------
        SchemaNotFoundError
            If the definition cannot be found (a channel without schema is refused by Jazzy).
        ValueError
            On a bad name or a topic re-declared with another type.
        """
        if not topic.startswith('/'):
            raise ValueError(f'topic must be fully qualified: {topic!r}')
        package, name = split_type_name(type_name)
        type_name = f'{package}/msg/{name}'
        with self._lock:
            if topic in self._topics:
                if self._topics[topic][0] != type_name:
                    raise ValueError(f'{topic} already recorded as {self._topics[topic][0]}')
                return
            if schema_text is None:
                schema_text = self._schema_texts.get(type_name)
                if schema_text is None:
                    schema_text = lookup_schema_text(type_name)
            self._schema_texts[type_name] = schema_text
            if type_hash is None:
                type_hash = lookup_type_hash(type_name)
            if isinstance(offered_qos, str):
                qos_yaml = offered_qos
            else:
                qos_yaml = qos_mod.profiles_to_yaml(offered_qos or [])
            metadata = {'offered_qos_profiles': qos_yaml, 'topic_type_hash': type_hash or ''}
            self._topics[topic] = (type_name, schema_text, metadata)

    def has_topic(self, topic: str) -> bool:
        """Whether :meth:`add_topic` was called for ``topic``."""
        return topic in self._topics

    def _channel_id(self, topic):
        channel_id = self._channel_ids.get(topic)
        if channel_id is None:
            type_name, text, metadata = self._topics[topic]
            schema_id = self._schema_ids.get(type_name)
            if schema_id is None:
                schema_id = self._writer.register_schema(
                    name=type_name, encoding='ros2msg', data=text.encode('utf-8'))
                self._schema_ids[type_name] = schema_id
            channel_id = self._writer.register_channel(
                topic=topic, message_encoding='cdr', schema_id=schema_id, metadata=metadata)
            self._channel_ids[topic] = channel_id
        return channel_id

    # -- messages ----------------------------------------------------------------------------
    def write(self, topic: str, data: bytes, log_time_ns: int,
              publish_time_ns: int | None = None) -> None:
        """Append one serialized message.

        Parameters
        ----------
        topic : str
            A topic declared with :meth:`add_topic`.
        data : bytes
            The CDR bytes as rmw delivered them.
        log_time_ns : int
            Receive time, integer ns since the Unix epoch.
        publish_time_ns : int, optional
            Source time; default ``log_time_ns``.

        Raises
        ------
        ValueError
            On a bad timestamp, unknown topic or non-bytes data; nothing is written then.
        RuntimeError
            After :meth:`close`.
        """
        with self._lock:
            self.received += 1
            try:
                if self._closed:
                    raise RuntimeError('write after close')
                if topic not in self._topics:
                    raise ValueError(f'unknown topic {topic!r}: call add_topic first')
                if not isinstance(data, (bytes, bytearray, memoryview)):
                    raise ValueError(f'data must be bytes, not {type(data).__name__}')
                log_time_ns = validate_time_ns(log_time_ns, 'log_time')
                publish_time_ns = (log_time_ns if publish_time_ns is None
                                   else validate_time_ns(publish_time_ns, 'publish_time'))
            except (ValueError, RuntimeError):
                self.rejected += 1
                raise
            self._maybe_split(log_time_ns)
            channel_id = self._channel_id(topic)
            self._writer.add_message(channel_id=channel_id, log_time=log_time_ns,
                                     data=bytes(data), publish_time=publish_time_ns, sequence=0)
            self.written += 1
            self.written_by_topic[topic] = self.written_by_topic.get(topic, 0) + 1
            if self._file_start_ns is None:
                self._file_start_ns = log_time_ns
            self._maybe_flush()

    def note_lost(self, topic: str, count: int) -> None:
        """Count ``count`` messages of ``topic`` lost before they reached the recorder.

        Parameters
        ----------
        topic : str
            A topic declared with :meth:`add_topic`.
        count : int
            Newly lost messages (the middleware's ``total_count_change``).
        """
        count = int(count)
        if count < 0:
            raise ValueError(f'lost count must be >= 0, got {count}')
        with self._lock:
            if topic not in self._topics:
                raise ValueError(f'unknown topic {topic!r}: call add_topic first')
            self.lost[topic] = self.lost.get(topic, 0) + count
            self._file_lost[topic] = self._file_lost.get(topic, 0) + count

    def _maybe_split(self, log_time_ns):
        if self._file_start_ns is None:
            return
        by_duration = (self.split_duration_ns is not None
                       and log_time_ns - self._file_start_ns >= self.split_duration_ns)
        # tell() counts only what reached the file (finished chunks): a split lands on a chunk
        # boundary after the size is passed, as with rosbag2.
        by_size = self.split_size is not None and self._file.tell() >= self.split_size
        if by_duration or by_size:
            self._finish_current()
            self._open_next()

    def _maybe_flush(self):
        now = time.monotonic()
        if now - self._last_flush >= self.flush_interval_s:
            self._writer.flush()
            self._last_flush = now

    def poll(self) -> None:
        """Flush if the interval has passed; call from a timer so quiet periods flush too."""
        with self._lock:
            if not self._closed:
                self._maybe_flush()

    def flush(self) -> None:
        """Finish the chunk in progress and hand everything to the OS now."""
        with self._lock:
            if not self._closed:
                self._writer.flush()
                self._last_flush = time.monotonic()

    def close(self) -> None:
        """Write the summary and close the file. Idempotent."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            self._finish_current()

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` was called."""
        return self._closed

    def counts(self) -> dict[str, Any]:
        """The counters as a dict (``received``, ``written``, ``rejected``, and per declared
        topic ``written_by_topic`` and ``lost``, ``files``)."""
        with self._lock:
            topics = sorted(self._topics)
            return {'received': self.received, 'written': self.written,
                    'rejected': self.rejected,
                    'written_by_topic': {t: self.written_by_topic.get(t, 0) for t in topics},
                    'lost': {t: self.lost.get(t, 0) for t in topics},
                    'files': [str(p) for p in self.paths]}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
