"""Export a recording to CSV, one file per topic, fields flattened to columns."""

from collections.abc import Iterable
import csv
import math
import os
from pathlib import Path
from typing import Any

from .errors import BagError
from .paths import confined_path, topic_file_name
from .reader import BagReader

BASE_COLUMNS = ('log_time_ns', 'publish_time_ns', 'time_s')


def _is_message(value):
    # mcap_ros2 objects carry __slots__ of field names; rclpy messages carry
    # get_fields_and_field_types(); both are flattened field by field.
    return hasattr(value, 'get_fields_and_field_types') or (
        hasattr(type(value), '__slots__') and hasattr(type(value), '_type'))


def _fields(value):
    if hasattr(value, 'get_fields_and_field_types'):
        return list(value.get_fields_and_field_types())
    return list(type(value).__slots__)


def flatten(value: Any, prefix: str = '') -> dict[str, Any]:
    """Flatten a decoded message into ``{column: scalar}``.

    Nested messages join with ``.``; array elements get their index (``position.0``);
    ``uint8[]``/``byte[]`` data become one hex string.

    Parameters
    ----------
    value : object
        A decoded message (``mcap_ros2`` or rclpy) or a field value.
    prefix : str

    Returns
    -------
    dict
    """
    out = {}
    if _is_message(value):
        for name in _fields(value):
            out.update(flatten(getattr(value, name), f'{prefix}{name}.'))
        return out
    key = prefix[:-1]
    if isinstance(value, (bytes, bytearray)):
        out[key] = bytes(value).hex()
    elif isinstance(value, (list, tuple)) or (
            hasattr(value, 'tolist') and getattr(value, 'ndim', 0) > 0):
        for i, item in enumerate(value.tolist() if hasattr(value, 'tolist') else value):
            out.update(flatten(item, f'{prefix}{i}.'))
    elif hasattr(value, 'item') and not isinstance(value, str):  # numpy scalars
        out[key] = value.item()
    else:
        out[key] = value
    return out


def _cell(value):
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else str(value)
    return value


def export_csv(path: str | os.PathLike, out_dir: str | os.PathLike,
               topics: Iterable[str] | None = None) -> dict[str, tuple[Path, int]]:
    """Write ``<out_dir>/<topic>.csv`` for every (selected) topic.

    Two passes over the file: the first collects the columns of every topic (array lengths
    may vary between messages), the second writes rows; memory stays flat for long bags.

    Parameters
    ----------
    path : path-like
        The recording.
    out_dir : path-like
        Created if missing. Files are only ever written directly inside it.
    topics : iterable of str, optional
        Only these topics (each must exist in the file).

    Returns
    -------
    dict of str to (pathlib.Path, int)
        Topic -> (CSV path, rows written).

    Raises
    ------
    BagError
        On unreadable input, unknown topics, or topic names that would escape ``out_dir``.
    """
    reader = BagReader(path)
    columns, start_ns = {}, None
    for msg, value in reader.decoded(topics=topics, log_time_order=False):
        cols = columns.setdefault(msg.topic, {})
        for key in flatten(value):
            cols.setdefault(key, None)
        start_ns = msg.log_time_ns if start_ns is None else min(start_ns, msg.log_time_ns)
    if topics is not None:
        missing = sorted(set(topics) - set(columns))
        if missing:
            raise BagError(str(path), f'no messages on topic(s): {", ".join(missing)}')
    targets = {}
    for topic in columns:
        # Validated before anything is written: a hostile name aborts the whole export.
        targets[topic] = confined_path(out_dir, topic_file_name(topic, '.csv'))
    if targets:
        next(iter(targets.values())).parent.mkdir(parents=True, exist_ok=True)
    files, writers, counts = {}, {}, {}
    try:
        for topic, target in targets.items():
            files[topic] = open(target, 'w', newline='', encoding='utf-8')
            writers[topic] = csv.writer(files[topic])
            writers[topic].writerow(list(BASE_COLUMNS) + list(columns[topic]))
            counts[topic] = 0
        for msg, value in reader.decoded(topics=topics, log_time_order=True):
            flat = flatten(value)
            row = [msg.log_time_ns, msg.publish_time_ns,
                   f'{(msg.log_time_ns - start_ns) * 1e-9:.9f}']
            row += [_cell(flat.get(key, '')) for key in columns[msg.topic]]
            writers[msg.topic].writerow(row)
            counts[msg.topic] += 1
    finally:
        for f in files.values():
            f.close()
    return {topic: (targets[topic], counts[topic]) for topic in targets}
