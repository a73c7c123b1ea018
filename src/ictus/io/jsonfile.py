"""JSON helpers: read a file with errors that name it, and turn numpy values into JSON (writing goes through
:func:`ictus.io.atomic.atomic_open`)."""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np

from ictus.errors import FormatError
from ictus.io.inputs import require_file

#: Largest JSON document ictus reads (bytes): its own files are a few MB at most.
MAX_JSON_BYTES = 256 * 2**20
#: Deepest nesting of arrays and objects accepted (ictus writes at most 4 levels).
MAX_JSON_DEPTH = 64


def read_json(path: str | os.PathLike, *, allow_nan: bool = False) -> Any:
    """Parse the JSON document in ``path``: strict JSON, finite numbers, bounded size and nesting.

    ``allow_nan`` lets ``NaN``/``Infinity`` through as floats, for a reader that then says *where* a value is not
    a number (``ictus robot`` names the sample of a targets file).

    Raises
    ------
    FormatError
        The file does not exist or is not a regular file, is not UTF-8 text, is not valid JSON, holds
        ``NaN``/``Infinity`` or a number out of range, or is nested deeper than :data:`MAX_JSON_DEPTH`.
    """
    path = require_file(path)
    if path.stat().st_size > MAX_JSON_BYTES:
        raise FormatError(f"{path}: larger than {MAX_JSON_BYTES >> 20} MiB; not a file ictus wrote")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise FormatError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    depth = _max_depth(text)
    if depth > MAX_JSON_DEPTH:
        raise FormatError(
            f"{path}: nested {depth} levels deep (at most {MAX_JSON_DEPTH}); not a file ictus wrote"
        )
    try:
        if allow_nan:
            return json.loads(text, parse_int=_int)
        return json.loads(text, parse_constant=_refuse_constant, parse_float=_finite_float, parse_int=_int)
    except json.JSONDecodeError as exc:
        raise FormatError(f"{path}: not valid JSON ({exc})") from None
    except (ValueError, RecursionError) as exc:
        raise FormatError(f"{path}: not valid JSON ({exc})") from None


def _max_depth(text: str) -> int:
    """Deepest nesting of ``[``/``{`` outside strings (a cheap scan; json.loads would recurse)."""
    import re

    stripped = re.sub(r'"(?:[^"\\]|\\.)*"', '""', text)
    depth = deepest = 0
    for ch in re.findall(r"[\[\]{}]", stripped):
        if ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth -= 1
    return deepest


def _refuse_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON number")


def _finite_float(text: str) -> float:
    value = float(text)
    if not np.isfinite(value):
        raise ValueError(f"number {text[:20]} is out of range")
    return value


def _int(text: str) -> int:
    if len(text.lstrip("-")) > 20:
        raise ValueError(f"integer {text[:20]}… has {len(text)} digits")
    return int(text)


def json_default(obj: Any) -> Any:
    """``default=`` for :func:`json.dumps`: numpy scalars become numbers, arrays become lists."""
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"{type(obj).__name__} is not JSON-serialisable")
