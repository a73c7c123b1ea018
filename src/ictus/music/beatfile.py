"""Beat files as :class:`~ictus.music.types.Beats`: read with :func:`ictus.io.beatfile.read_beat_file` and
numbered in the bar, written as ``time<TAB>beat_in_bar`` lines."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ictus.io.beatfile import read_beat_file, write_beat_file
from ictus.music.types import Beats


def read_beats(path: str | os.PathLike, *, meter: int = 4) -> Beats:
    """Read a beat file into :class:`Beats` (``source='file'``, confidence 1).

    Parameters
    ----------
    path : str or path-like
        Text file with one beat per line: ``time`` in seconds, optionally followed by ``beat_in_bar``
        (1 = downbeat); see :func:`ictus.io.beatfile.read_beat_file`.
    meter : int
        Beats per bar. Used to number the beats when the file has no ``beat_in_bar`` column (the first beat
        is taken as a downbeat); when the file has one, the meter becomes the largest ``beat_in_bar`` found if
        that exceeds ``meter``.

    Returns
    -------
    Beats
        ``metadata`` holds ``path`` and ``has_beat_in_bar``.

    Raises
    ------
    FileNotFoundError, FormatError
        As :func:`ictus.io.beatfile.read_beat_file`.

    Examples
    --------
    >>> from ictus.io.shared import shared_data_path
    >>> beats = read_beats(shared_data_path("beats_madmom_sample", "sample.beats"))
    >>> beats.times.tolist(), beats.beat_in_bar.tolist()
    ([0.0913, 0.7997, 1.4806, 2.1478], [1, 2, 3, 4])
    """
    table = read_beat_file(path)
    if table.beat_in_bar is not None:
        bib = table.beat_in_bar
        meter = max(int(meter), int(bib.max()))
    else:
        bib = np.arange(table.times.size, dtype=np.int64) % int(meter) + 1
    return Beats(
        times=table.times,
        beat_in_bar=bib,
        meter=meter,
        confidence=1.0,
        source="file",
        metadata={"path": str(table.path), "has_beat_in_bar": table.beat_in_bar is not None},
    )


def write_beats(path: str | os.PathLike, beats: Beats, *, header: str | None = None) -> Path:
    """Write ``beats`` atomically as ``time<TAB>beat_in_bar`` lines (:func:`ictus.io.beatfile.write_beat_file`)."""
    return write_beat_file(path, beats.times, beats.beat_in_bar, header=header)
