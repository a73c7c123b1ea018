"""Read and write Qualisys Track Manager (QTM) 3-D TSV exports as a :class:`~ictus.io.take.Take`.

Header keys, optional columns, units and missing-data conventions are in ``docs/mocap-formats.md``.
"""

from __future__ import annotations

import datetime as _dt
import os
import re
from pathlib import Path

import numpy as np

from ictus.errors import FormatError
from ictus.io._table import at, check_times, check_times_match_rate, numeric_block, read_text
from ictus.io.atomic import atomic_open
from ictus.io.take import Take, unit_override, unit_scale, up_metadata

_KEY = re.compile(r"^[A-Z][A-Z0-9_]*$")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _int(value: str, key: str, source: str, line: int) -> int:
    try:
        return int(float(value))
    except ValueError:
        raise FormatError(f"{at(source, line)}: {key} is {value!r}, not a number") from None


def read_qualisys(path: str | os.PathLike, *, unit: str | None = None) -> Take:
    """Read a QTM 3-D TSV export (tab-separated; header keys, then one row per frame).

    The header gives ``FREQUENCY`` (Hz) and ``MARKER_NAMES``; ``NO_OF_FRAMES`` and ``NO_OF_MARKERS`` are
    checked when present. A ``Frame  Time  <name> X …`` column row is optional (older exports start the data
    straight after the header), as are trailing tabs. Positions are in millimetres unless ``unit`` says
    otherwise; a marker whose X, Y and Z are all exactly 0 (QTM's way to write a missing marker) or empty is
    a gap.

    Parameters
    ----------
    path : path
        The ``.tsv`` export.
    unit : str, optional
        Length unit of the values (default ``mm``, what QTM writes).

    Returns
    -------
    Take
        Positions in metres, shape (n_frames, n_markers, 3).

    Raises
    ------
    FormatError
        A missing ``FREQUENCY`` or ``MARKER_NAMES``, a truncated file, non-numeric or infinite values,
        non-increasing frames or times; the message names the file and the line.
    """
    source = str(path)
    text = read_text(path, what="Qualisys TSV export")
    lines = text.splitlines()
    header: dict[str, list[str]] = {}
    key_lines: dict[str, int] = {}
    events: list[list[str]] = []
    k = 0
    while k < len(lines):
        cells = lines[k].split("\t")
        key = cells[0].strip()
        if not lines[k].strip():
            k += 1
            continue
        if not _KEY.match(key):
            break
        if key == "EVENT":
            events.append([c.strip() for c in cells[1:]])
        else:
            header[key] = [c.strip() for c in cells[1:]]
            key_lines[key] = k + 1
        k += 1
    if not header:
        if "\t" not in lines[0] and ("," in lines[0] or ";" in lines[0]):
            raise FormatError(
                f"{at(source, 1)}: not tab-separated; a Qualisys TSV export separates with tabs"
            )
        raise FormatError(
            f"{at(source, 1)}: not a Qualisys TSV export (expected header keys such as NO_OF_FRAMES, FREQUENCY)"
        )
    if "FREQUENCY" not in header or not header["FREQUENCY"] or not header["FREQUENCY"][0]:
        raise FormatError(f"{source}: the header has no FREQUENCY line; the frame rate is unknown")
    try:
        rate = float(header["FREQUENCY"][0])
    except ValueError:
        raise FormatError(
            f"{at(source, key_lines['FREQUENCY'])}: FREQUENCY is {header['FREQUENCY'][0]!r}, not a number"
        ) from None
    if not np.isfinite(rate) or rate <= 0:
        raise FormatError(f"{at(source, key_lines['FREQUENCY'])}: FREQUENCY must be positive, got {rate:g}")
    names = [n for n in header.get("MARKER_NAMES", []) if n]
    if not names:
        raise FormatError(f"{source}: the header has no MARKER_NAMES line; markers cannot be named")
    if "NO_OF_MARKERS" in header:
        n_said = _int(header["NO_OF_MARKERS"][0], "NO_OF_MARKERS", source, key_lines["NO_OF_MARKERS"])
        if n_said != len(names):
            raise FormatError(
                f"{at(source, key_lines['MARKER_NAMES'])}: {len(names)} MARKER_NAMES but NO_OF_MARKERS is {n_said}"
            )

    # optional column row: Frame, Time, [SMPTE], "<name> X", ...
    lead: list[str] = []
    if k < len(lines):
        first = lines[k].split("\t")
        if not _is_number(first[0]):
            cols = [c.strip() for c in first]
            while cols and cols[-1] == "":
                cols.pop()
            n_lead = len(cols) - 3 * len(names)
            coord = cols[n_lead:] if n_lead >= 0 else []
            expected = [f"{n} {a}" for n in names for a in "XYZ"]
            if coord != expected:
                raise FormatError(
                    f"{at(source, k + 1)}: column names do not match MARKER_NAMES (expected "
                    f"'{' '.join(expected[:3])} …' after the frame/time columns)"
                )
            lead = [c.lower() for c in cols[:n_lead]]
            k += 1
    rows = [line.split("\t") for line in lines[k:]]
    while rows and not "".join(rows[-1]).strip():
        rows.pop()
    if not rows:
        raise FormatError(f"{source}: the header is there but no frames follow (truncated export?)")
    first_line = k + 1
    if not lead:
        n_cells = len([c for c in rows[0] if c.strip()]) if rows else 0
        extra = n_cells - 3 * len(names)
        lead = ["frame", "time"][:extra] if extra in (0, 1, 2) else []
        if extra == 1:
            lead = ["time"]
    n_columns = len(lead) + 3 * len(names)
    columns = [*lead, *(f"{n} {a}" for n in names for a in "XYZ")]
    keep = [j for j, name in enumerate(lead) if name in ("frame", "time")]
    numeric_cols = keep + list(range(len(lead), n_columns))
    short = [i for i, r in enumerate(rows) if len(r) < n_columns]
    if short:
        raise FormatError(
            f"{at(source, first_line + short[0])}: {len(rows[short[0]])} values where {n_columns} are expected "
            f"for {len(names)} markers; the file is truncated or uses another delimiter"
        )
    rows = [[r[j] for j in numeric_cols] + r[n_columns:] for r in rows]
    values = numeric_block(
        rows,
        n_columns=len(numeric_cols),
        source=source,
        first_line=first_line,
        columns=[columns[j] for j in numeric_cols],
    )
    lead_kept = [lead[j] for j in keep]
    first_frame = 1
    if "frame" in lead_kept:
        frames = values[:, lead_kept.index("frame")]
        check_times(frames, source=source, first_line=first_line, what="frame number")
        first_frame = int(frames[0])
    if "time" in lead_kept:
        check_times_match_rate(values[:, lead_kept.index("time")], rate, source=source, first_line=first_line)
    if "NO_OF_FRAMES" in header:
        n_said = _int(header["NO_OF_FRAMES"][0], "NO_OF_FRAMES", source, key_lines["NO_OF_FRAMES"])
        if n_said > len(rows):
            raise FormatError(
                f"{source}: NO_OF_FRAMES says {n_said} but only {len(rows)} frames follow; the file is truncated"
            )
    file_unit = unit_override(unit, "mm")
    xyz = values[:, len(lead_kept) :].reshape(len(rows), len(names), 3) * unit_scale(file_unit, source=source)
    xyz[(xyz == 0).all(axis=-1)] = np.nan
    meta = {
        key.lower(): " ".join(v).strip()
        for key, v in header.items()
        if key not in ("MARKER_NAMES", "TRAJECTORY_TYPES")
    }
    if "TRAJECTORY_TYPES" in header:
        meta["trajectory_types"] = [t for t in header["TRAJECTORY_TYPES"] if t]
    if events:
        meta["events"] = events
    meta.update(up_metadata("z", "Qualisys default (Z up; the 3-D TSV does not record the axes)"))
    return Take(
        marker_names=tuple(names),
        positions=xyz,
        sample_rate=rate,
        unit=file_unit,
        first_frame=first_frame,
        format="qualisys",
        source=source,
        metadata=meta,
    )


def write_qualisys(take: Take, path: str | os.PathLike, *, description: str = "--") -> Path:
    """Write ``take`` as a QTM 3-D TSV export in millimetres, atomically.

    The layout is that of QTM 2019+: eleven header lines, a ``Frame  Time  <name> X …`` column row and
    one row per frame with a trailing tab; gaps are written as ``0.000`` in all three coordinates, as QTM
    does. Rigid-body groups are not part of the 3-D TSV format and are dropped.
    """
    path = Path(path)
    names = take.marker_names
    stamp = _dt.datetime(2000, 1, 1).strftime("%Y-%m-%d, %H:%M:%S.000")
    header = [
        ("NO_OF_FRAMES", str(take.n_frames)),
        ("NO_OF_CAMERAS", "0"),
        ("NO_OF_MARKERS", str(len(names))),
        ("FREQUENCY", f"{take.sample_rate:g}"),
        ("NO_OF_ANALOG", "0"),
        ("ANALOG_FREQUENCY", "0"),
        ("DESCRIPTION", description),
        ("TIME_STAMP", str(take.metadata.get("time_stamp", stamp))),
        ("DATA_INCLUDED", "3D"),
        ("MARKER_NAMES", "\t".join(names)),
        ("TRAJECTORY_TYPES", "\t".join(["Measured"] * len(names))),
    ]
    mm = np.nan_to_num(take.positions / 1e-3, nan=0.0).reshape(take.n_frames, -1)
    with atomic_open(path, "w") as fh:
        for key, value in header:
            fh.write(f"{key}\t{value}\r\n")
        cols = "\t".join(f"{n} {a}" for n in names for a in "XYZ")
        fh.write(f"Frame\tTime\t{cols}\t\r\n")
        for i in range(take.n_frames):
            cells = "\t".join(f"{v:.3f}" for v in mm[i])
            fh.write(f"{take.first_frame + i}\t{i / take.sample_rate:.5f}\t{cells}\t\r\n")
    return path
