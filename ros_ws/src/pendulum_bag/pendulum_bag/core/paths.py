"""Output paths derived from topic names, confined to the directory the user chose."""

import os
from pathlib import Path
import re

from .errors import BagError

_SAFE = re.compile(r'^[A-Za-z0-9_]+$')


def topic_file_name(topic: str, suffix: str) -> str:
    """A file name for a topic: ``/a/b`` -> ``a__b<suffix>``.

    Parameters
    ----------
    topic : str
        A ROS topic name (``/`` separated tokens of letters, digits, underscores).
    suffix : str
        E.g. ``'.csv'``.

    Returns
    -------
    str

    Raises
    ------
    BagError
        If the name has anything else in it (``..``, backslashes, NUL, ...), since topic names
        come from the file and must not choose where we write.
    """
    tokens = topic.strip('/').split('/')
    if not topic.startswith('/') or not all(_SAFE.match(t) for t in tokens):
        raise BagError(None, f'refusing topic name {topic!r}: not a valid ROS topic name, '
                             'it could write outside the output directory')
    return '__'.join(tokens) + suffix


def confined_path(out_dir: str | os.PathLike, file_name: str) -> Path:
    """Join ``out_dir`` and ``file_name``, refusing anything that resolves outside ``out_dir``.

    Parameters
    ----------
    out_dir : path-like
    file_name : str

    Returns
    -------
    pathlib.Path

    Raises
    ------
    BagError
    """
    base = Path(out_dir).resolve()
    target = (base / file_name).resolve()
    if target.parent != base:
        raise BagError(None, f'refusing output path {file_name!r}: outside {base}')
    return target
