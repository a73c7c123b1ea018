"""ictus's own ``.npz`` formats for :class:`~ictus.data.Recording` and :class:`~ictus.data.Gestures`.

Loaded with ``allow_pickle=False``; every file carries ``format`` and ``version`` keys (``docs/formats.md``).
"""

from __future__ import annotations

import contextlib
import json
import os
import zipfile
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ictus.data import Gestures, Recording
from ictus.errors import DataError, FormatError, ParameterError
from ictus.io.atomic import atomic_path
from ictus.io.inputs import require_file
from ictus.io.jsonfile import json_default
from ictus.io.kinds import wrong_kind

RECORDING_FORMAT = "ictus.recording"
GESTURES_FORMAT = "ictus.gestures"
VERSION = 1
#: Largest array an ictus NPZ file may declare (bytes, uncompressed): 10⁷ frames of 6 markers fit in 1.4 GB.
MAX_ARRAY_BYTES = 4 * 2**30


def _metadata_json(metadata: dict[str, Any]) -> np.ndarray:
    try:
        return np.array(json.dumps(metadata, sort_keys=True, default=json_default))
    except (TypeError, ValueError) as exc:
        raise DataError(f"metadata is not JSON-serialisable: {exc}") from None


def _save(path: str | os.PathLike, arrays: dict[str, np.ndarray]) -> Path:
    target = Path(path)
    if target.suffix != ".npz":
        raise FormatError(f"{target}: ictus NPZ files must end in .npz")
    with atomic_path(target) as tmp:
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, **arrays)
    return target


def read_npz(
    path: str | os.PathLike, expected_format: str | None = None
) -> tuple[str, dict[str, np.ndarray]]:
    """Read an ictus NPZ file into a dict of arrays, checking its format tag and version.

    Returns ``(format, arrays)``. Never unpickles: object arrays make the file invalid.
    """
    path = require_file(path)
    if not zipfile.is_zipfile(path):
        raise FormatError(
            f"{path}: not a readable .npz file (not a zip archive){wrong_kind(path, 'recording')}"
        )
    _check_headers(path)
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {key: npz[key] for key in npz.files}
    except (zipfile.BadZipFile, OSError, EOFError, zlib.error) as exc:
        raise FormatError(f"{path}: not a readable .npz file ({exc})") from None
    except MemoryError:
        raise FormatError(f"{path}: an array is too large to load") from None
    except ValueError as exc:
        raise FormatError(f"{path}: holds pickled objects, which ictus refuses to load ({exc})") from None
    fmt = str(arrays.get("format", "")) if arrays.get("format", np.zeros(0)).size == 1 else ""
    if fmt not in (RECORDING_FORMAT, GESTURES_FORMAT):
        raise FormatError(f"{path}: not an ictus recording or gestures file (format tag {fmt!r})")
    if expected_format is not None and fmt != expected_format:
        raise FormatError(
            f"{path}: holds {fmt}, expected {expected_format}{wrong_kind(path, expected_format[6:])}"
        )
    version = arrays.get("version", np.array(-1))
    version = int(version.item()) if version.size == 1 and version.dtype.kind in "iu" else -1
    if version > VERSION:
        raise FormatError(
            f"{path}: format version {version} is newer than this ictus ({VERSION}); upgrade ictus"
        )
    if version < 1:
        raise FormatError(f"{path}: missing or invalid version ({version})")
    return fmt, arrays


def _check_headers(path: Path) -> None:
    """Read every member's ``.npy`` header first: refuse object arrays and sizes no ictus file has."""
    try:
        with zipfile.ZipFile(path) as zf:
            for info in zf.infolist():
                if not info.filename.endswith(".npy"):
                    continue
                with zf.open(info) as fh:
                    version = np.lib.format.read_magic(fh)
                    if version == (1, 0):
                        shape, _, dtype = np.lib.format.read_array_header_1_0(fh)
                    else:
                        shape, _, dtype = np.lib.format.read_array_header_2_0(fh)
                if dtype.hasobject:
                    raise FormatError(f"{path}: holds pickled objects, which ictus refuses to load")
                nbytes = int(np.prod(shape, dtype=object)) * dtype.itemsize
                if nbytes > MAX_ARRAY_BYTES:
                    raise FormatError(
                        f"{path}: array {info.filename[:-4]!r} declares {nbytes / 2**30:.3g} GiB "
                        f"(shape {shape}); more than the {MAX_ARRAY_BYTES / 2**30:g} GiB ictus loads"
                    )
    except FormatError:
        raise
    except (zipfile.BadZipFile, OSError, EOFError, ValueError, zlib.error) as exc:
        raise FormatError(f"{path}: not a readable .npz file ({exc})") from None


def _scalar(arrays: dict[str, np.ndarray], key: str, path: str | os.PathLike, kind: type) -> Any:
    """A 0-d (or 1-element) numeric or string field of an NPZ file as ``kind``, or a FormatError naming it."""
    value = _need(arrays, key, path)
    if value.size != 1 or value.ndim > 1:
        raise FormatError(f"{path}: {key!r} must be a single value, got shape {value.shape}")
    item = value.reshape(()).item()
    if kind is str:
        if not isinstance(item, str):
            raise FormatError(f"{path}: {key!r} must be text, got {item!r}")
        return item
    if isinstance(item, bool | str | bytes | complex) or not isinstance(item, int | float):
        raise FormatError(f"{path}: {key!r} must be a number, got {item!r}")
    if not np.isfinite(item):
        raise FormatError(f"{path}: {key!r} must be finite, got {item!r}")
    if kind is int:
        if item != int(item):
            raise FormatError(f"{path}: {key!r} must be an integer, got {item!r}")
        return int(item)
    return float(item)


@contextlib.contextmanager
def _invalid(path: str | os.PathLike) -> Iterator[None]:
    """A file whose arrays do not make a valid data object is a FormatError that names the file."""
    try:
        yield
    except FormatError:
        raise
    except (DataError, ParameterError) as exc:
        raise FormatError(f"{path}: {exc}") from None
    except (TypeError, ValueError) as exc:
        raise FormatError(f"{path}: malformed arrays ({exc})") from None


def _need(arrays: dict[str, np.ndarray], key: str, path: str | os.PathLike) -> np.ndarray:
    if key not in arrays:
        raise FormatError(f"{path}: missing array {key!r}")
    return arrays[key]


def _metadata(arrays: dict[str, np.ndarray], path: str | os.PathLike) -> dict[str, Any]:
    try:
        meta = json.loads(str(arrays.get("metadata_json", "{}")))
    except (ValueError, RecursionError) as exc:
        raise FormatError(f"{path}: metadata_json is not valid JSON ({exc})") from None
    if not isinstance(meta, dict):
        raise FormatError(f"{path}: metadata_json must hold a JSON object")
    return meta


def save_recording(recording: Recording, path: str | os.PathLike) -> Path:
    """Write ``recording`` to ``path`` (``.npz``), atomically."""
    return _save(
        path,
        {
            "format": np.array(RECORDING_FORMAT),
            "version": np.array(VERSION),
            "hand": recording.hand,
            "chest": recording.chest,
            "sample_rate": np.array(recording.sample_rate),
            "beat_times": recording.beat_times,
            "meter": np.array(recording.meter),
            "metadata_json": _metadata_json(recording.metadata),
        },
    )


def recording_from_arrays(arrays: dict[str, np.ndarray], path: str | os.PathLike) -> Recording:
    """Build a :class:`Recording` from the arrays of an ictus recording NPZ file."""
    with _invalid(path):
        return Recording(
            hand=_need(arrays, "hand", path),
            chest=_need(arrays, "chest", path),
            sample_rate=_scalar(arrays, "sample_rate", path, float),
            beat_times=_need(arrays, "beat_times", path),
            meter=_scalar(arrays, "meter", path, int),
            metadata=_metadata(arrays, path),
        )


def load_recording(path: str | os.PathLike) -> Recording:
    """Read a recording written by :func:`save_recording`."""
    _, arrays = read_npz(path, RECORDING_FORMAT)
    return recording_from_arrays(arrays, path)


def save_gestures(gestures: Gestures, path: str | os.PathLike) -> Path:
    """Write ``gestures`` to ``path`` (``.npz``), atomically."""
    return _save(
        path,
        {
            "format": np.array(GESTURES_FORMAT),
            "version": np.array(VERSION),
            "data": gestures.data,
            "t": gestures.t,
            "channels": np.array(gestures.channels),
            "bars": gestures.bars,
            "bar_duration": np.array(gestures.bar_duration),
            "meter": np.array(gestures.meter),
            "normalisation": np.array(gestures.normalisation),
            "metadata_json": _metadata_json(gestures.metadata),
        },
    )


def gestures_from_arrays(arrays: dict[str, np.ndarray], path: str | os.PathLike) -> Gestures:
    """Build :class:`Gestures` from the arrays of an ictus gestures NPZ file."""
    with _invalid(path):
        return Gestures(
            data=_need(arrays, "data", path),
            t=_need(arrays, "t", path),
            channels=tuple(str(c) for c in _need(arrays, "channels", path)),
            bars=_need(arrays, "bars", path),
            bar_duration=_scalar(arrays, "bar_duration", path, float),
            meter=_scalar(arrays, "meter", path, int),
            normalisation=_scalar(arrays, "normalisation", path, str),
            metadata=_metadata(arrays, path),
        )


def load_gestures(path: str | os.PathLike) -> Gestures:
    """Read gestures written by :func:`save_gestures`."""
    _, arrays = read_npz(path, GESTURES_FORMAT)
    return gestures_from_arrays(arrays, path)


def load_any(path: str | os.PathLike) -> Recording | Gestures:
    """Read either kind of ictus NPZ file, whichever ``path`` holds."""
    fmt, arrays = read_npz(path)
    if fmt == RECORDING_FORMAT:
        return recording_from_arrays(arrays, path)
    return gestures_from_arrays(arrays, path)
