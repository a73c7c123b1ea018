"""Fig. 13 (goal-point mapping with tempo and loudness) and the timing-jerk figure are written as PNGs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import splrep

from ictus.conduct.adapt import adapt
from ictus.errors import DataError
from ictus.learn.gesture import GeneralisedGesture
from ictus.music.types import Beats, Trajectory
from ictus.render.conduct_figures import plot_goal_mapping, plot_timing_jerk


def gesture() -> GeneralisedGesture:
    t = np.linspace(0.0, 2.0, 41)
    w = np.pi
    chans = (np.sin(w * t), np.cos(2 * w * t), w * np.cos(w * t), -2 * w * np.sin(2 * w * t))
    reps = [splrep(t, ch, per=True, k=3, s=0) for ch in chans]
    n_coef = reps[0][0].size - 4
    return GeneralisedGesture(
        knots=reps[0][0], coefs=np.column_stack([c[:n_coef] for _, c, _ in reps]), period=2.0
    )


def beats() -> Beats:
    times = 0.3 + np.r_[0.0, np.cumsum(np.r_[np.full(6, 0.6), np.full(6, 0.45)])]
    return Beats(times=times, beat_in_bar=(np.arange(times.size) + 2) % 4 + 1, meter=4, source="file")


def test_goal_mapping_png(tmp_path: Path) -> None:
    g = gesture()
    traj = adapt(g, beats(), timing="smooth", gain=lambda t: 0.8 + 0.1 * np.sin(t), t_end=7.0)
    out = plot_goal_mapping(tmp_path / "fig13.png", g, traj)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 20_000


def test_timing_jerk_png(tmp_path: Path) -> None:
    from ictus.robot.pd import timing_jerk

    g, b = gesture(), beats()
    summary = timing_jerk(g, b, rate=500.0)
    assert summary["linear"]["n_changes"] == 1
    assert summary["smooth"]["target_peak"] < summary["linear"]["target_peak"] / 10
    out = plot_timing_jerk(tmp_path / "jerk.png", g, b, rate=500.0, summary=summary)
    assert out.stat().st_size > 20_000


def test_goal_mapping_needs_two_beats(tmp_path: Path) -> None:
    one = Beats(times=[1.0], beat_in_bar=np.array([1]), meter=4)
    traj = Trajectory(t=[0.0, 1.0], position=np.zeros((2, 2)), velocity=np.zeros((2, 2)),
                      channels=("pos_x", "pos_y", "vel_x", "vel_y"), beats=one, rate=1.0)  # fmt: skip
    with pytest.raises(DataError, match="at least 2 beats"):
        plot_goal_mapping(tmp_path / "f.png", gesture(), traj)
    assert not (tmp_path / "f.png").exists()
