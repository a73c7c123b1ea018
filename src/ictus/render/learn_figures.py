"""Figures of a fitted key-point model (paper Figs. 5–9) and the montage of several learned models (Fig. 10).

Each ``plot_*`` function builds one matplotlib Figure from a fitted :class:`KeypointGeneraliser` and the gestures it
was fitted on; :func:`write_report` writes all five as PNGs atomically. matplotlib is imported lazily (Agg).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ictus.data import Gestures
from ictus.errors import NotFittedError
from ictus.io.atomic import atomic_path
from ictus.render.labels import place_labels

__all__ = [
    "montage",
    "plot_dpgmm",
    "plot_generalised",
    "plot_hmm_keypoints",
    "plot_spline",
    "plot_warping",
    "write_report",
]

LAYOUT = "constrained"
REPORT_FILES = {
    "fig5": "fig5_dpgmm.png",
    "fig6": "fig6_hmm_keypoints.png",
    "fig7": "fig7_dtw.png",
    "fig8": "fig8_spline.png",
    "fig9": "fig9_generalised.png",
}


def _figure(width: float, height: float):
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), dpi=100, layout=LAYOUT)


def _check(est: Any) -> None:
    if not hasattr(est, "gesture_"):
        raise NotFittedError("the figures need a fitted KeypointGeneraliser; call fit(gestures) first")


def _colours(n: int):
    import matplotlib

    cmap = matplotlib.colormaps["tab10" if n <= 10 else "tab20"]
    return [cmap(i % cmap.N) for i in range(n)]


def _save(fig, path: str | os.PathLike) -> Path:
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, format="png")
    return Path(path)


def plot_dpgmm(est: Any, gestures: Gestures):
    """Fig. 5: every sample coloured by its winning DPGMM component, in position and in velocity."""
    _check(est)
    x = np.asarray(gestures.data)
    mix = est.dpgmm_
    labels = mix.predict(x).ravel()
    flat = x.reshape(-1, x.shape[2])
    ns = gestures.n_spatial
    colours = _colours(mix.n_components)
    fig = _figure(10, 4.6)
    axes = fig.subplots(1, 2)
    for ax, offset, what, unit in ((axes[0], 0, "position", "m"), (axes[1], ns, "velocity", "m/s")):
        for k in range(mix.n_components):
            sel = labels == k
            ax.scatter(flat[sel, offset], flat[sel, offset + 1], s=2, color=colours[k], alpha=0.35, lw=0)
            ax.scatter(
                *mix.means[k, offset : offset + 2],
                s=60,
                color=colours[k],
                edgecolor="k",
                zorder=3,
                label=f"{k} ({mix.weights[k]:.2f})",
            )
        ax.set_xlabel(f"{gestures.channels[offset]} [{unit}]")
        ax.set_ylabel(f"{gestures.channels[offset + 1]} [{unit}]")
        ax.set_title(f"{what}: samples by component")
        ax.set_aspect("equal", adjustable="datalim")
    axes[1].legend(
        title="component (weight)",
        fontsize=7,
        title_fontsize=7,
        loc="upper left",
        bbox_to_anchor=(1.02, 1.0),
        markerscale=0.6,
    )  # beside the axes, off the data
    import inspect

    from ictus.learn.dpgmm import fit_dpgmm

    cap = inspect.signature(fit_dpgmm).parameters["max_samples"].default
    stride = 1 if cap is None else max(1, int(np.ceil(flat.shape[0] / cap)))
    fitted = int(np.ceil(flat.shape[0] / stride))
    fig.suptitle(
        f"Fig. 5 — DPGMM: {mix.n_components} effective components fitted on {fitted} of the {flat.shape[0]} samples "
        f"(every {stride}{'st' if stride == 1 else 'nd' if stride == 2 else 'th'}); all samples shown\n"
        f"m* = cycle {est.best_index_}: the cycle most likely under the mixture (Eq. 3), which seeds the HMM — "
        "not the DTW reference of Fig. 7",
        fontsize=10,
    )
    return fig


def plot_hmm_keypoints(est: Any, gestures: Gestures):
    """Fig. 6: every cycle's position over the bar with its HMM key points (state changes)."""
    _check(est)
    x = np.asarray(gestures.data)
    t = gestures.t
    ns = gestures.n_spatial
    colours = _colours(est.n_states_)
    fig = _figure(10, 6)
    axes = fig.subplots(ns, 1, sharex=True)
    kp = np.minimum(est.keypoints_, x.shape[1] - 1)
    for d, ax in enumerate(axes):
        ax.plot(t, x[..., d].T, color="0.6", lw=0.5, alpha=0.6)
        for i in range(est.n_states_ - 1):
            ax.scatter(
                t[kp[:, i]],
                x[np.arange(x.shape[0]), kp[:, i], d],
                s=10,
                color=colours[i + 1],
                zorder=3,
                label=f"→ state {i + 1}" if d == 0 else None,
            )
        for tv in est.time_vector_:
            ax.axvline(tv, color="k", lw=0.6, ls=":")
        ax.set_ylabel(f"{gestures.channels[d]} [m]")
    axes[-1].set_xlabel("time in bar [s]")
    axes[0].legend(fontsize=7, ncol=min(6, est.n_states_ - 1), loc="upper right")
    axes[0].set_title("key points = first sample of each Viterbi state (dotted: mean time vector)")
    fig.suptitle(f"Fig. 6 — HMM key points of all {x.shape[0]} cycles ({est.n_states_} Bakis states)")
    return fig


def plot_warping(est: Any, gestures: Gestures):
    """Fig. 7: original and DTW-warped cycles, with the reference and the time-vector markers."""
    _check(est)
    x = np.asarray(gestures.data)
    t = gestures.t
    ns = gestures.n_spatial
    fig = _figure(11, 6)
    axes = fig.subplots(ns, 2, sharex=True, sharey="row")
    for d in range(ns):
        for col, (data, name) in enumerate(((x, "original"), (est.warped_, "warped to the reference"))):
            ax = axes[d, col]
            ax.plot(t, data[..., d].T, color="tab:blue", lw=0.5, alpha=0.35)
            ax.plot(t, est.reference_[:, d], color="k", lw=1.6, label="reference")
            for tv in est.time_vector_:
                ax.axvline(tv, color="tab:red", lw=0.7, ls="--")
            if d == 0:
                ax.set_title(name)
            if col == 0:
                ax.set_ylabel(f"{gestures.channels[d]} [m]")
            if d == ns - 1:
                ax.set_xlabel("time in bar [s]")
    axes[0, 0].legend(
        fontsize=8, loc="lower left", bbox_to_anchor=(0.0, 1.0), frameon=False
    )  # above the data
    fig.suptitle(
        f"Fig. 7 — DTW: {x.shape[0]} cycles before and after warping (dashed = time vector)\n"
        f"reference = cycle {est.reference_index_}: the cycle most likely under the fitted HMM (§3.4), stretched to "
        "the mean state durations — not Fig. 5's m* (most likely under the DPGMM)",
        fontsize=10,
    )
    return fig


def plot_spline(est: Any, gestures: Gestures):
    """Fig. 8: spline regression per channel: warped samples, DTW key points, knots and the fit."""
    _check(est)
    t = gestures.t
    g = est.gesture_
    fine = np.linspace(t[0], t[0] + g.period, 600, endpoint=False)
    fitted = g.evaluate(fine)
    fig = _figure(11, 3.25 * g.n_spatial)
    # one row per coordinate: position on the left, its velocity on the right
    grid = fig.subplots(g.n_spatial, 2, sharex=True)
    axes = [grid[d % g.n_spatial, d // g.n_spatial] for d in range(g.n_dims)]
    interior = g.knots[g.degree + 1 : -g.degree - 1]
    for d, ax in enumerate(axes):
        unit = "m" if d < g.n_spatial else "m/s"
        ax.plot(t, est.fit_values_[..., d].T, color="0.7", lw=0.4, alpha=0.5)
        ax.plot(fine, fitted[:, d], color="tab:red", lw=1.8, label="spline")
        for k in interior:
            ax.axvline(k, color="tab:green", lw=0.6, ls=":")
        kp_t = np.broadcast_to(g.keypoint_times, est.dtw_keypoints_.shape[:2])
        ax.scatter(kp_t, est.dtw_keypoints_[..., d], s=6, color="k", zorder=3, label="DTW key points")
        ax.set_ylabel(f"{g.channels[d]} [{unit}]")
        ax.set_title(g.channels[d])
    for ax in grid[-1]:
        ax.set_xlabel("time in bar [s]")
    axes[0].legend(fontsize=7, loc="upper right")
    kind = "periodic" if g.periodic else "open"
    retimed = ", cycles retimed to the mean timing" if getattr(est, "mean_time_", None) is not None else ""
    fig.suptitle(
        f"Fig. 8 — {kind} cubic spline regression, {interior.size} interior knots at the time vector "
        f"(dotted){retimed}"
    )
    return fig


def _draw_path(ax, g, *, label_keypoints: bool = True, title: str | None = None) -> None:
    fine = np.linspace(0, g.period, 800, endpoint=False)
    pos = g.position(fine)
    ax.plot(pos[:, 0], pos[:, 1], color="tab:blue", lw=1.8)
    kp = g.position(g.keypoint_times)
    ax.scatter(kp[:, 0], kp[:, 1], s=25, color="tab:orange", edgecolor="k", zorder=3, label="key points")
    goals = g.position(g.goal_times)
    ax.scatter(
        goals[:, 0], goals[:, 1], s=60, marker="s", color="tab:red", zorder=4, label="beats (goal points)"
    )
    # labels on the free side of each point, the beats first (they matter most), never on top of each other
    obstacles = np.vstack([pos[::4], kp, goals])
    taken = place_labels(
        ax, goals, [f"beat {i + 1}" for i in range(len(goals))], obstacles=obstacles, color="tab:red"
    )
    if label_keypoints:
        place_labels(ax, kp, [str(i + 1) for i in range(len(kp))], obstacles=obstacles, taken=taken)
    start = g.position(0.0)
    ax.annotate(
        "",
        xy=g.position(0.04 * g.period),
        xytext=start,
        arrowprops={"arrowstyle": "->", "color": "tab:blue", "lw": 1.5},
    )
    ax.set_xlabel(f"{g.channels[0]} [m]")
    ax.set_ylabel(f"{g.channels[1]} [m]")
    ax.set_aspect("equal", adjustable="datalim")
    if title:
        ax.set_title(title, fontsize=9)


def plot_generalised(est: Any, gestures: Gestures):
    """Fig. 9: the generalised trajectory in the plane with its key points and beats, and its time courses."""
    _check(est)
    g = est.gesture_
    fig = _figure(11, 4.8)
    ax_path, ax_t = fig.subplots(1, 2, width_ratios=[1, 1.3])
    _draw_path(ax_path, g, title="path in the frontal plane")
    ax_path.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, frameon=False)
    fine = np.linspace(0, g.period, 600, endpoint=False)
    pos = g.position(fine)
    vel = g.velocity(fine)
    spread = g.std(fine) if g.spread is not None else None
    for d in range(g.n_spatial):
        (line,) = ax_t.plot(fine, pos[:, d], label=f"{g.channels[d]} [m]")
        if spread is not None:  # variance along the gesture: ±2 sd of the aligned demonstrations
            ax_t.fill_between(
                fine,
                pos[:, d] - 2 * spread[:, d],
                pos[:, d] + 2 * spread[:, d],
                color=line.get_color(),
                alpha=0.2,
            )
    if spread is not None:
        # the band drawn across the path too: a tube of ±2 sd (position channels)
        width = 2 * np.sqrt(np.sum(spread[:, : g.n_spatial] ** 2, axis=1))
        ax_path.scatter(
            pos[:, 0],
            pos[:, 1],
            s=(width / max(width.max(), 1e-12) * 12) ** 2,
            color="tab:blue",
            alpha=0.06,
            lw=0,
            label="±2 sd of the demonstrations",
        )
    ax_v = ax_t.twinx()
    for d in range(g.n_spatial):
        ax_v.plot(fine, vel[:, d], ls="--", lw=0.9, label=f"{g.channels[g.n_spatial + d]} [m/s]")
    for tv in g.keypoint_times:
        ax_t.axvline(tv, color="tab:orange", lw=0.6, ls=":")
    for tb in g.goal_times:
        ax_t.axvline(tb, color="tab:red", lw=1.0)
    ax_t.set_xlabel("time in bar [s]")
    ax_t.set_ylabel("position [m]")
    ax_v.set_ylabel(f"velocity [m/s] ({g.velocity_source})")
    lines = ax_t.get_legend_handles_labels()
    vlines = ax_v.get_legend_handles_labels()
    ax_t.legend(
        lines[0] + vlines[0],
        lines[1] + vlines[1],
        fontsize=7,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.13),
        ncol=4,
        frameon=False,
    )  # below the axes: off the data
    band = ", band: ±2 sd of the aligned demonstrations" if spread is not None else ""
    ax_t.set_title(f"time courses (dotted: key points, red: beats{band})", fontsize=9)
    fig.suptitle(f"Fig. 9 — generalised gesture: {g.keypoint_times.size} key points, {g.meter} beats per bar")
    return fig


PLOTTERS = {
    "fig5": plot_dpgmm,
    "fig6": plot_hmm_keypoints,
    "fig7": plot_warping,
    "fig8": plot_spline,
    "fig9": plot_generalised,
}


def write_report(est: Any, gestures: Gestures, out_dir: str | os.PathLike) -> dict[str, Path]:
    """Write Figs. 5–9 of a fitted model as PNGs into ``out_dir`` (created); return ``{"fig5": path, …}``."""
    _check(est)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    for key, plot in PLOTTERS.items():
        fig = plot(est, gestures)
        paths[key] = _save(fig, out / REPORT_FILES[key])
    return paths


def montage(models: Mapping[Any, Any], path: str | os.PathLike, *, title: str | None = None) -> Path:
    """Fig. 10: the generalised trajectory of several learned models side by side, written to ``path``.

    Parameters
    ----------
    models : mapping
        Label (e.g. the model number) → fitted :class:`KeypointGeneraliser` or a ``GeneralisedGesture``.
    path : path-like
        PNG to write.
    title : str, optional
    """
    from ictus.errors import ParameterError
    from ictus.learn.gesture import GeneralisedGesture

    if not models:
        raise ParameterError("montage needs at least one learned model")
    n = len(models)
    cols = min(n, 3)
    rows = int(np.ceil(n / cols))
    fig = _figure(3.2 * cols, 3.4 * rows)
    axes = np.atleast_1d(fig.subplots(rows, cols)).ravel()
    for ax, (label, model) in zip(axes, models.items(), strict=False):
        g = model if isinstance(model, GeneralisedGesture) else getattr(model, "gesture_", None)
        if g is None:
            raise NotFittedError(f"model {label!r} is not fitted")
        _draw_path(ax, g, label_keypoints=False, title=f"model {label} ({g.keypoint_times.size} key points)")
    for ax in axes[n:]:
        ax.set_visible(False)
    fig.suptitle(title or "Fig. 10 — generalised gestures of the learned models (squares: beats)")
    return _save(fig, path)
