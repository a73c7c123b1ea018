"""Read the hand targets a robot is to follow (an ``ictus conduct`` folder or its targets.json) and bring them
to the control rate.

Re-sampling uses one C² cubic spline through the positions and another through the velocities. (A Hermite
spline through position *and* velocity, as :func:`ictus.robot.export.resample` uses, wiggles between samples
when the velocity targets are the separately fitted channels rather than the derivative of the positions:
harmless for a point mass, but at 1 kHz those wiggles become torque spikes on a real arm.)
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ictus.errors import DataError, FormatError
from ictus.music.types import Trajectory

TARGETS_NAME = "targets.json"


def targets_path(perf: str | os.PathLike) -> Path:
    """The targets.json of an ``ictus conduct`` output folder, or the file itself."""
    p = Path(perf)
    if p.is_dir():
        p = p / TARGETS_NAME
        if not p.is_file():
            raise FormatError(
                f"{perf} holds no {TARGETS_NAME}; give an `ictus conduct` output folder or its targets.json"
            )
        return p
    if not p.is_file():
        raise FormatError(
            f"{perf}: no such file or folder; give an `ictus conduct` output folder or targets.json"
        )
    return p


def load_targets(perf: str | os.PathLike) -> Trajectory:
    """The trajectory in ``perf`` (folder or file), checked: finite values, strictly increasing time."""
    from ictus.io.jsonfile import read_json
    from ictus.robot.export import read_targets_json

    path = targets_path(perf)
    # bounded (no 5,000-digit integers, no deep nesting); a NaN is let through to be named by its sample below
    raw = read_json(path, allow_nan=True)
    if isinstance(raw, dict):  # say *where* time goes backwards or a value is missing, before parsing it all
        t = np.asarray(raw.get("t", []), dtype=object)
        try:
            tf = t.astype(np.float64)
        except (TypeError, ValueError):
            raise FormatError(f"{path}: time column 't' is not numeric") from None
        bad = np.flatnonzero(~np.isfinite(tf))
        if bad.size:
            raise DataError(f"{path}: time t[{bad[0]}] is {tf[bad[0]]}; targets must be finite")
        back = np.flatnonzero(np.diff(tf) <= 0)
        if back.size:
            k = int(back[0])
            raise DataError(
                f"{path}: time does not increase at sample {k + 1} ({tf[k]:.6g} s → {tf[k + 1]:.6g} s); "
                "targets must be sampled forward in time"
            )
        for name, col in (raw.get("columns") or {}).items():
            arr = np.asarray(col, dtype=np.float64) if isinstance(col, list) else np.zeros(0)
            bad = np.flatnonzero(~np.isfinite(arr))
            if bad.size:
                raise DataError(
                    f"{path}: {name}[{bad[0]}] (t = {tf[bad[0]]:.3f} s) is not a number; targets must be finite"
                    if bad[0] < tf.size else f"{path}: {name} holds a value that is not a number"
                )  # fmt: skip
    try:
        traj = read_targets_json(path)
    except DataError as exc:
        raise DataError(f"{path}: {exc}") from None
    if traj.t.size < 3:
        raise DataError(f"{path}: {traj.t.size} target samples; need at least 3")
    return traj


def at_rate(trajectory: Trajectory, rate: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times (n,), positions (n, k) and velocities (n, k) at ``rate`` Hz over the trajectory's span."""
    from scipy.interpolate import CubicSpline

    t0, t1 = float(trajectory.t[0]), float(trajectory.t[-1])
    t = t0 + np.arange(int(np.floor((t1 - t0) * rate + 1e-9)) + 1) / rate
    pos = CubicSpline(trajectory.t, trajectory.position, axis=0)(t)
    vel = CubicSpline(trajectory.t, trajectory.velocity, axis=0)(t)
    return t, pos, vel
