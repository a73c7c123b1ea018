"""Figures of a conducted piece: the paper's Fig. 13 (goal-point mapping) with tempo and loudness, and jerk.

Every function writes one PNG atomically and returns its path; matplotlib is imported lazily (Agg backend).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ictus.conduct.adapt import adapt, time_map
from ictus.errors import DataError
from ictus.io.atomic import atomic_path
from ictus.learn.gesture import GeneralisedGesture
from ictus.music.types import Beats, Trajectory


def _pyplot():
    from matplotlib.figure import Figure

    return Figure


def _window(beats: Beats, n_bars: int) -> tuple[int, int]:
    """Beat indices (first, last) of ``n_bars`` bars from the first downbeat (or the first beat)."""
    down = np.flatnonzero(beats.beat_in_bar == 1)
    first = int(down[0]) if down.size and down[0] + 2 < beats.n_beats else 0
    last = min(first + n_bars * beats.meter, beats.n_beats - 1)
    return first, last


def plot_goal_mapping(
    path: str | os.PathLike,
    gesture: GeneralisedGesture,
    trajectory: Trajectory,
    *,
    n_bars: int = 2,
    title: str | None = None,
) -> Path:
    """The paper's Fig. 13 plus the tempo and loudness of the whole piece.

    Top row: the generalised X and Y against gesture time with its goal points (red); middle row: the
    music X and Y against music time with the beats (red); green lines map each goal point onto its beat.
    Bottom: local tempo (BPM) and loudness gain over the piece, the plotted window shaded.

    Parameters
    ----------
    path : path-like
        Output PNG.
    gesture : GeneralisedGesture
        The learned bar.
    trajectory : Trajectory
        The adapted trajectory (its ``beats`` and ``metadata['timing']`` are used).
    n_bars : int
        Bars shown in the mapping panels.
    title : str, optional
    """
    from matplotlib.patches import ConnectionPatch

    beats = trajectory.beats
    if beats.n_beats < 2:
        raise DataError("plot_goal_mapping needs at least 2 beats")
    timing = str(trajectory.metadata.get("timing", "linear"))
    tm = time_map(gesture, beats, timing=timing)
    i0, i1 = _window(beats, n_bars)
    ta, tb = beats.times[i0], beats.times[i1]
    pad = 0.25 * (tb - ta) / max(i1 - i0, 1)
    ta, tb = max(ta - pad, float(trajectory.t[0])), min(tb + pad, float(trajectory.t[-1]))
    ga, gb = float(tm(np.array([ta]))[0]), float(tm(np.array([tb]))[0])
    tau = np.linspace(ga, gb, 800)
    gen = gesture.position(np.mod(tau, gesture.period))
    sel = (trajectory.t >= ta) & (trajectory.t <= tb)
    in_win = (beats.times >= ta) & (beats.times <= tb)
    goal_tau, beat_t = tm.gesture_times[in_win], beats.times[in_win]

    Figure = _pyplot()
    fig = Figure(figsize=(12, 9), dpi=110, layout="constrained")
    grid = fig.add_gridspec(4, 2, height_ratios=[1, 0.3, 1, 0.9])  # row 1: room for the mapping lines
    for col, (name, unit) in enumerate((("X", "x"), ("Y", "y"))):
        top = fig.add_subplot(grid[0, col])
        bottom = fig.add_subplot(grid[2, col])
        top.plot(tau, gen[:, col], color="tab:blue", lw=1.6)
        bottom.plot(trajectory.t[sel], trajectory.position[sel, col], color="tab:purple", lw=1.6)
        for ax in (top, bottom):
            ax.margins(x=0)
            ax.grid(alpha=0.3)
        top.vlines(goal_tau, *top.get_ylim(), color="red", lw=1.0)
        bottom.vlines(beat_t, *bottom.get_ylim(), color="red", lw=1.0)
        top.set_xlim(ga, gb)
        bottom.set_xlim(ta, tb)
        # gesture-time axis on top, so the space between the rows holds only the mapping lines
        top.xaxis.tick_top()
        top.xaxis.set_label_position("top")
        top.set_xlabel("gesture time [s]")
        bottom.set_xlabel("music time [s]")
        top.set_ylabel(f"Gen {name}: {unit} [m]")
        bottom.set_ylabel(f"Music {name}: {unit} [m]")
        y_top, y_bot = top.get_ylim()[0], bottom.get_ylim()[1]
        for g_k, b_k, bib in zip(goal_tau, beat_t, beats.beat_in_bar[in_win], strict=True):
            fig.add_artist(
                ConnectionPatch(
                    xyA=(g_k, y_top),
                    coordsA=top.transData,
                    xyB=(b_k, y_bot),
                    coordsB=bottom.transData,
                    color="tab:green",
                    lw=1.0,
                    alpha=0.9,
                )
            )
            top.annotate(
                str(int(bib)),
                (g_k, top.get_ylim()[1]),
                xytext=(2, -10),
                textcoords="offset points",
                color="red",
                fontsize=8,
            )

    ax = fig.add_subplot(grid[3, :])
    if beats.tempo_bpm.size:
        ax.plot(beats.tempo_times, beats.tempo_bpm, color="tab:orange", lw=1.4, marker=".", ms=3)
    ax.axvspan(ta, tb, color="0.85", alpha=0.6, lw=0, label="grey: the bars drawn above")
    ax.set_xlabel("music time [s]")
    ax.set_ylabel("tempo [BPM]", color="tab:orange")
    ax.set_xlim(float(trajectory.t[0]), float(trajectory.t[-1]))
    ax.grid(alpha=0.3)
    ax2 = ax.twinx()
    ax2.plot(trajectory.t, trajectory.gain, color="tab:gray", lw=1.0)
    ax2.set_ylabel("amplitude gain [×]", color="tab:gray")
    ax.set_title(
        f"Tempo from the beats ({beats.n_beats} beats, {beats.source}) and loudness gain of the amplitude",
        fontsize=10,
    )
    fig.suptitle(
        (title or "Goal-point mapping of the generalised gesture onto the music (paper Fig. 13)")
        + f"\nGen: generalised gesture; Music: adapted ({timing} timing); red: goal points and beats; "
        "green: the mapping"
    )
    return _save(fig, path)


def plot_timing_jerk(
    path: str | os.PathLike,
    gesture: GeneralisedGesture,
    beats: Beats,
    *,
    rate: float = 1000.0,
    summary: dict | None = None,
) -> Path:
    """Jerk magnitude of the target under linear and smooth timing, tempo changes marked, over the tempo.

    Parameters
    ----------
    path : path-like
        Output PNG.
    gesture, beats :
        What to adapt (no loudness gain, so the jerk comes from timing alone).
    rate : float
        Sampling rate (Hz) of the jerk estimate.
    summary : dict, optional
        Output of :func:`ictus.robot.pd.timing_jerk`, printed in the legend.
    """
    from ictus.robot.pd import jerk, tempo_change_beats

    Figure = _pyplot()
    fig = Figure(figsize=(11, 6.5), dpi=110, layout="constrained")
    ax, axt = fig.subplots(2, 1, sharex=True, height_ratios=[2, 1])
    colours = {"linear": "tab:red", "smooth": "tab:blue"}
    for timing in ("linear", "smooth"):
        traj = adapt(gesture, beats, rate=rate, timing=timing)
        mag = np.linalg.norm(jerk(traj.t, traj.position), axis=1)
        label = f"{timing} timing"
        if summary and summary.get(timing, {}).get("target_median") is not None:
            label += f" (median peak at tempo changes {summary[timing]['target_median']:.3g} m/s³)"
        ax.semilogy(traj.t[6:-6], np.maximum(mag[6:-6], 1e-3), color=colours[timing], lw=0.8, label=label)
    changes = beats.times[tempo_change_beats(beats.times)]
    for a in (ax, axt):
        a.vlines(changes, 0, 1, transform=a.get_xaxis_transform(), color="0.6", lw=0.8, ls="--")
        a.grid(alpha=0.3)
    ax.set_ylabel("target jerk |d³x/dt³| [m/s³]")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(
        f"Jerk of the adapted gesture at {rate:g} Hz; dashed lines: beats where the tempo changes",
        fontsize=10,
    )
    if beats.tempo_bpm.size:
        axt.step(beats.tempo_times, beats.tempo_bpm, where="mid", color="tab:orange")
    axt.set_ylabel("tempo [BPM]")
    axt.set_xlabel("music time [s]")
    fig.suptitle("Linear (paper) versus smooth (monotone C¹) time mapping")
    return _save(fig, path)


def _save(fig, path: str | os.PathLike) -> Path:
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, format="png")
    return Path(path)
