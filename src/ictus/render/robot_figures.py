"""Figure of a simulated robot's joint speeds against its velocity limits, with the beats marked."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ictus.io.atomic import atomic_path


def plot_joint_speeds(
    path: str | os.PathLike,
    t: np.ndarray,
    qd: np.ndarray,
    velocity_limits: np.ndarray,
    *,
    beat_times: np.ndarray | None = None,
    margin: float = 0.9,
    planned_qd: np.ndarray | None = None,
    title: str = "joint speeds vs limits",
) -> Path:
    """Two panels: |q̇ⱼ(t)| / limitⱼ over time (limit and planning margin drawn), and each joint's peak.

    Parameters
    ----------
    t : array, shape (n,)
        Tick times (s).
    qd : array, shape (n, n_joints)
        Measured joint velocities (rad/s).
    velocity_limits : array, shape (n_joints,)
        rad/s.
    beat_times : array, optional
        Beats (s), drawn as light ticks.
    planned_qd : array, shape (n, n_joints), optional
        The planned velocities, for the peaks' comparison.
    """
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    vmax = np.asarray(velocity_limits, dtype=np.float64)
    ratio = np.abs(qd) / vmax
    nj = ratio.shape[1]
    step = max(1, t.size // 6000)  # enough points for the eye
    fig = Figure(figsize=(10, 5.2), dpi=100, layout="constrained")
    ax, bar = fig.subplots(1, 2, width_ratios=(3.2, 1))
    colours = matplotlib.colormaps["tab10"]
    for j in range(nj):
        ax.plot(t[::step], 100 * ratio[::step, j], lw=0.8, color=colours(j), label=f"joint {j + 1}")
    ax.axhline(100, color="crimson", lw=1.2, label="limit")
    ax.axhline(100 * margin, color="crimson", lw=0.9, ls="--", label=f"planning margin {margin:.0%}")
    if beat_times is not None:
        for b in np.asarray(beat_times):
            ax.axvline(b, color="0.88", lw=0.5, zorder=0)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("|q̇| / velocity limit (%)")
    ax.set_xlim(t[0], t[-1])
    ax.set_ylim(0, max(110, 105 * ratio.max()))
    ax.legend(fontsize=7, ncol=2, loc="upper right")
    fig.suptitle(title, fontsize=9)
    peaks = 100 * ratio.max(axis=0)
    idx = np.arange(nj)
    bar.bar(idx, peaks, color=[colours(j) for j in range(nj)], label="simulated")
    if planned_qd is not None:
        bar.scatter(idx, 100 * (np.abs(planned_qd) / vmax).max(axis=0), color="k", marker="_", s=200,
                    label="planned", zorder=3)  # fmt: skip
        bar.legend(fontsize=7, loc="lower right")
    bar.axhline(100, color="crimson", lw=1.2)
    bar.axhline(100 * margin, color="crimson", lw=0.9, ls="--")
    bar.set_xticks(idx, [f"{j + 1}\n{v:.2f}" for j, v in enumerate(vmax)], fontsize=7)
    bar.set_xlabel("joint / limit (rad/s)", fontsize=8)
    bar.set_ylabel("peak (%)")
    bar.set_ylim(0, max(110, 1.05 * peaks.max()))
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp)
    return Path(path)
