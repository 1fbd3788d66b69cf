"""Recover the complete chunks of a damaged recording (a crash, SIGKILL, a full disk).

A killed recorder leaves a file without summary or footer, possibly ending inside a chunk.
The seeking reader refuses it; a linear read returns every record up to the damage. The records
are rewritten through :class:`~pendulum_bag.core.writer.BagWriter`, keeping schemas and channel
metadata, into a new valid file.
"""

from dataclasses import dataclass
import os
from pathlib import Path

from mcap.records import Channel, Footer, Message, Schema
from mcap.stream_reader import StreamReader

from .errors import BagError
from .reader import check_mcap
from .writer import BagWriter


@dataclass
class SalvageResult:
    """What :func:`salvage` recovered.

    Attributes
    ----------
    recovered : int
        Messages written to the new file.
    skipped : int
        Messages dropped because their channel or schema was never seen or was unusable.
    complete : bool
        Whether the input was read to its footer (it was not damaged).
    error : str
        Why reading stopped early (``''`` if complete).
    output : str
    """

    recovered: int
    skipped: int
    complete: bool
    error: str
    output: str


def salvage(path: str | os.PathLike, output: str | os.PathLike, compression: str = 'zstd',
            overwrite: bool = False) -> SalvageResult:
    """Rewrite every readable message of ``path`` into a new file ``output``.

    Parameters
    ----------
    path : path-like
        The damaged recording.
    output : path-like
        The new file (must differ from ``path``).
    compression : {'zstd', 'none', 'lz4'}
    overwrite : bool

    Returns
    -------
    SalvageResult

    Raises
    ------
    BagError
        If the input is not MCAP, or ``output`` would overwrite it.
    """
    check_mcap(path)
    if Path(output).resolve() == Path(path).resolve():
        raise BagError(str(output), 'salvage output must be a new file, not the input')
    schemas, channels = {}, {}
    recovered = skipped = 0
    complete, error = False, ''
    writer = BagWriter(output, compression=compression, flush_interval_s=3600.0,
                       overwrite=overwrite)
    try:
        with open(path, 'rb') as f:
            # CRCs validated so a chunk damaged in place is rejected, not decoded into garbage.
            stream = StreamReader(f, validate_crcs=True)
            try:
                for record in stream.records:
                    if isinstance(record, Schema):
                        schemas[record.id] = record
                    elif isinstance(record, Channel):
                        channels[record.id] = record
                    elif isinstance(record, Message):
                        channel = channels.get(record.channel_id)
                        schema = schemas.get(channel.schema_id) if channel else None
                        if channel is None or schema is None or schema.encoding != 'ros2msg':
                            skipped += 1
                            continue
                        try:
                            if not writer.has_topic(channel.topic):
                                writer.add_topic(
                                    channel.topic, schema.name,
                                    offered_qos=channel.metadata.get(
                                        'offered_qos_profiles', '[]'),
                                    type_hash=channel.metadata.get('topic_type_hash', ''),
                                    schema_text=schema.data.decode('utf-8', errors='replace'))
                            writer.write(channel.topic, record.data, record.log_time,
                                         record.publish_time)
                        except ValueError:  # a record we cannot carry over; keep reading
                            skipped += 1
                            continue
                        recovered += 1
                    elif isinstance(record, Footer):
                        complete = True
            except Exception as exc:  # reading stops at the first damage, whatever its kind
                error = f'{type(exc).__name__}: {str(exc).strip()[:120]}'
    finally:
        writer.close()
    return SalvageResult(recovered=recovered, skipped=skipped, complete=complete,
                         error=error, output=str(writer.paths[0]))
