"""Plain CSV exports of recordings, gestures and one-bar trajectories (documented in ``docs/formats.md``)."""

from __future__ import annotations

import csv
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ictus.data import Gestures, Recording
from ictus.errors import DataError
from ictus.io.atomic import atomic_open


def write_table(
    path: str | os.PathLike, header: Sequence[str], columns: np.ndarray, *, fmt: str = "%.9g"
) -> Path:
    """Write a 2-D float table with a header row to ``path`` atomically; NaN is written as an empty cell."""
    table = np.asarray(columns, dtype=np.float64)
    if table.ndim != 2 or table.shape[1] != len(header):
        raise DataError(f"table of shape {table.shape} does not match {len(header)} header columns")
    with atomic_open(path, "w") as fh:
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow(header)
        for row in table:
            writer.writerow(["" if np.isnan(v) else fmt % v for v in row])
    return Path(path)


def recording_to_csv(recording: Recording, path: str | os.PathLike) -> Path:
    """One row per frame: ``frame, time, hand0_x … chestK_z`` (metres); beat times are not in this file."""
    header = ["frame", "time"]
    blocks = [np.arange(recording.n_frames)[:, None], recording.times[:, None]]
    for name, markers in (("hand", recording.hand), ("chest", recording.chest)):
        for j in range(markers.shape[1]):
            header += [f"{name}{j}_{axis}" for axis in "xyz"]
            blocks.append(markers[:, j, :])
    return write_table(path, header, np.hstack(blocks))


def gestures_to_csv(gestures: Gestures, path: str | os.PathLike) -> Path:
    """Long format, one row per sample of every cycle: ``cycle, bar, sample, t, <channels>``."""
    n_c, n_s, n_d = gestures.shape
    cycle = np.repeat(np.arange(n_c), n_s)
    bar = np.repeat(gestures.bars, n_s)
    sample = np.tile(np.arange(n_s), n_c)
    t = np.tile(gestures.t, n_c)
    table = np.column_stack([cycle, bar, sample, t, gestures.data.reshape(n_c * n_s, n_d)])
    return write_table(path, ["cycle", "bar", "sample", "t", *gestures.channels], table)


def trajectory_to_csv(
    path: str | os.PathLike, t: np.ndarray, values: np.ndarray, channels: Sequence[str]
) -> Path:
    """Columns ``t, <channels>``: a sampled trajectory (seconds, metres, m/s)."""
    values = np.asarray(values, dtype=np.float64)
    return write_table(path, ["t", *channels], np.column_stack([np.asarray(t, dtype=np.float64), values]))
