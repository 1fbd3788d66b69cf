"""Exceptions of the bag tools, each rendered by the CLI as one line."""

import os


class BagError(Exception):
    """A problem with a bag file or a request about it, for the user to read.

    Parameters
    ----------
    path : str, os.PathLike or None
        The file concerned, shown before the message.
    message : str
        What went wrong, in one line.
    """

    def __init__(self, path: str | os.PathLike | None, message: str) -> None:
        super().__init__(f'{path}: {message}' if path else message)
        self.path = path
        self.message = message


class NotMcapError(BagError):
    """The file does not start with the MCAP magic bytes."""

    def __init__(self, path: str | os.PathLike) -> None:
        super().__init__(path, 'not an MCAP file')


class CorruptBagError(BagError):
    """The file is an MCAP file but cannot be read to its end (crash, truncation, damage)."""


class SchemaNotFoundError(BagError):
    """No ``.msg`` definition of a message type was found in any prefix."""
