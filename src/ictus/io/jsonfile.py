"""JSON helpers: read a file with errors that name it, and turn numpy values into JSON (writing goes through
:func:`ictus.io.atomic.atomic_open`)."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from ictus.errors import FormatError


def read_json(path: str | os.PathLike) -> Any:
    """Parse the JSON document in ``path``.

    Raises
    ------
    FormatError
        The file does not exist, is not UTF-8 text or is not valid JSON.
    """
    path = Path(path)
    if not path.is_file():
        raise FormatError(f"{path}: " + ("is a folder; give a file" if path.is_dir() else "no such file"))
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise FormatError(f"{path}: not valid JSON ({exc})") from None


def json_default(obj: Any) -> Any:
    """``default=`` for :func:`json.dumps`: numpy scalars become numbers, arrays become lists."""
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"{type(obj).__name__} is not JSON-serialisable")
