"""Read and write beat files: one time per line, or ``time beat_in_bar`` as in ``.beats`` files.

``#`` starts a comment (whole line or trailing); blank lines are skipped; columns may be separated by tabs,
spaces or commas. Writing is atomic and uses ``time<TAB>beat_in_bar`` lines. The music side wraps these
tables into :class:`ictus.music.types.Beats` (:mod:`ictus.music.beatfile`).
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ictus.errors import FormatError
from ictus.io.inputs import require_file

_SPLIT = re.compile(r"[\s,;]+")


@dataclass(frozen=True, eq=False)
class BeatTable:
    """The contents of a beat file.

    Parameters
    ----------
    times : array, shape (n_beats,)
        Beat times in seconds, non-negative and strictly increasing.
    beat_in_bar : array of int, shape (n_beats,), or None
        The file's second column (1 = downbeat), ``None`` when it has only times.
    path : Path
        The file.
    """

    times: np.ndarray
    beat_in_bar: np.ndarray | None
    path: Path


def read_beat_file(path: str | os.PathLike) -> BeatTable:
    """Parse a beat file: one beat per line, ``time`` in seconds optionally followed by ``beat_in_bar``.

    Extra columns are ignored; ``#`` comments and blank lines are allowed.

    Raises
    ------
    FormatError
        If the file does not exist or is not a regular file, a line is not numeric, times are not strictly increasing, some lines have a ``beat_in_bar`` and
        others not, a ``beat_in_bar`` is not a positive integer, or the file holds no beat.

    Examples
    --------
    >>> from ictus.io.shared import shared_data_path
    >>> table = read_beat_file(shared_data_path("beats_madmom_sample", "sample.beats"))
    >>> table.times.tolist(), table.beat_in_bar.tolist()
    ([0.0913, 0.7997, 1.4806, 2.1478], [1, 2, 3, 4])
    """
    path = require_file(path, "beat file")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise FormatError(f"{path} is not a text beat file (not UTF-8); give one time per line") from None
    times: list[float] = []
    labels: list[float | None] = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        fields = [f for f in _SPLIT.split(line) if f]
        try:
            values = [float(f) for f in fields[:2]]
        except ValueError:
            raise FormatError(
                f"{path} line {lineno}: {raw.strip()!r} is not 'time [beat_in_bar]'; "
                "write one time in seconds per line"
            ) from None
        if not np.isfinite(values).all():
            raise FormatError(f"{path} line {lineno}: {raw.strip()!r} is not finite")
        times.append(values[0])
        labels.append(values[1] if len(values) > 1 else None)
    if not times:
        raise FormatError(f"{path} holds no beat times; write one time in seconds per line")
    t = np.asarray(times)
    if (t < 0).any():
        i = int(np.argmax(t < 0))
        raise FormatError(
            f"{path}: beat {i + 1} has negative time {t[i]:g} s; times are seconds from the start"
        )
    steps = np.diff(t)
    if (steps <= 0).any():
        i = int(np.argmax(steps <= 0))
        raise FormatError(
            f"{path}: beat times must increase; beat {i + 2} ({t[i + 1]:g} s) does not follow beat {i + 1} "
            f"({t[i]:g} s)"
        )
    has = [lab is not None for lab in labels]
    if any(has) and not all(has):
        i = has.index(not has[0])
        raise FormatError(
            f"{path}: some lines have a beat_in_bar column and others not (beat {i + 1}); use one layout"
        )
    bib = None
    if all(has):
        lab = np.asarray(labels, dtype=float)
        if (lab != np.round(lab)).any() or (lab < 1).any():
            i = int(np.argmax((lab != np.round(lab)) | (lab < 1)))
            raise FormatError(
                f"{path}: beat_in_bar of beat {i + 1} is {lab[i]:g}; it must be an integer >= 1 (1 = downbeat)"
            )
        bib = lab.astype(np.int64)
    return BeatTable(times=t, beat_in_bar=bib, path=path)


def write_beat_file(
    path: str | os.PathLike, times: np.ndarray, beat_in_bar: np.ndarray, *, header: str | None = None
) -> Path:
    """Write ``time<TAB>beat_in_bar`` lines atomically (times in seconds, 6 decimals).

    Parameters
    ----------
    path : str or path-like
        Output file; its folder is created if needed.
    times : array, shape (n_beats,)
        Beat times in seconds.
    beat_in_bar : array of int, shape (n_beats,)
        Position of each beat in its bar (1 = downbeat).
    header : str, optional
        Written first as ``#`` comment lines.

    Returns
    -------
    Path
        The written file; :func:`read_beat_file` reads it back to the same times (to 1 µs) and labels.
    """
    from ictus.io.atomic import atomic_open

    path = Path(path)
    with atomic_open(path, "w") as fh:
        if header:
            for line in header.splitlines():
                fh.write(f"# {line}\n")
        for time, label in zip(times, beat_in_bar, strict=True):
            fh.write(f"{time:.6f}\t{int(label)}\n")
    return path
