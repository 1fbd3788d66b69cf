"""Reading rosbag2-form MCAP files: messages with their channel and schema, decoded or raw.

Every failure of the ``mcap`` library (truncation, bad CRC, garbage) is turned into a
:class:`~pendulum_bag.core.errors.BagError` naming the file, so the tools can print one line.
Decoding uses ``mcap_ros2``'s dynamic decoder, which builds plain objects from the schema text;
nothing from a file is ever executed or unpickled.
"""

from collections.abc import Iterable, Iterator
from dataclasses import dataclass
import os
from pathlib import Path
from typing import Any

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Schema
from mcap.summary import Summary

from .errors import BagError, CorruptBagError, NotMcapError

MCAP_MAGIC = b'\x89MCAP0\r\n'


@dataclass(frozen=True)
class BagMessage:
    """One recorded message.

    Attributes
    ----------
    topic : str
    type_name : str
        ``pkg/msg/Type`` from the schema.
    log_time_ns : int
        Receive time.
    publish_time_ns : int
        Source time.
    data : bytes
        The CDR bytes.
    channel : mcap.records.Channel
    schema : mcap.records.Schema or None
    """

    topic: str
    type_name: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes
    channel: Channel
    schema: Schema | None


def check_mcap(path: str | os.PathLike) -> None:
    """Check that ``path`` is a readable file starting with the MCAP magic.

    Parameters
    ----------
    path : path-like

    Raises
    ------
    BagError
        Missing, unreadable, a directory, or too short.
    NotMcapError
        Wrong magic bytes.
    """
    path = Path(path)
    if path.is_dir():
        raise BagError(str(path), 'is a directory (give the .mcap file)')
    try:
        with open(path, 'rb') as f:
            magic = f.read(len(MCAP_MAGIC))
    except FileNotFoundError:
        raise BagError(str(path), 'no such file') from None
    except OSError as exc:
        raise BagError(str(path), f'cannot read ({exc.strerror or exc})') from None
    if magic != MCAP_MAGIC:
        raise NotMcapError(str(path))


def _corrupt(path, exc):
    detail = type(exc).__name__
    text = str(exc).strip().splitlines()
    if text:
        detail += f': {text[0][:120]}'
    return CorruptBagError(
        str(path), f'truncated or corrupt MCAP file ({detail}); try "bag salvage"')


class Ros2Decoder:
    """Decode CDR bytes with ``mcap_ros2``, one decoder per schema text (cached)."""

    def __init__(self) -> None:
        from mcap_ros2._dynamic import generate_dynamic  # imported lazily: optional for raw use
        self._generate = generate_dynamic
        self._cache = {}

    def decode(self, schema: Schema, data: bytes) -> Any:
        """Decode ``data`` according to ``schema`` (``ros2msg`` encoding).

        Parameters
        ----------
        schema : mcap.records.Schema
        data : bytes

        Returns
        -------
        object
            A namespace-like object with the message's fields.

        Raises
        ------
        ValueError
            If the schema cannot be parsed or the bytes do not match it.
        """
        if schema is None or schema.encoding != 'ros2msg':
            encoding = None if schema is None else schema.encoding
            raise ValueError(f'cannot decode schema encoding {encoding!r}')
        key = (schema.name, schema.data)
        decoder = self._cache.get(key)
        if decoder is None:
            try:
                decoders = self._generate(schema.name, schema.data.decode('utf-8'))
            except Exception as exc:  # the msg parser raises assorted types on bad text
                raise ValueError(f'cannot parse schema {schema.name}: {exc}') from None
            if schema.name not in decoders:
                raise ValueError(f'schema parsing failed for {schema.name}')
            decoder = decoders[schema.name]
            self._cache[key] = decoder
        try:
            return decoder(bytes(data))
        except Exception as exc:  # malformed CDR surfaces as struct/index/unicode errors
            raise ValueError(f'cannot decode a {schema.name} message: {exc}') from None


class BagReader:
    """Read one MCAP file.

    Parameters
    ----------
    path : path-like

    Raises
    ------
    BagError
        If the file is missing or not MCAP.
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        check_mcap(self.path)
        self._summary = None
        self._summary_loaded = False

    def summary(self) -> Summary | None:
        """The file's summary section, or ``None`` if it has none (a crashed recording).

        Raises
        ------
        CorruptBagError
            If the summary exists but is damaged.
        """
        if not self._summary_loaded:
            try:
                with open(self.path, 'rb') as f:
                    self._summary = make_reader(f).get_summary()
            except (McapError, EOFError):
                self._summary = None
            except Exception as exc:  # damaged footer or summary records
                raise _corrupt(self.path, exc) from None
            self._summary_loaded = True
        return self._summary

    def header_profile(self) -> str:
        """The header's profile (``'ros2'`` for rosbag2 files)."""
        try:
            with open(self.path, 'rb') as f:
                return make_reader(f).get_header().profile
        except Exception as exc:
            raise _corrupt(self.path, exc) from None

    def metadata(self, name: str) -> dict[str, str] | None:
        """The key-value data of the metadata records called ``name``, merged in file order.

        Returns
        -------
        dict of str to str or None
            ``None`` if the file has no such record (or no summary to find it by).
        """
        if self.summary() is None:
            return None
        merged = None
        try:
            with open(self.path, 'rb') as f:
                for record in make_reader(f).iter_metadata():
                    if record.name == name:
                        merged = {**(merged or {}), **record.metadata}
        except Exception as exc:
            raise _corrupt(self.path, exc) from None
        return merged

    def messages(self, topics: Iterable[str] | None = None, start_time_ns: int | None = None,
                 end_time_ns: int | None = None,
                 log_time_order: bool = True) -> Iterator[BagMessage]:
        """Iterate the recorded messages.

        Parameters
        ----------
        topics : iterable of str, optional
            Only these topics.
        start_time_ns, end_time_ns : int, optional
            Log-time window, end exclusive.
        log_time_order : bool
            Yield in log-time order (needs the summary, i.e. a cleanly closed file); otherwise
            in file order.

        Yields
        ------
        BagMessage

        Raises
        ------
        CorruptBagError
            On truncation or damage (what was yielded before stays valid).
        """
        topic_set = set(topics) if topics is not None else None
        try:
            with open(self.path, 'rb') as f:
                reader = make_reader(f)
                iterator = reader.iter_messages(
                    topics=sorted(topic_set) if topic_set is not None else None,
                    starting_at=start_time_ns, ending_before=end_time_ns,
                    log_time_order=log_time_order)
                for schema, channel, message in iterator:
                    yield BagMessage(
                        topic=channel.topic,
                        type_name=schema.name if schema is not None else '',
                        log_time_ns=message.log_time,
                        publish_time_ns=message.publish_time,
                        data=message.data,
                        channel=channel,
                        schema=schema,
                    )
        except GeneratorExit:
            raise
        except BagError:
            raise
        except Exception as exc:  # every mcap/zstd/struct failure means a damaged file
            raise _corrupt(self.path, exc) from None

    def decoded(self, topics: Iterable[str] | None = None,
                **kwargs: Any) -> Iterator[tuple[BagMessage, Any]]:
        """Iterate ``(BagMessage, decoded)`` pairs, decoding with :class:`Ros2Decoder`.

        Parameters
        ----------
        topics : iterable of str, optional
        **kwargs
            Passed to :meth:`messages`.

        Yields
        ------
        tuple
        """
        decoder = Ros2Decoder()
        for msg in self.messages(topics=topics, **kwargs):
            try:
                value = decoder.decode(msg.schema, msg.data)
            except ValueError as exc:
                raise CorruptBagError(str(self.path), f'{msg.topic}: {exc}') from None
            yield msg, value


def file_size(path: str | os.PathLike) -> int:
    """Size of ``path`` in bytes."""
    return os.path.getsize(path)
