"""Shared parsing steps of ictus's text motion-capture readers (Motive CSV, Qualisys TSV, plain CSV).

Each check raises :class:`~ictus.errors.FormatError` naming the file, the line and the problem.
"""

from __future__ import annotations

import os

import numpy as np

from ictus.errors import FormatError
from ictus.io.inputs import require_file

_MISSING = {"", "nan", "-nan", "null", "none", "na", "n/a"}


def at(source: str | os.PathLike, line: int | None = None) -> str:
    """``"file, line N"`` (or just ``"file"``) for the start of an error message."""
    return f"{source}, line {line}" if line is not None else f"{source}"


def read_text(path: str | os.PathLike, *, what: str) -> str:
    """The whole text of ``path`` (UTF-8, BOM allowed), refusing missing, empty and binary files."""
    path = require_file(path)
    raw = path.read_bytes()
    if not raw.strip():
        raise FormatError(f"{path}: the file is empty; expected a {what}")
    if b"\x00" in raw[:65536]:
        raise FormatError(f"{path}: binary content (NUL bytes); expected a text {what}")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        # Windows exports (Motive, QTM) are sometimes written in the ANSI code page
        text = raw.decode("latin-1")
    if not text.strip():
        raise FormatError(f"{path}: the file is empty; expected a {what}")
    text = text.replace("\r\n", "\n")
    if "\r" in text:
        if "\n" not in text:  # classic Mac line endings throughout
            return text.replace("\r", "\n")
        line = text.count("\n", 0, text.index("\r")) + 1
        raise FormatError(
            f"{path}, line {line}: a bare carriage return (CR) inside the line; the file is damaged or was "
            "edited with mixed line endings — save it with ordinary line endings"
        )
    return text


def csv_rows(text: str | list[str], *, source: str | os.PathLike, delimiter: str = ",") -> list[list[str]]:
    """``csv.reader`` over ``text`` (or a list of lines), with its errors (a huge field …) as a FormatError."""
    import csv
    import io

    lines = text if isinstance(text, list) else io.StringIO(text)
    try:
        return list(csv.reader(lines, delimiter=delimiter))
    except csv.Error as exc:
        raise FormatError(f"{source}: not a readable CSV table ({exc})") from None


def numeric_block(
    rows: list[list[str]],
    *,
    n_columns: int,
    source: str | os.PathLike,
    first_line: int,
    columns: list[str] | None = None,
) -> np.ndarray:
    """Convert split text rows to a float array (n_rows, n_columns); empty / ``nan`` cells become NaN.

    Rows may carry extra empty cells at the end (trailing tabs or commas). Rows are numbered from
    ``first_line`` (1-based line of ``rows[0]`` in the file) in messages.

    Raises
    ------
    FormatError
        A row with too few or too many values (a truncated or wrongly delimited file), a cell that is not a
        number, or an infinite value.
    """
    fixed: list[list[str]] = []
    for k, row in enumerate(rows):
        cells = [c.strip() for c in row]
        while len(cells) > n_columns and cells[-1] == "":
            cells.pop()
        if len(cells) != n_columns:
            raise FormatError(
                f"{at(source, first_line + k)}: {len(cells)} values where the header has {n_columns} columns; "
                "the file is truncated or uses another delimiter"
            )
        fixed.append(cells)
    if not fixed:
        return np.zeros((0, n_columns))
    text = np.array(fixed, dtype=object)
    lowered = np.char.lower(text.astype(str))
    missing = np.isin(lowered, list(_MISSING))
    text = np.where(missing, "nan", text).astype(str)
    try:
        values = text.astype(np.float64)
    except ValueError:
        for k, row in enumerate(text):
            for j, cell in enumerate(row):
                try:
                    float(cell)
                except ValueError:
                    name = columns[j] if columns is not None and j < len(columns) else f"column {j + 1}"
                    raise FormatError(
                        f"{at(source, first_line + k)}: {name} holds {str(cell)!r}, which is not a number"
                    ) from None
        raise FormatError(
            f"{at(source, first_line)}: the data block holds values that are not numbers"
        ) from None
    bad = np.isinf(values)
    if bad.any():
        k, j = np.argwhere(bad)[0]
        name = columns[j] if columns is not None and j < len(columns) else f"column {j + 1}"
        raise FormatError(f"{at(source, first_line + int(k))}: {name} is infinite; remove or blank that cell")
    return values


def check_times(
    times: np.ndarray,
    *,
    source: str | os.PathLike,
    first_line: int,
    what: str = "time",
) -> None:
    """Require finite, strictly increasing time stamps (or frame numbers); name the first bad line."""
    times = np.asarray(times, dtype=np.float64)
    nan = np.isnan(times)
    if nan.any():
        k = int(np.argmax(nan))
        raise FormatError(f"{at(source, first_line + k)}: the {what} is missing")
    if times.size > 1:
        steps = np.diff(times)
        if (steps <= 0).any():
            k = int(np.argmax(steps <= 0)) + 1
            kind = "repeats" if steps[k - 1] == 0 else "goes backwards from"
            raise FormatError(
                f"{at(source, first_line + k)}: the {what} {times[k]:g} {kind} the previous row's "
                f"{times[k - 1]:g}; {what}s must increase"
            )


def rate_from_times(times: np.ndarray, *, source: str | os.PathLike, first_line: int) -> float:
    """Frame rate (Hz) from evenly spaced, increasing time stamps (s); refuses uneven sampling."""
    check_times(times, source=source, first_line=first_line)
    if times.size < 2:
        raise FormatError(f"{source}: one frame only; cannot infer a frame rate, state it in the header")
    steps = np.diff(times)
    step = float(np.median(steps))
    uneven = np.abs(steps - step) > 0.25 * step
    if uneven.any():
        k = int(np.argmax(uneven)) + 1
        raise FormatError(
            f"{at(source, first_line + k)}: time step {steps[k - 1]:g} s differs from the usual {step:g} s; "
            "frames must be evenly spaced (missing frames should be rows with empty values)"
        )
    return 1.0 / step


def check_times_match_rate(
    times: np.ndarray, rate: float, *, source: str | os.PathLike, first_line: int
) -> None:
    """Require time stamps (s) to follow ``rate`` (Hz) within a quarter of a frame."""
    check_times(times, source=source, first_line=first_line)
    expected = times[0] + np.arange(times.size) / rate
    off = np.abs(times - expected) > 0.25 / rate + 1e-6
    if off.any():
        k = int(np.argmax(off))
        raise FormatError(
            f"{at(source, first_line + k)}: time {times[k]:g} s does not match the frame rate {rate:g} Hz "
            f"(expected {expected[k]:g} s); frames are missing or the rate is wrong"
        )
