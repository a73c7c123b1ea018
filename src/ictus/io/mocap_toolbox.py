"""Read and write MoCap Toolbox ``.mat`` files (MATLAB structs of the Jyväskylä toolbox) as :class:`Take` objects.

A MoCap Toolbox recording is a struct with ``type = 'MoCap data'``, ``data`` (frames × 3·markers, mm, gaps NaN),
``freq`` (Hz), ``markerName`` (cell of names) and ``nFrames``/``nMarkers``; one file may hold several of them
(and other variables). Layout and conventions: ``docs/mocap-formats.md``.
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ictus.errors import FormatError, ParameterError
from ictus.io.atomic import atomic_path
from ictus.io.take import Take, canonical_unit, unit_override, unit_scale, up_metadata

logger = logging.getLogger(__name__)

#: the fields a struct needs to be read as a MoCap Toolbox recording
REQUIRED_FIELDS = ("data", "freq", "markerName")
MOCAP_TYPE = "MoCap data"


@dataclass(frozen=True)
class TakeInfo:
    """One recording in a ``.mat`` file: its variable name and size (for ``ictus info`` and error messages)."""

    name: str
    n_frames: int
    n_markers: int
    sample_rate: float

    def describe(self) -> str:
        """``dance2 (1500 frames, 28 markers, 60 Hz)``."""
        return f"{self.name} ({self.n_frames} frames, {self.n_markers} markers, {self.sample_rate:g} Hz)"


def _fields(value: Any) -> list[str]:
    return list(getattr(value, "_fieldnames", []) or [])


def _is_mocap(value: Any) -> bool:
    fields = _fields(value)
    if not all(f in fields for f in REQUIRED_FIELDS):
        return False
    kind = getattr(value, "type", MOCAP_TYPE)
    return not isinstance(kind, str) or kind.strip() in (MOCAP_TYPE, "")


def _load(path: Path) -> dict[str, Any]:
    """``scipy.io.loadmat`` with the toolbox's settings; one FormatError for anything it cannot read."""
    if not path.is_file():
        raise FormatError(f"{path}: " + ("is a folder; give a file" if path.is_dir() else "no such file"))
    if path.stat().st_size == 0:
        raise FormatError(f"{path}: the file is empty")
    from scipy.io import loadmat
    from scipy.io.matlab import matfile_version

    try:
        with open(path, "rb") as fh:
            major, _minor = matfile_version(fh)
    except Exception as exc:  # scipy raises ValueError / MatReadError / TypeError on junk
        raise FormatError(f"{path}: not a MATLAB .mat file ({exc})") from None
    if major == 2:
        raise FormatError(
            f"{path}: a MATLAB v7.3 (HDF5) .mat file, which ictus does not read; re-save it in MATLAB with "
            "save(FILE, VARIABLES, '-v7') (the MoCap Toolbox's own files are v7)"
        )
    try:
        return loadmat(str(path), squeeze_me=True, struct_as_record=False, chars_as_strings=True)
    except Exception as exc:  # truncated / corrupt files raise many different errors inside scipy
        raise FormatError(f"{path}: corrupt or truncated .mat file ({type(exc).__name__}: {exc})") from None


def _recordings(contents: dict[str, Any]) -> dict[str, Any]:
    """Every MoCap Toolbox struct in the file, by variable name (``var(2)`` for elements of a struct array)."""
    found: dict[str, Any] = {}
    for name, value in contents.items():
        if name.startswith("__"):
            continue
        if _is_mocap(value):
            found[name] = value
        elif isinstance(value, np.ndarray) and value.dtype == object and value.size <= 10_000:
            for k, item in enumerate(value.ravel(order="F")):
                if _is_mocap(item):
                    found[f"{name}({k + 1})"] = item
    return found


def _number(value: Any, field: str, source: str) -> float:
    arr = np.asarray(value)
    if arr.size != 1 or arr.dtype.kind not in "biuf":
        raise FormatError(f"{source}: field '{field}' is {value!r}, not one number")
    return float(arr.ravel()[0])


def _names(value: Any, source: str) -> list[str]:
    if isinstance(value, str):
        items = [value]
    else:
        arr = np.asarray(value, dtype=object).ravel()
        items = []
        for item in arr:
            if isinstance(item, np.ndarray) and item.size == 0:
                item = ""
            if not isinstance(item, str):
                raise FormatError(f"{source}: markerName holds {item!r}, not a marker name")
            items.append(item)
    return [n.strip() for n in items]


def _info(name: str, value: Any, source: str) -> TakeInfo:
    data = np.asarray(value.data)
    n_markers = len(_names(value.markerName, source))
    n_frames = int(data.shape[0]) if data.ndim == 2 else int(data.size > 0)
    return TakeInfo(
        name=name, n_frames=n_frames, n_markers=n_markers, sample_rate=_number(value.freq, "freq", source)
    )


def list_takes(path: str | os.PathLike) -> list[TakeInfo]:
    """The MoCap Toolbox recordings a ``.mat`` file holds, in file order.

    Raises
    ------
    FormatError
        Not a readable ``.mat`` file (v7.3/HDF5 files are refused with the MATLAB command that converts them).
    """
    path = Path(path)
    found = _recordings(_load(path))
    return [_info(name, value, f"{path} ({name})") for name, value in found.items()]


def read_mocap_toolbox(path: str | os.PathLike, *, unit: str | None = None, take: str | None = None) -> Take:
    """Read one MoCap Toolbox recording from a ``.mat`` file.

    Parameters
    ----------
    path : path
        The ``.mat`` file (MATLAB v4, v5 or v7 — written by MATLAB or by ``scipy.io.savemat``).
    unit : str, optional
        Length unit of ``data`` (default ``mm``, what the toolbox's Qualisys import writes).
    take : str, optional
        The variable (recording) to read when the file holds several (``ictus info`` lists them).

    Returns
    -------
    Take
        Positions in metres, shape (n_frames, n_markers, 3); gaps (NaN) kept; ``metadata["take"]`` is the variable
        name, ``metadata["takes"]`` all of them.

    Raises
    ------
    FormatError
        No MoCap Toolbox struct in the file, a ``data`` matrix whose size does not match ``markerName`` and
        ``nFrames``, a missing or non-positive ``freq``, a v7.3 (HDF5) file, a corrupt file.
    ParameterError
        ``take`` not in the file, or not given while the file holds several (the message lists them).

    Examples
    --------
    >>> from ictus.io.shared import shared_data_path
    >>> t = read_mocap_toolbox(shared_data_path("mocap_toolbox", "mcdemo_dance2_walk2.mat"), take="walk2")
    >>> t.n_frames, t.n_markers, t.sample_rate
    (401, 28, 60.0)
    """
    path = Path(path)
    found = _recordings(_load(path))
    if not found:
        raise FormatError(
            f"{path}: no MoCap Toolbox recording in this .mat file (a struct with fields data, freq and "
            "markerName, type 'MoCap data')"
        )
    listing = ", ".join(_info(n, v, f"{path} ({n})").describe() for n, v in found.items())
    if take is None:
        if len(found) > 1:
            raise ParameterError(
                f"{path} holds {len(found)} recordings; pick one with --take NAME: {listing}"
            )
        take = next(iter(found))
    elif take not in found:
        raise ParameterError(f"{path} has no recording named {take!r}; it holds: {listing}")
    others = list(found)
    value = found[take]
    source = f"{path} ({take})" if len(found) > 1 else str(path)
    names = _names(value.markerName, source)
    if not names:
        raise FormatError(f"{source}: markerName is empty; the recording has no markers")
    rate = _number(value.freq, "freq", source)
    if not np.isfinite(rate) or rate <= 0:
        raise FormatError(f"{source}: freq is {rate:g}; the frame rate must be positive")
    data = np.asarray(value.data)
    if data.dtype.kind not in "biuf":
        raise FormatError(f"{source}: field 'data' holds {data.dtype} values, not numbers")
    if data.ndim == 1 and data.size == 3 * len(names):
        data = data[None, :]  # one frame, squeezed by loadmat
    if data.ndim != 2 or data.shape[1] != 3 * len(names):
        raise FormatError(
            f"{source}: 'data' is {'x'.join(map(str, data.shape))} but {len(names)} markers need frames x "
            f"{3 * len(names)} columns (x, y, z per marker)"
        )
    for field, expected in (("nMarkers", len(names)), ("nFrames", data.shape[0])):
        if field in _fields(value):
            said = _number(getattr(value, field), field, source)
            if said != expected:
                raise FormatError(f"{source}: {field} is {said:g} but 'data' holds {expected}")
    if np.isinf(data).any():
        frame = int(np.argwhere(np.isinf(data))[0, 0])
        raise FormatError(f"{source}: 'data' is infinite in frame {frame + 1}")
    file_unit = unit_override(unit, "mm")
    xyz = data.astype(np.float64).reshape(data.shape[0], len(names), 3) * unit_scale(file_unit, source=source)
    meta: dict[str, Any] = {"take": take, "takes": others}
    for field in ("filename", "type"):
        if isinstance(getattr(value, field, None), str):
            meta[field] = getattr(value, field)
    other = getattr(value, "other", None)
    for field in _fields(other):
        item = getattr(other, field)
        if isinstance(item, str):
            meta[f"other_{field}"] = item[:500]
    meta.update(up_metadata("z", "MoCap Toolbox convention (Qualisys lab, Z up)"))
    return Take(
        marker_names=tuple(names),
        positions=xyz,
        sample_rate=rate,
        unit=canonical_unit(file_unit, source=source),
        first_frame=1,
        format="mocap_toolbox",
        source=source,
        metadata=meta,
    )


def _struct(take: Take, unit: str) -> dict[str, Any]:
    scale = unit_scale(unit, source=take.source)
    data = (take.positions / scale).reshape(take.n_frames, 3 * take.n_markers)
    return {
        "type": MOCAP_TYPE,
        "filename": Path(take.source).name,
        "nFrames": float(take.n_frames),
        "nCameras": 0.0,
        "nMarkers": float(take.n_markers),
        "freq": float(take.sample_rate),
        "nAnalog": 0.0,
        "anaFreq": 0.0,
        "timederOrder": 0.0,
        "markerName": np.array(list(take.marker_names), dtype=object),  # a cell array, as the toolbox writes
        "data": data,
        "analogdata": np.zeros((0, 0)),
        "other": {"descr": "written by ictus", "dataIncluded": "3D"},
    }


def write_mocap_toolbox(
    takes: Take | dict[str, Take], path: str | os.PathLike, *, unit: str = "mm", compress: bool = True
) -> Path:
    """Write one or several takes as MoCap Toolbox structs in a MATLAB v5/v7 ``.mat`` file, atomically.

    ``takes`` is a take (stored as variable ``take``) or ``{variable_name: take}``; ``compress`` writes
    zlib-compressed elements as MATLAB's default v7 format does (``False``: plain v5). Gaps are NaN, as in the
    toolbox. Rigid-body groups are not stored (the toolbox has none).
    """
    from scipy.io import savemat

    path = Path(path)
    if isinstance(takes, Take):
        takes = {"take": takes}
    if not takes:
        raise ParameterError("write_mocap_toolbox needs at least one take")
    for name in takes:
        if not (name.isidentifier() and name.isascii() and len(name) <= 63):
            raise ParameterError(f"{name!r} is not a MATLAB variable name (letters, digits, _; at most 63)")
    contents = {name: _struct(t, canonical_unit(unit)) for name, t in takes.items()}
    with atomic_path(path) as tmp:
        savemat(str(tmp), contents, do_compression=compress, oned_as="column")
    return path
