"""Read and write ictus's plain CSV take: ``time,<marker>_x,<marker>_y,<marker>_z,…`` with ``# key: value`` lines.

The simplest way to bring any other system's data into ictus; the layout is defined in ``docs/mocap-formats.md``::

    # rate: 100
    # unit: m
    # rigid_body: Hand = Hand1 Hand2 Hand3
    time,Hand1_x,Hand1_y,Hand1_z,...
    0.00,0.1021,1.2034,0.3012,...
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np

from ictus.errors import FormatError
from ictus.io._table import (
    at,
    check_times,
    check_times_match_rate,
    csv_rows,
    numeric_block,
    rate_from_times,
    read_text,
)
from ictus.io.atomic import atomic_open
from ictus.io.take import Take, canonical_unit, parse_up, unit_override, unit_scale, up_metadata

_AXIS = re.compile(r"^(?P<name>.+?)[_ .](?P<axis>[xyzXYZ])$")
_DIRECTIVE = re.compile(r"^#\s*(?P<key>[A-Za-z_ ]+?)\s*[:=]\s*(?P<value>.*)$")


def read_plain_csv(path: str | os.PathLike, *, unit: str | None = None) -> Take:
    """Read a plain CSV take.

    Parameters
    ----------
    path : path
        The file. ``#`` lines before the column row are comments or directives: ``# rate: 100`` (Hz),
        ``# unit: mm`` (default m), ``# first_frame: 1``, ``# rigid_body: Name = m1 m2 m3`` (repeatable),
        ``# up: z`` (the lab's vertical axis, optional: ``x``, ``y``, ``z``, ``-x`` …).
        The column row holds optional ``frame`` and ``time`` (s) columns, then ``<marker>_x, _y, _z``
        triples. Comma-separated; semicolons or tabs are accepted when the column row has no comma.
    unit : str, optional
        Override the ``# unit`` directive.

    Returns
    -------
    Take
        Positions in metres; empty or ``nan`` cells are gaps.

    Raises
    ------
    FormatError
        No column row, columns that are not x/y/z triples, neither a rate nor a time column, rows of the wrong
        length, non-numeric or infinite values, non-increasing or uneven times; the message names the line.
    """
    source = str(path)
    text = read_text(path, what="plain CSV take")
    lines = text.splitlines()
    directives: dict[str, str] = {}
    bodies: dict[str, tuple[str, ...]] = {}
    k = 0
    while k < len(lines) and (not lines[k].strip() or lines[k].lstrip().startswith("#")):
        match = _DIRECTIVE.match(lines[k].strip())
        if match:
            key = match["key"].strip().lower().replace(" ", "_")
            value = match["value"].strip()
            if key == "rigid_body":
                if "=" not in value:
                    raise FormatError(
                        f"{at(source, k + 1)}: write rigid bodies as '# rigid_body: Name = m1 m2 m3'"
                    )
                body, members = value.split("=", 1)
                bodies[body.strip()] = tuple(
                    m.strip()
                    for m in (members.split(",") if "," in members else members.split())
                    if m.strip()
                )
            else:
                directives[key] = value
        k += 1
    if k >= len(lines):
        raise FormatError(
            f"{source}: no column row (time,<marker>_x,<marker>_y,<marker>_z,…) after the comments"
        )
    header_line = k + 1
    head = lines[k]
    delimiter = ","
    if "," not in head:
        delimiter = ";" if ";" in head else "\t" if "\t" in head else ","
    columns = [c.strip() for c in csv_rows([head], source=source, delimiter=delimiter)[0]]
    while columns and columns[-1] == "":
        columns.pop()
    lead = []
    for c in columns:
        if c.lower() in ("frame", "time") and not lead[-1:] == [c.lower()]:
            lead.append(c.lower())
        else:
            break
    coords = columns[len(lead) :]
    names: list[str] = []
    for j in range(0, len(coords), 3):
        triple = coords[j : j + 3]
        parsed = [_AXIS.match(c) for c in triple]
        if (
            len(triple) != 3
            or not all(parsed)
            or [p["axis"].lower() for p in parsed] != ["x", "y", "z"]
            or len({p["name"] for p in parsed}) != 1
        ):
            raise FormatError(
                f"{at(source, header_line)}: columns {', '.join(triple) or '(none)'} are not a <marker>_x, "
                "<marker>_y, <marker>_z triple"
            )
        names.append(parsed[0]["name"])
    if not names:
        hint = " (is it another delimiter?)" if len(columns) == 1 else ""
        raise FormatError(f"{at(source, header_line)}: no <marker>_x,_y,_z columns{hint}")
    rows = csv_rows("\n".join(lines[k + 1 :]), source=source, delimiter=delimiter)
    while rows and not "".join(rows[-1]).strip():
        rows.pop()
    if not rows:
        raise FormatError(f"{source}: the column row is there but no frames follow (truncated file?)")
    first_line = header_line + 1
    values = numeric_block(
        rows, n_columns=len(columns), source=source, first_line=first_line, columns=columns
    )
    rate = None
    if "rate" in directives:
        try:
            rate = float(directives["rate"])
        except ValueError:
            raise FormatError(f"{source}: '# rate: {directives['rate']}' is not a number") from None
        if not np.isfinite(rate) or rate <= 0:
            raise FormatError(f"{source}: '# rate: {directives['rate']}' must be a positive number of Hz")
    if "time" in lead:
        times = values[:, lead.index("time")]
        if rate is None:
            rate = rate_from_times(times, source=source, first_line=first_line)
        else:
            check_times_match_rate(times, rate, source=source, first_line=first_line)
    if rate is None:
        raise FormatError(f"{source}: no '# rate: HZ' line and no time column; the frame rate is unknown")
    first_frame = 0
    if "first_frame" in directives:
        try:
            first_frame = int(directives["first_frame"])
        except ValueError:
            raise FormatError(
                f"{source}: '# first_frame: {directives['first_frame']}' is not an integer"
            ) from None
    if "frame" in lead:
        frames = values[:, lead.index("frame")]
        check_times(frames, source=source, first_line=first_line, what="frame number")
        first_frame = int(frames[0])
    file_unit = unit_override(unit, directives.get("unit", "m"))
    xyz = values[:, len(lead) :].reshape(len(rows), len(names), 3) * unit_scale(file_unit, source=source)
    meta = {k: v for k, v in directives.items() if k not in ("rate", "unit", "first_frame", "up")}
    if directives.get("up", "").strip():
        meta.update(up_metadata(parse_up(directives["up"], source=source), "plain CSV '# up' line"))
    return Take(
        marker_names=tuple(names),
        positions=xyz,
        sample_rate=rate,
        rigid_bodies=bodies,
        unit=file_unit,
        first_frame=first_frame,
        format="plain_csv",
        source=source,
        metadata=meta,
    )


def write_plain_csv(take: Take, path: str | os.PathLike, *, unit: str = "m") -> Path:
    """Write ``take`` as a plain CSV take (directives, ``time`` column, x/y/z triples), atomically.

    Gaps are empty cells. Marker names must not contain commas.
    Rigid-body members are listed comma-separated, so names may contain spaces.
    """
    path = Path(path)
    scale = unit_scale(unit, source=str(path))
    bad = [n for n in take.marker_names if "," in n or "\n" in n]
    if bad:
        raise FormatError(f"{path}: marker names with commas or newlines cannot be written: {bad[0]!r}")
    values = (take.positions / scale).reshape(take.n_frames, -1)
    with atomic_open(path, "w") as fh:
        fh.write("# ictus plain CSV take\n")
        fh.write(f"# rate: {take.sample_rate:.10g}\n")
        fh.write(f"# unit: {canonical_unit(unit)}\n")
        fh.write(f"# first_frame: {take.first_frame}\n")
        if take.metadata.get("lab_up") is not None:
            fh.write(f"# up: {parse_up(take.metadata['lab_up'], source=str(path))}\n")
        for body, members in take.rigid_bodies.items():
            fh.write(f"# rigid_body: {body} = {', '.join(members)}\n")
        fh.write(",".join(["time", *(f"{n}_{a}" for n in take.marker_names for a in "xyz")]) + "\n")
        for i in range(take.n_frames):
            cells = ["" if np.isnan(v) else f"{v:.7g}" for v in values[i]]
            fh.write(",".join([f"{i / take.sample_rate:.6f}", *cells]) + "\n")
    return path
