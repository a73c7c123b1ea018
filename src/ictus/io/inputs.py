"""Input paths: the one check every reader makes before it opens a file (exists, is a regular file).

A FIFO, socket or device would block a reader for ever or feed it endless bytes, so only regular files
(or symlinks to them) are read.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from ictus.errors import FormatError, ParameterError


def as_path(path: object, what: str = "file") -> Path:
    """``path`` as a :class:`~pathlib.Path`; anything but a ``str`` or ``os.PathLike`` is a :class:`ParameterError`.

    Examples
    --------
    >>> as_path(-1, "audio file")
    Traceback (most recent call last):
    ...
    ictus.errors.ParameterError: the audio file must be a path (str or os.PathLike), got -1
    """
    if not isinstance(path, str | os.PathLike):
        raise ParameterError(f"the {what} must be a path (str or os.PathLike), got {path!r:.60}")
    try:
        return Path(path)
    except TypeError:  # an os.PathLike whose __fspath__ returns bytes
        raise ParameterError(f"the {what} must be a path (str or os.PathLike), got {path!r:.60}") from None


def require_file(path: str | os.PathLike, what: str = "file") -> Path:
    """Return ``path`` as a :class:`~pathlib.Path` if it names an existing regular file.

    Raises
    ------
    ParameterError
        ``path`` is not a ``str`` or ``os.PathLike`` (a number, ``None``, bytes).
    FormatError
        ``"<path>: no such <what>"``, ``"… is a folder; give a file"`` or ``"… is not a regular file (a pipe,
        socket or device); give a file"``.

    Examples
    --------
    >>> require_file("/dev/null")
    Traceback (most recent call last):
    ...
    ictus.errors.FormatError: /dev/null: is not a regular file (a pipe, socket or device); give a file
    """
    p = as_path(path, what)
    try:
        mode = p.stat().st_mode
    except FileNotFoundError:
        raise FormatError(f"{p}: no such {what}") from None
    except NotADirectoryError:
        raise FormatError(f"{p}: no such {what} (a parent is a file)") from None
    except OSError as exc:
        raise FormatError(f"{p}: cannot read it ({exc.strerror or exc})") from None
    if stat.S_ISDIR(mode):
        raise FormatError(f"{p}: is a folder; give a file")
    if not stat.S_ISREG(mode):
        raise FormatError(f"{p}: is not a regular file (a pipe, socket or device); give a file")
    return p
