"""Read and write OptiTrack Motive CSV exports (format 1.2x) as a :class:`~ictus.io.take.Take`.

Layout, units and what ictus keeps from the file are described in ``docs/mocap-formats.md``.
"""

from __future__ import annotations

import csv
import logging
import os
from pathlib import Path

import numpy as np

from ictus.errors import FormatError
from ictus.io._table import at, check_times, check_times_match_rate, csv_rows, numeric_block, read_text
from ictus.io.atomic import atomic_open
from ictus.io.take import Take, parse_up, unit_override, unit_scale, up_metadata

logger = logging.getLogger(__name__)

_POINT_TYPES = {"marker": 0, "rigid body marker": 1, "bone marker": 1}
_BODY_TYPES = {"rigid body", "bone"}
_HEADER_LABELS = {"type", "name", "id", "parent"}
_UNIT_NAMES = {"m": "Meters", "cm": "Centimeters", "mm": "Millimeters"}


def _settings(cells: list[str], source: str) -> dict[str, str]:
    if not cells or cells[0].strip() != "Format Version":
        raise FormatError(
            f"{at(source, 1)}: not an OptiTrack Motive CSV export (the first row should start with 'Format Version')"
        )
    return {cells[i].strip(): cells[i + 1].strip() for i in range(0, len(cells) - 1, 2) if cells[i].strip()}


def _version(settings: dict[str, str], source: str) -> str:
    version = settings.get("Format Version", "")
    try:
        major, minor = (int(p) for p in version.split(".")[:2])
    except ValueError:
        raise FormatError(f"{at(source, 1)}: unreadable Format Version {version!r}") from None
    if (major, minor) < (1, 2):
        raise FormatError(
            f"{at(source, 1)}: Motive CSV format {version} is too old (layout before 1.2); "
            "export again from Motive 1.10 or newer"
        )
    if major > 1:
        logger.warning("%s: Motive CSV format %s is newer than the 1.2x layout ictus knows", source, version)
    return version


def _rate(settings: dict[str, str], source: str) -> float:
    for key in ("Export Frame Rate", "Capture Frame Rate"):
        if key in settings:
            try:
                rate = float(settings[key])
            except ValueError:
                raise FormatError(f"{at(source, 1)}: {key} is {settings[key]!r}, not a number") from None
            if not np.isfinite(rate) or rate <= 0:
                raise FormatError(
                    f"{at(source, 1)}: {key} is {settings[key]!r}; it must be a positive number"
                )
            return rate
    raise FormatError(f"{at(source, 1)}: no Export Frame Rate or Capture Frame Rate in the settings row")


def read_motive(path: str | os.PathLike, *, unit: str | None = None) -> Take:
    """Read an OptiTrack Motive CSV export.

    Markers (labelled or not) and solved rigid-body markers become points; a rigid body becomes the group of
    the markers whose names start with ``"<body>:"`` (Motive 2+) or ``"<body>_"`` (older). A rigid body
    exported without its markers becomes one point at its pivot. Rotations are ignored.

    Parameters
    ----------
    path : path
        The ``.csv`` export.
    unit : str, optional
        Override the file's ``Length Units`` (``mm``, ``cm``, ``m``) when the file states it wrongly.

    Returns
    -------
    Take
        Positions in metres, shape (n_frames, n_markers, 3); empty cells are NaN gaps.

    Raises
    ------
    FormatError
        Not a Motive export, a missing header row, truncated or non-numeric rows, bad time stamps; the message
        names the file and the line.
    """
    source = str(path)
    text = read_text(path, what="Motive CSV export")
    rows = csv_rows(text, source=source)
    settings = _settings(rows[0], source)
    version = _version(settings, source)
    rate = _rate(settings, source)
    file_unit = unit_override(unit, settings.get("Length Units", "Meters"))
    scale = unit_scale(file_unit, source=source)

    header: dict[str, list[str]] = {}
    frame_line = None
    for k in range(1, len(rows)):
        cells = rows[k]
        if not any(c.strip() for c in cells):
            continue
        first = cells[0].strip()
        label = cells[1].strip().lower() if len(cells) > 1 else ""
        if first == "Frame":
            frame_line = k
            break
        if first == "" and label in _HEADER_LABELS:
            header[label] = cells
        elif first == "" and label == "":
            header["component"] = cells
        else:
            raise FormatError(
                f"{at(source, k + 1)}: expected a header row (',Type,…', ',Name,…', ',,Position,…' or "
                f"'Frame,Time (Seconds),…'), found {','.join(cells[:3])!r}"
            )
    if frame_line is None:
        raise FormatError(f"{source}: no 'Frame,Time (Seconds),…' row; the header is incomplete or truncated")
    for need in ("type", "name", "component"):
        if need not in header:
            label = {"type": ",Type,…", "name": ",Name,…", "component": ",,Position,…"}[need]
            raise FormatError(f"{source}: missing the {label} header row above line {frame_line + 1}")
    axes = [c.strip() for c in rows[frame_line]]
    if len(axes) < 2 or not axes[1].lower().startswith("time"):
        raise FormatError(f"{at(source, frame_line + 1)}: the second column must be 'Time (Seconds)'")

    def cell(row: list[str], j: int) -> str:
        return row[j].strip() if j < len(row) else ""

    # (type, name, id) -> {axis: column}, in file order
    groups: dict[tuple[str, str, str], dict[str, int]] = {}
    for j in range(2, len(axes)):
        kind = cell(header["type"], j).lower()
        if cell(header["component"], j).lower() != "position" or axes[j] not in ("X", "Y", "Z"):
            continue
        key = (kind, cell(header["name"], j), cell(header.get("id", []), j))
        groups.setdefault(key, {})[axes[j]] = j
    groups = {
        k: v for k, v in groups.items() if len(v) == 3 and (k[0] in _POINT_TYPES or k[0] in _BODY_TYPES)
    }
    if not groups:
        raise FormatError(f"{source}: no marker or rigid-body Position X/Y/Z columns in the header")

    data_rows = rows[frame_line + 1 :]
    while data_rows and not any(c.strip() for c in data_rows[-1]):
        data_rows.pop()
    if not data_rows:
        raise FormatError(f"{source}: the header is there but no frames follow (truncated export?)")
    first_line = frame_line + 2
    last_needed = max(max(g.values()) for g in groups.values())
    for k, row in enumerate(data_rows):
        if not any(c.strip() for c in row):
            raise FormatError(f"{at(source, first_line + k)}: empty line inside the data")
        if len(row) <= last_needed or any(c.strip() for c in row[len(axes) :]):
            raise FormatError(
                f"{at(source, first_line + k)}: {len(row)} values where the header has {len(axes)} columns; "
                "the file is truncated or uses another delimiter"
            )
    columns = [0, 1] + [j for g in groups.values() for j in (g["X"], g["Y"], g["Z"])]
    names = [axes[0], axes[1]] + [f"{k[1]} {a}" for k in groups for a in "XYZ"]
    picked = [[r[j] if j < len(r) else "" for j in columns] for r in data_rows]
    values = numeric_block(
        picked, n_columns=len(columns), source=source, first_line=first_line, columns=names
    )
    frames, times = values[:, 0], values[:, 1]
    check_times(frames, source=source, first_line=first_line, what="frame number")
    check_times_match_rate(times, rate, source=source, first_line=first_line)
    total = settings.get("Total Exported Frames")
    if total is not None and total.isdigit() and int(total) > len(data_rows):
        raise FormatError(
            f"{source}: the settings row promises {total} exported frames but only {len(data_rows)} follow; "
            "the file is truncated"
        )

    xyz = values[:, 2:].reshape(len(data_rows), len(groups), 3) * scale
    keys = list(groups)
    # one point per name, in order of first appearance; a measured marker wins over its solved copy
    chosen: dict[str, int] = {}
    bodies: list[tuple[str, int]] = []
    for g, (kind, name, _) in enumerate(groups):
        if kind in _BODY_TYPES:
            bodies.append((name, g))
        elif name not in chosen or (_POINT_TYPES[kind] == 0 and _POINT_TYPES[keys[chosen[name]][0]] != 0):
            chosen[name] = g
    point_names = list(chosen)
    point_cols = list(chosen.values())
    rigid: dict[str, tuple[str, ...]] = {}
    for body, g in bodies:
        members = tuple(n for n in point_names if n.startswith((f"{body}:", f"{body}_")))
        if not members:
            if body in point_names:
                continue
            point_names.append(body)
            point_cols.append(g)
            members = (body,)
        rigid[body] = members
    meta = {
        "format_version": version,
        "take_name": settings.get("Take Name", ""),
        "capture_start_time": settings.get("Capture Start Time", ""),
        "rotation_type": settings.get("Rotation Type", ""),
        "coordinate_space": settings.get("Coordinate Space", ""),
    }
    # Motive's lab is Y-up; its CSV header does not record the export's axis convention. ictus's writer adds
    # an "Up Axis" pair when the take is not Y-up, and a file that has one is believed.
    if settings.get("Up Axis", "").strip():
        meta.update(
            up_metadata(parse_up(settings["Up Axis"], source=at(source, 1)), "Motive header 'Up Axis'")
        )
    else:
        meta.update(
            up_metadata("y", "Motive default (Y up; the CSV header does not record the axis convention)")
        )
    return Take(
        marker_names=tuple(point_names),
        positions=xyz[:, point_cols],
        sample_rate=rate,
        rigid_bodies=rigid,
        unit=file_unit,
        first_frame=int(frames[0]),
        format="motive",
        source=source,
        metadata=meta,
    )


def _quaternions(markers: np.ndarray) -> np.ndarray:
    """Orientation (x, y, z, w) of a rigid marker set relative to its first complete frame, (n_frames, 4).

    Kabsch: the rotation that best maps the first complete frame's centred markers onto each frame's.
    Frames with a missing marker get NaN.
    """
    n = markers.shape[0]
    out = np.full((n, 4), np.nan)
    ok = ~np.isnan(markers).any(axis=(1, 2))
    if markers.shape[1] < 3 or not ok.any():
        return out
    centred = markers - markers.mean(axis=1, keepdims=True)
    ref = centred[np.argmax(ok)]
    h = np.einsum("mi,fmj->fij", ref, np.nan_to_num(centred[ok]))
    u, _, vt = np.linalg.svd(h)
    d = np.sign(np.linalg.det(np.einsum("fij,fjk->fik", u, vt)))
    fix = np.ones((d.size, 3))
    fix[:, 2] = d
    rot = np.einsum("fji,fj,fkj->fik", vt, fix, u)  # R = V diag(1,1,d) U^T
    tr = np.trace(rot, axis1=1, axis2=2)
    w = np.sqrt(np.clip(1.0 + tr, 0.0, None)) / 2
    safe = np.maximum(4 * w, 1e-12)
    q = np.stack(
        [
            (rot[:, 2, 1] - rot[:, 1, 2]) / safe,
            (rot[:, 0, 2] - rot[:, 2, 0]) / safe,
            (rot[:, 1, 0] - rot[:, 0, 1]) / safe,
            w,
        ],
        axis=1,
    )
    out[ok] = q / np.linalg.norm(q, axis=1, keepdims=True)
    return out


def write_motive(
    take: Take, path: str | os.PathLike, *, unit: str = "m", take_name: str | None = None
) -> Path:
    """Write ``take`` as a Motive CSV export (format 1.23), atomically.

    Every rigid body is written as a ``Rigid Body`` (pivot = centroid of its markers, quaternion relative to
    its first complete frame) followed by its markers; other markers follow as ``Marker`` columns. NaN
    positions become empty cells, as in Motive.

    Parameters
    ----------
    take : Take
        Positions in metres.
    path : path
        Output ``.csv``.
    unit : {"m", "cm", "mm"}
        Length unit of the file.
    take_name : str, optional
        ``Take Name`` in the settings row (default: the file stem).
    """
    path = Path(path)
    scale = unit_scale(unit, source=str(path))
    pos = take.positions / scale
    n = take.n_frames
    rate = take.sample_rate
    settings = [
        ("Format Version", "1.23"),
        ("Take Name", take_name or path.stem),
        ("Take Notes", ""),
        ("Capture Frame Rate", f"{rate:.6f}"),
        ("Export Frame Rate", f"{rate:.6f}"),
        ("Capture Start Time", str(take.metadata.get("capture_start_time", ""))),
        ("Total Frames in Take", str(n)),
        ("Total Exported Frames", str(n)),
        ("Rotation Type", "Quaternion"),
        ("Length Units", _UNIT_NAMES[{1.0: "m", 0.01: "cm", 0.001: "mm"}[scale]]),
        ("Coordinate Space", "Global"),
    ]
    up = take.metadata.get("lab_up")
    if up is not None and parse_up(up, source=str(path)) != "y":
        settings.append(("Up Axis", parse_up(up, source=str(path)).upper()))
    kinds, names, ids, comps, axes = [], [], [], [], []
    blocks: list[np.ndarray] = []

    def add(kind: str, name: str, ident: str, comp: str, block: np.ndarray, block_axes: str) -> None:
        for a in block_axes:
            kinds.append(kind)
            names.append(name)
            ids.append(ident)
            comps.append(comp)
            axes.append(a)
        blocks.append(block)

    in_body = set()
    for b, (body, members) in enumerate(take.rigid_bodies.items(), start=1):
        markers = pos[:, take.index(members)]
        quat = _quaternions(markers)
        pivot = np.nanmean(markers, axis=1) if markers.shape[1] else np.full((n, 3), np.nan)
        pivot[np.isnan(markers).any(axis=(1, 2))] = np.nan
        add("Rigid Body", body, str(b), "Rotation", quat, "XYZW")
        add("Rigid Body", body, str(b), "Position", pivot, "XYZ")
        for m, name in enumerate(members, start=1):
            add("Marker", name, f"{b}:{m}", "Position", pos[:, take.index([name])[0]], "XYZ")
            in_body.add(name)
    for i, name in enumerate(take.marker_names):
        if name not in in_body:
            add("Marker", name, f"0:{i + 1}", "Position", pos[:, i], "XYZ")
    values = np.concatenate(blocks, axis=1) if blocks else np.zeros((n, 0))
    with atomic_open(path, "w") as fh:
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow([c for kv in settings for c in kv])
        writer.writerow([])
        writer.writerow(["", "Type", *kinds])
        writer.writerow(["", "Name", *names])
        writer.writerow(["", "ID", *ids])
        writer.writerow(["", "", *comps])
        writer.writerow(["Frame", "Time (Seconds)", *axes])
        for i in range(n):
            cells = ["" if np.isnan(v) else f"{v:.6f}" for v in values[i]]
            writer.writerow([str(take.first_frame + i), f"{i / rate:.6f}", *cells])
    return path
