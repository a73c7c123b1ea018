"""Read and write C3D files (Vicon, Qualisys, Optotrak, Motive …) as a :class:`~ictus.io.take.Take`, via ezc3d.

Point labels, ``POINT:RATE``, ``POINT:UNITS`` and the header's first frame are kept; a point whose residual is
negative (the C3D "invalid" flag) is a gap. Details in ``docs/mocap-formats.md``.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path
from typing import Any

import numpy as np

from ictus.errors import FormatError
from ictus.io.atomic import atomic_path
from ictus.io.inputs import require_file
from ictus.io.take import Take, canonical_unit, parse_up, unit_override, unit_scale, up_metadata

logger = logging.getLogger(__name__)


def _param(params: dict[str, Any], group: str, name: str) -> Any:
    try:
        return params[group][name]["value"]
    except (KeyError, TypeError):
        return None


def _is_c3d(path: Path) -> bool:
    with open(path, "rb") as fh:
        head = fh.read(2)
    return len(head) == 2 and head[1] == 0x50


def _layout(path: Path) -> tuple[int, int, int] | None:
    """``(data_offset, frame_bytes, n_frames)`` announced by the C3D header, or None when it cannot tell.

    ezc3d reads a truncated file without complaint (and rewrites POINT:FRAMES to what it found), so the size
    is checked against the header: 16-bit words 2 (points), 3 (analog values per frame), 4-5 (first and last
    frame), 7-8 (scale; negative = float data) and 9 (first data block).
    """
    with open(path, "rb") as fh:
        header = fh.read(512)
        fh.seek(max(header[0] - 1, 0) * 512 + 3)
        processor = fh.read(1)
    order = ">" if processor == b"\x56" else "<"  # 86 = MIPS (big-endian); Intel and DEC are little-endian
    words = np.frombuffer(header[:24], dtype=f"{order}u2")
    n_points, n_analog, first, last = (int(w) for w in words[1:5])
    scale = float(np.frombuffer(header[12:16], dtype=f"{order}f4")[0])
    data_start = int(words[8])
    if last < first or data_start < 2 or not np.isfinite(scale) or n_points + n_analog == 0:
        return None
    value_bytes = 4 if scale < 0 else 2
    return (data_start - 1) * 512, (4 * n_points + n_analog) * value_bytes, last - first + 1


def _check_size(path: Path) -> str | None:
    """Refuse a file cut inside a frame; describe one cut at a frame boundary (returned, to be reported)."""
    layout = _layout(path)
    if layout is None:
        return None
    offset, frame_bytes, n_frames = layout
    present = path.stat().st_size - offset
    if present >= frame_bytes * n_frames:
        return None
    whole, partial = divmod(max(present, 0), frame_bytes)
    if partial or whole == 0:
        raise FormatError(
            f"{path}: truncated C3D file: the header announces {n_frames} frames of {frame_bytes} bytes but the "
            f"data stop inside frame {whole + 1}"
        )
    return f"truncated at a frame boundary: the header announces {n_frames} frames, the file holds {whole}"


def read_c3d(path: str | os.PathLike, *, unit: str | None = None) -> Take:
    """Read the 3-D points of a C3D file.

    Parameters
    ----------
    path : path
        The ``.c3d`` file.
    unit : str, optional
        Override ``POINT:UNITS`` (``mm``, ``cm``, ``m``); files without it are taken to be in mm.

    Returns
    -------
    Take
        Positions in metres, shape (n_frames, n_points, 3); ``first_frame`` is the C3D frame number (from 1).

    Raises
    ------
    FormatError
        Not a C3D file, one cut inside a frame or otherwise corrupt, no points, an unknown unit. A file cut
        exactly at a frame boundary (like the shared ``Optotrak.c3d``: 29 of the 1149 frames its header
        announces) is read with a logged warning and ``metadata["truncated"]`` saying so.
    """
    path = require_file(path)
    source = str(path)
    if path.stat().st_size < 512 or not _is_c3d(path):
        raise FormatError(f"{path}: not a C3D file (the header block's second byte must be 0x50)")
    truncated = _check_size(path)
    if truncated:
        logger.warning("%s: %s; reading those", path, truncated)
    import ezc3d

    try:
        c3d = ezc3d.c3d(str(path), extract_forceplat_data=False)
    except Exception as exc:  # ezc3d raises RuntimeError/IndexError/… on corrupt files
        raise FormatError(f"{path}: corrupt or truncated C3D file ({type(exc).__name__}: {exc})") from None
    params = c3d["parameters"]
    points = np.asarray(c3d["data"]["points"], dtype=np.float64)
    if points.ndim != 3 or points.shape[1] == 0 or points.shape[2] == 0:
        raise FormatError(f"{path}: the C3D file holds no 3-D points")
    n_points = points.shape[1]
    labels = [str(s).strip() for s in (_param(params, "POINT", "LABELS") or [])]
    # more than 255 points continue in LABELS2, LABELS3 …
    for extra in ("LABELS2", "LABELS3", "LABELS4"):
        labels += [str(s).strip() for s in (_param(params, "POINT", extra) or [])]
    labels = labels[:n_points] + [f"Point_{i + 1}" for i in range(len(labels), n_points)]
    seen: dict[str, int] = {}
    for i, label in enumerate(labels):
        if not label:
            label = f"Point_{i + 1}"
        if label in seen:
            seen[label] += 1
            label = f"{label} ({seen[label]})"
        else:
            seen[label] = 1
        labels[i] = label
    rate_value = _param(params, "POINT", "RATE")
    rate = float(np.asarray(rate_value).ravel()[0]) if rate_value is not None and np.size(rate_value) else 0.0
    if not np.isfinite(rate) or rate <= 0:
        rate = float(c3d["header"]["points"]["frame_rate"])
    if not np.isfinite(rate) or rate <= 0:
        raise FormatError(f"{path}: POINT:RATE is {rate:g}; the frame rate is missing")
    units = _param(params, "POINT", "UNITS")
    file_unit = unit_override(
        unit, str(units[0]).strip() if units is not None and len(units) and str(units[0]).strip() else "mm"
    )
    scale = unit_scale(file_unit, source=f"{source} (POINT:UNITS)")
    xyz = np.transpose(points[:3], (2, 1, 0)) * scale  # (4, n_points, n_frames) -> (n_frames, n_points, 3)
    residuals = c3d["data"]["meta_points"].get("residuals") if "meta_points" in c3d["data"] else None
    if residuals is not None and np.size(residuals):
        res = np.asarray(residuals, dtype=np.float64)[0].T  # (n_frames, n_points)
        xyz[res < 0] = np.nan
    xyz[~np.isfinite(xyz).all(axis=-1)] = np.nan
    meta = {
        "description": " ".join(
            str(d) for d in (_param(params, "POINT", "DESCRIPTIONS") or []) if str(d).strip()
        )[:500],
        "n_analog_channels": int(np.asarray(_param(params, "ANALOG", "USED") or [0]).ravel()[0]),
    }
    if truncated:
        meta["truncated"] = truncated
    meta.update(_screen_axes(params, source))
    return Take(
        marker_names=tuple(labels),
        positions=xyz,
        sample_rate=rate,
        unit=canonical_unit(file_unit, source=source),
        first_frame=int(c3d["header"]["points"]["first_frame"]) + 1,
        format="c3d",
        source=source,
        metadata=meta,
    )


def _screen_axes(params: dict[str, Any], source: str) -> dict[str, str]:
    """``lab_up`` from ``POINT:Y_SCREEN`` (the axis drawn upwards on screen), when the file has it."""
    out: dict[str, str] = {}
    for name in ("X_SCREEN", "Y_SCREEN"):
        value = _param(params, "POINT", name)
        text = str(value[0]).strip() if value is not None and len(value) else ""
        if not text:
            continue
        try:
            axis = parse_up(text, source=f"{source} (POINT:{name})")
        except FormatError as exc:
            logger.warning("%s; ignored", exc)
            continue
        if name == "Y_SCREEN":
            out.update(up_metadata(axis, "C3D POINT:Y_SCREEN"))
        else:
            out["lab_x_screen"] = axis
    return out


def write_c3d(take: Take, path: str | os.PathLike, *, unit: str = "mm") -> Path:
    """Write ``take`` as a C3D file (float points, ``POINT:UNITS`` = ``unit``), atomically.

    Gaps are written as NaN (residual -1). Rigid-body groups are not stored (C3D has no such group). A known
    ``metadata["lab_up"]`` is written as ``POINT:Y_SCREEN`` (with an ``X_SCREEN`` across it).
    """
    import ezc3d

    path = Path(path)
    scale = unit_scale(unit, source=str(path))
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [float(take.sample_rate)]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = list(take.marker_names)
    c3d.add_parameter("POINT", "UNITS", [canonical_unit(unit)])
    up = take.metadata.get("lab_up")
    if up is not None:
        up = parse_up(up, source=str(path))
        across = next(a for a in "xyz" if a != up.lstrip("-"))
        sign = "-" if up.startswith("-") else "+"
        c3d.add_parameter("POINT", "X_SCREEN", [f"+{across.upper()}"])
        c3d.add_parameter("POINT", "Y_SCREEN", [f"{sign}{up.lstrip('-').upper()}"])
    pts = np.ones((4, take.n_markers, take.n_frames))
    pts[:3] = np.transpose(take.positions / scale, (2, 1, 0))
    c3d["data"]["points"] = pts
    c3d["header"]["points"]["first_frame"] = max(int(take.first_frame) - 1, 0)
    with atomic_path(path) as tmp:
        c3d.write(str(tmp))
    return path
