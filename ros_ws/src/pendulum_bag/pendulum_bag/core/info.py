"""Summary of a recording: topics, types, counts, rates, duration, start and end."""

from dataclasses import dataclass, field
from datetime import UTC, datetime
import os

from .reader import BagReader
from .writer import LOSS_METADATA


@dataclass
class TopicInfo:
    """Per-topic figures.

    Attributes
    ----------
    topic, type_name : str
    count : int
    first_ns, last_ns : int or None
        Log times of the first and last message.
    offered_qos_profiles : str
        The channel metadata, verbatim.
    type_hash : str
    lost : int or None
        Messages the recorder was told were lost before reaching it; ``None`` if the file does
        not say (recorded by another tool, or a crashed recording).
    """

    topic: str
    type_name: str
    count: int = 0
    first_ns: int | None = None
    last_ns: int | None = None
    offered_qos_profiles: str = ''
    type_hash: str = ''
    lost: int | None = None

    @property
    def rate_hz(self) -> float | None:
        """Mean message rate over the topic's own span (``None`` below two messages)."""
        if self.count < 2 or self.last_ns == self.first_ns:
            return None
        return (self.count - 1) / ((self.last_ns - self.first_ns) * 1e-9)


@dataclass
class BagInfo:
    """Whole-file figures.

    Attributes
    ----------
    path : str
    profile : str
    size_bytes : int
    message_count : int
    start_ns, end_ns : int or None
    topics : dict of str to TopicInfo
    compression : set of str
        Chunk compressions seen (``''`` = none).
    chunk_count : int
    """

    path: str
    profile: str
    size_bytes: int
    message_count: int = 0
    start_ns: int | None = None
    end_ns: int | None = None
    topics: dict = field(default_factory=dict)
    compression: set = field(default_factory=set)
    chunk_count: int = 0

    @property
    def lost(self) -> int | None:
        """Messages lost before the recorder, over every topic (``None`` if not counted)."""
        counted = [t.lost for t in self.topics.values() if t.lost is not None]
        return sum(counted) if counted else None

    @property
    def duration_s(self) -> float:
        """Span from the first to the last log time, seconds."""
        if self.start_ns is None:
            return 0.0
        return (self.end_ns - self.start_ns) * 1e-9


def bag_info(path: str | os.PathLike) -> BagInfo:
    """Gather :class:`BagInfo` by reading every message record (no decoding).

    Parameters
    ----------
    path : path-like

    Returns
    -------
    BagInfo

    Raises
    ------
    BagError
        On a missing, non-MCAP, truncated or corrupt file.
    """
    reader = BagReader(path)
    summary = reader.summary()
    info = BagInfo(path=str(path), profile=reader.header_profile(),
                   size_bytes=reader.path.stat().st_size)
    if summary is not None:
        info.chunk_count = len(summary.chunk_indexes)
        info.compression = {c.compression for c in summary.chunk_indexes}
        for channel in summary.channels.values():
            schema = summary.schemas.get(channel.schema_id)
            info.topics[channel.topic] = TopicInfo(
                topic=channel.topic, type_name=schema.name if schema else '',
                offered_qos_profiles=channel.metadata.get('offered_qos_profiles', ''),
                type_hash=channel.metadata.get('topic_type_hash', ''))
        lost = reader.metadata(LOSS_METADATA) or {}
        for topic, text in lost.items():
            if topic in info.topics:
                info.topics[topic].lost = int(text)
    for msg in reader.messages(log_time_order=False):
        t = info.topics.get(msg.topic)
        if t is None:
            t = info.topics[msg.topic] = TopicInfo(topic=msg.topic, type_name=msg.type_name)
        t.count += 1
        ts = msg.log_time_ns
        t.first_ns = ts if t.first_ns is None else min(t.first_ns, ts)
        t.last_ns = ts if t.last_ns is None else max(t.last_ns, ts)
        info.message_count += 1
        info.start_ns = ts if info.start_ns is None else min(info.start_ns, ts)
        info.end_ns = ts if info.end_ns is None else max(info.end_ns, ts)
    return info


def _stamp(ns):
    if ns is None:
        return '-'
    when = datetime.fromtimestamp(ns / 1e9, tz=UTC)
    return f'{when.isoformat(timespec="microseconds")} ({ns / 1e9:.9f})'


def format_info(info: BagInfo) -> str:
    """Render :class:`BagInfo` as text in the spirit of ``ros2 bag info``.

    Parameters
    ----------
    info : BagInfo

    Returns
    -------
    str
    """
    compression = ', '.join(sorted(c or 'none' for c in info.compression)) or '-'
    lines = [
        f'Files:             {info.path}',
        f'Bag size:          {info.size_bytes / 1024:.1f} KiB',
        f'Storage id:        mcap (profile {info.profile or "-"})',
        f'Duration:          {info.duration_s:.3f} s',
        f'Start:             {_stamp(info.start_ns)}',
        f'End:               {_stamp(info.end_ns)}',
        f'Messages:          {info.message_count}',
        f'Lost:              {"? (not counted)" if info.lost is None else info.lost}',
        f'Chunks:            {info.chunk_count} (compression: {compression})',
        'Topic information:',
    ]
    width = max((len(t) for t in info.topics), default=0)
    for name in sorted(info.topics):
        t = info.topics[name]
        rate = f'{t.rate_hz:.1f} Hz' if t.rate_hz is not None else '-'
        lost = '?' if t.lost is None else t.lost
        lines.append(f'  {name:<{width}}  {t.type_name}  count: {t.count}  rate: {rate}  '
                     f'lost: {lost}')
    return '\n'.join(lines)
