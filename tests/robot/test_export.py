"""Target export: CSV columns and rates, versioned JSON round trip, refusal of foreign files."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from ictus.errors import DataError, FormatError
from ictus.music.types import Beats, Trajectory
from ictus.robot.export import read_targets_json, resample, write_targets_csv, write_targets_json


def trajectory(rate: float = 100.0) -> Trajectory:
    t = np.arange(int(4 * rate) + 1) / rate
    w = 2 * np.pi * 0.5
    pos = np.column_stack([np.sin(w * t), np.cos(w * t)])
    vel = np.column_stack([w * np.cos(w * t), -w * np.sin(w * t)])
    beats = Beats(times=[0.5, 1.0, 1.5, 2.0], beat_in_bar=np.array([1, 2, 3, 4]), meter=4, source="file")
    return Trajectory(
        t=t,
        position=pos,
        velocity=vel,
        channels=("pos_x", "pos_y", "vel_x", "vel_y"),
        beats=beats,
        rate=rate,
        metadata={"timing": "linear", "centre": np.zeros(2)},
    )


def test_csv_columns_and_1khz(tmp_path: Path) -> None:
    traj = trajectory()
    out = write_targets_csv(tmp_path / "t.csv", traj, rate=1000.0)
    with out.open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t", "pos_x", "pos_y", "vel_x", "vel_y"]
    table = np.array(rows[1:], dtype=float)
    assert table.shape == (4001, 5)
    assert np.allclose(np.diff(table[:, 0]), 1e-3)
    w = np.pi
    assert np.abs(table[:, 1] - np.sin(w * table[:, 0])).max() < 1e-6  # Hermite resampling is accurate


def test_resample_same_rate_is_identity() -> None:
    traj = trajectory()
    assert resample(traj, 100.0) is traj


def test_json_round_trip(tmp_path: Path) -> None:
    traj = trajectory()
    path = write_targets_json(tmp_path / "targets.json", traj)
    doc = json.loads(path.read_text())
    assert doc["schema"] == "ictus.targets" and doc["version"] == 1 and doc["rate"] == 100.0
    back = read_targets_json(path)
    assert np.array_equal(back.position, traj.position) and np.array_equal(back.velocity, traj.velocity)
    assert np.array_equal(back.beats.times, traj.beats.times) and back.channels == traj.channels


@pytest.mark.parametrize(
    ("content", "match"),
    [
        ("not json", "not valid JSON"),
        ('{"schema": "ictus.gesture", "version": 1}', "not an ictus targets file"),
        ('{"schema": "ictus.targets", "version": 99}', "version 99 is not supported"),
        ('{"schema": "ictus.targets", "version": 1, "channels": ["pos_x"]}', "malformed targets file"),
        # strict JSON like every file ictus reads (a 5,000-digit integer was a ValueError traceback in `robot`)
        ('{"version": ' + "9" * 5000 + "}", "has 5000 digits"),
        ('{"schema": "ictus.targets", "t": [0, NaN]}', "NaN is not a JSON number|time t\\[1\\] is nan"),
        ("[" * 100_000, "nested 100000 levels deep"),
    ],
)
def test_json_refuses_bad_files(tmp_path: Path, content: str, match: str) -> None:
    from ictus.robot.targets import load_targets

    path = tmp_path / "bad.json"
    path.write_text(content)
    for reader in (read_targets_json, load_targets):  # load_targets names a NaN's sample (a DataError)
        with pytest.raises((FormatError, DataError), match=match):
            reader(path)
