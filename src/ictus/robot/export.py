"""Robot targets on disk: a CSV table ``t, pos_x, pos_y, vel_x, vel_y`` [+ z] and a versioned JSON document.

Any output rate is possible: :func:`resample` re-samples a trajectory with cubic Hermite interpolation of its own
position and velocity (exact for the adapted gesture up to O(dt⁴)); better still, adapt at the rate you need.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from ictus._validate import positive_float
from ictus.errors import FormatError
from ictus.io.atomic import atomic_open
from ictus.io.csv_export import trajectory_to_csv
from ictus.music.types import Beats, Trajectory

SCHEMA = "ictus.targets"
SCHEMA_VERSION = 1


def resample(trajectory: Trajectory, rate: float) -> Trajectory:
    """The trajectory at another sampling rate (Hz) over the same time span, by cubic Hermite interpolation."""
    from scipy.interpolate import CubicHermiteSpline

    rate = positive_float(rate, "rate")
    if rate == trajectory.rate:
        return trajectory
    t0, t1 = trajectory.t[0], trajectory.t[-1]
    t = t0 + np.arange(int(np.floor((t1 - t0) * rate + 1e-9)) + 1) / rate
    pos_s = CubicHermiteSpline(trajectory.t, trajectory.position, trajectory.velocity)
    return Trajectory(
        t=t,
        position=pos_s(t),
        velocity=pos_s(t, 1) if trajectory.t.size > 1 else trajectory.velocity,
        channels=trajectory.channels,
        beats=trajectory.beats,
        rate=rate,
        gain=np.interp(t, trajectory.t, trajectory.gain),
        metadata={**trajectory.metadata, "resampled_from": trajectory.rate},
    )


def write_targets_csv(path: str | os.PathLike, trajectory: Trajectory, *, rate: float | None = None) -> Path:
    """Write ``t, <channels>`` (s, m, m/s) at ``rate`` Hz (default: the trajectory's own), atomically."""
    traj = trajectory if rate is None else resample(trajectory, rate)
    return trajectory_to_csv(path, traj.t, traj.values, traj.channels)


def targets_to_dict(trajectory: Trajectory) -> dict[str, Any]:
    """JSON-ready document: schema/version, rate, channel columns, beats and gain."""
    beats = trajectory.beats
    columns = {name: trajectory.values[:, j].tolist() for j, name in enumerate(trajectory.channels)}
    return {
        "schema": SCHEMA,
        "version": SCHEMA_VERSION,
        "units": {"t": "s", "pos": "m", "vel": "m/s"},
        "rate": trajectory.rate,
        "n_samples": int(trajectory.t.size),
        "channels": list(trajectory.channels),
        "t": trajectory.t.tolist(),
        "columns": columns,
        "gain": trajectory.gain.tolist(),
        "beats": {
            "times": beats.times.tolist(),
            "beat_in_bar": beats.beat_in_bar.tolist(),
            "meter": beats.meter,
            "source": beats.source,
        },
        "metadata": _jsonable(trajectory.metadata),
    }


def write_targets_json(path: str | os.PathLike, trajectory: Trajectory, *, rate: float | None = None) -> Path:
    """Write :func:`targets_to_dict` of the trajectory (resampled to ``rate`` Hz if given) atomically."""
    traj = trajectory if rate is None else resample(trajectory, rate)
    with atomic_open(path, "w") as fh:
        json.dump(targets_to_dict(traj), fh, separators=(",", ":"), allow_nan=False)
        fh.write("\n")
    return Path(path)


def read_targets_json(path: str | os.PathLike) -> Trajectory:
    """Read a file written by :func:`write_targets_json` back into a :class:`Trajectory`."""
    from ictus.io.jsonfile import read_json

    path = Path(path)
    doc = read_json(path)  # strict and bounded, like every JSON ictus reads
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA:
        raise FormatError(f"{path}: not an ictus targets file")
    if not isinstance(doc.get("version"), int) or doc["version"] > SCHEMA_VERSION:
        raise FormatError(
            f"{path}: targets schema version {doc.get('version')!r} is not supported; upgrade ictus"
        )
    try:
        channels = tuple(doc["channels"])
        values = np.column_stack([doc["columns"][c] for c in channels])
        k = len(channels) // 2
        b = doc["beats"]
        beats = Beats(
            times=b["times"],
            beat_in_bar=np.asarray(b["beat_in_bar"], dtype=np.int64),
            meter=b["meter"],
            source=b.get("source", "file"),
        )
        return Trajectory(
            t=doc["t"],
            position=values[:, :k],
            velocity=values[:, k:],
            channels=channels,
            beats=beats,
            rate=doc["rate"],
            gain=doc["gain"],
            metadata=doc.get("metadata", {}),
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise FormatError(f"{path}: malformed targets file ({exc})") from None


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value
