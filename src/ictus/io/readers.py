"""Read a recording from any supported file, choosing the reader by content and extension.

Only ictus's own NPZ is supported so far; the motion-capture readers (Motive CSV, Qualisys TSV, C3D, plain CSV)
plug in here.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from ictus.data import Recording
from ictus.errors import FormatError
from ictus.io.npz import load_recording


def read_recording(
    path: str | os.PathLike,
    *,
    hand: str | Sequence[str] | None = None,
    chest: str | Sequence[str] | None = None,
    beats: str | os.PathLike | None = None,
    bpm: float | None = None,
    first_beat: float | None = None,
    meter: int = 4,
) -> Recording:
    """Read ``path`` into a :class:`Recording`.

    Parameters
    ----------
    path : path
        The take: ``.npz`` (ictus), and later Motive ``.csv``, Qualisys ``.tsv``, ``.c3d``.
    hand, chest : str or list of str, optional
        Rigid-body or marker names of the hand and the chest (auto-detected when unambiguous).
    beats : path, optional
        Beat-time file overriding the file's own beats.
    bpm, first_beat : float, optional
        A metronome tempo (and first beat time, s) instead of a beat file.
    meter : int
        Beats per bar.
    """
    path = Path(path)
    if not path.is_file():
        raise FormatError(f"{path}: no such file")
    if path.suffix.lower() == ".npz":
        return load_recording(path)
    raise FormatError(f"{path}: unsupported recording format {path.suffix!r}; expected .npz")
