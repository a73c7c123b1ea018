"""Benchmark figures: the paper's Fig. 11 per model (zoom on an extremum, every method, a dot at the 4th beat)
and a bar chart of every metric per method.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ictus.compare.run import Example
from ictus.compare.summary import DISPLAY, SLOW_DISPLAY
from ictus.io.atomic import atomic_path

COLOURS = {
    "truth": "black",
    "keypoint": "tab:red",
    "uniform_spline": "tab:blue",
    "gmr": "tab:green",
    "dba": "tab:purple",
    "mean": "tab:orange",
    "paper": "tab:pink",
    "hsmm": "tab:brown",
    "keypoint_retimed": "tab:olive",
    "promp": "tab:cyan",
    "rhythmic_dmp": "tab:gray",
}


class _Figures:
    """The two pyplot calls used here, on Figures of their own (the caller's matplotlib backend is never switched)."""

    @staticmethod
    def subplots(*args, figsize, **kwargs):
        from matplotlib.figure import Figure

        fig = Figure(figsize=figsize)
        return fig, fig.subplots(*args, **kwargs)

    @staticmethod
    def Rectangle(*args, **kwargs):
        from matplotlib.patches import Rectangle

        return Rectangle(*args, **kwargs)

    @staticmethod
    def close(fig) -> None:
        """Nothing to release: the Figure is not registered with pyplot."""


def _pyplot():
    return _Figures


def _save(fig: Any, path: str | os.PathLike) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format=path.suffix.lstrip(".") or "png")
    return path


def zoom_window(
    truth: np.ndarray, estimates: list[np.ndarray] | None = None, *, fraction: float = 0.15
) -> tuple[np.ndarray, float]:
    """Centre and half-width (m) of the zoom, ± ``fraction`` of the pattern's size.

    Without ``estimates``: the truth's top-left extremity (as in the paper's Fig. 11), the point maximising
    ``y - x`` once both are scaled to [0, 1]. With ``estimates`` (each sampled like ``truth``): the truth's
    prominent extremum (of x or y, see :func:`ictus.metrics.match_extrema`) where the methods disagree most.
    """
    half = fraction * float(np.max(np.ptp(truth, axis=0)))
    if estimates:
        from ictus.errors import DataError
        from ictus.metrics import match_extrema

        try:
            idx = np.unique(
                np.round(match_extrema(truth, truth, period=1.0).true_time * truth.shape[0]).astype(int)
            )
        except DataError:
            idx = np.zeros(0, dtype=int)
        if idx.size:
            stack = np.stack(estimates)  # (n_methods, n_samples, 2)
            spread = [float(np.linalg.norm(stack[:, i] - truth[i], axis=-1).max()) for i in idx]
            return truth[int(idx[int(np.argmax(spread))])], half
    lo, span = truth.min(axis=0), np.maximum(np.ptp(truth, axis=0), 1e-12)
    scaled = (truth - lo) / span
    return truth[int(np.argmax(scaled[:, 1] - scaled[:, 0]))], half


def fig11(example: Example, path: str | os.PathLike, *, beat: int = 4, title: str | None = None) -> Path:
    """Paper Fig. 11 for one model: every method's trajectory, zoomed on an extremum, dots at a beat.

    Left: the whole bar (x lateral, y vertical, metres) with the zoom box; right: the zoom on the truth's extremum
    where the methods disagree most (:func:`zoom_window`; the top-left extremity for LASA). Dots mark each
    trajectory's position at beat ``beat`` (``(beat - 1) * period / 4``); the truth is the simulator's template.
    For an open example (LASA) the truth is the held-out demonstration and the dots mark the start.
    """
    plt = _pyplot()
    period = example.period
    wrap = period if example.periodic else None
    t = np.linspace(0.0, period, 801)
    n_beats = max(1, example.goal_times.size or 4)
    t_beat = (beat - 1) * period / n_beats if example.periodic else 0.0
    truth_label = "truth" if example.periodic else "held-out demonstration"
    curves = {
        truth_label: tuple(np.interp(t, example.truth_t, example.truth[:, d], period=wrap) for d in (0, 1))
    }
    dots = {
        truth_label: tuple(
            np.interp(t_beat, example.truth_t, example.truth[:, d], period=wrap) for d in (0, 1)
        )
    }
    for method, gesture in example.gestures.items():
        pos = gesture.position(t * gesture.period / period)
        curves[method] = (pos[:, 0], pos[:, 1])
        dots[method] = tuple(gesture.position(t_beat * gesture.period / period))
    on_grid = [g.position(np.asarray(example.truth_t) * g.period / period) for g in example.gestures.values()]
    centre, half = zoom_window(example.truth, on_grid if example.periodic else None)
    fig, (ax_all, ax_zoom) = plt.subplots(1, 2, figsize=(11, 5))
    for ax in (ax_all, ax_zoom):
        for name, (x, y) in curves.items():
            colour = COLOURS.get("truth" if name == truth_label else name, "grey")
            ax.plot(
                x,
                y,
                color=colour,
                lw=2.2 if name in (truth_label, "keypoint") else 1.3,
                ls="--" if name == truth_label else "-",
                label=name,
                zorder=3 if name == "keypoint" else 2,
            )
            ax.plot(*dots[name], "o", color=colour, ms=7, zorder=4)
        ax.set_xlabel("x, lateral [m]")
        ax.set_ylabel("y, vertical [m]")
        ax.set_aspect("equal", adjustable="datalim" if ax is ax_all else "box")
        ax.grid(alpha=0.3)
    ax_all.add_patch(plt.Rectangle(centre - half, 2 * half, 2 * half, fill=False, ls=":", color="grey"))
    ax_all.set_title("whole bar" if example.periodic else "whole movement")
    ax_zoom.set_xlim(centre[0] - half, centre[0] + half)
    ax_zoom.set_ylim(centre[1] - half, centre[1] + half)
    where = f"position at beat {beat}" if example.periodic else "start"
    from matplotlib.ticker import MaxNLocator

    ax_zoom.xaxis.set_major_locator(MaxNLocator(5))
    ax_zoom.set_title(f"zoom: largest disagreement; dots: {where}")
    ax_zoom.legend(loc="best", fontsize=8)
    fig.suptitle(
        title
        or f"Model {example.model}: generalised trajectories (subject {example.subject}, seed {example.seed})"
    )
    fig.tight_layout()
    out = _save(fig, path)
    plt.close(fig)
    return out


def metric_bars(
    doc: dict[str, Any],
    path: str | os.PathLike,
    *,
    group: str = "model",
    metrics: Sequence[str] | None = None,
) -> Path:
    """Bar chart: one panel per metric, bars per method grouped by model (or shape), error bars = std."""
    plt = _pyplot()
    rows = [r for r in doc["results"] if r.get("mean") is not None]
    groups = list(dict.fromkeys(r[group] for r in rows))
    methods = list(dict.fromkeys(r["method"] for r in rows))
    display = {**DISPLAY, **(SLOW_DISPLAY if group == "shape" else {})}
    metrics = [m for m in (metrics or display) if any(r["metric"] == m for r in rows)]
    many = len(groups) > 8  # error bars would hide the bars
    value = {(r["method"], r[group], r["metric"]): (r["mean"], r["std"] or 0.0) for r in rows}
    n_cols = 3
    n_rows = int(np.ceil(len(metrics) / n_cols))
    width_in = 4.4 if not many else 7.0
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(width_in * n_cols, 3.2 * n_rows), squeeze=False)
    width = 0.8 / max(1, len(methods))
    x = np.arange(len(groups))
    for ax, metric in zip(axes.flat, metrics, strict=False):
        name, unit, scale, _, direction = display[metric]
        for i, method in enumerate(methods):
            vals = [value.get((method, g, metric), (np.nan, 0.0)) for g in groups]
            means = np.array([v[0] for v in vals], dtype=float) * scale
            stds = np.array([v[1] for v in vals], dtype=float) * scale
            ax.bar(
                x + (i - (len(methods) - 1) / 2) * width,
                means,
                width,
                yerr=None if many else stds,
                capsize=2,
                color=COLOURS.get(method, "grey"),
                label=method,
            )
        if direction == 0:
            ax.axhline(1.0, color="black", lw=0.8, ls="--")
            lo = min((value[k][0] for k in value if k[2] == metric), default=1.0)
            ax.set_ylim(min(0.8, lo - 0.02), None)
        if metric in ("jerk_ms", "jerk_peak"):
            ax.set_yscale("log")
            ref = {r[group]: r["mean"] for r in doc.get("reference", []) if r["metric"] == metric}
            for j, g in enumerate(groups):
                if ref.get(g) is not None:
                    ax.hlines(
                        ref[g] * scale,
                        j - 0.45,
                        j + 0.45,
                        color="black",
                        lw=1.5,
                        label="truth" if j == 0 else None,
                    )
        ax.set_xticks(x, [str(g) for g in groups], fontsize=8, rotation=0 if len(groups) < 8 else 90)
        ax.set_xlabel(group)
        ax.set_ylabel(f"{name} [{unit}]")
        ax.set_title(name)
        ax.grid(axis="y", alpha=0.3)
    spare = list(axes.flat)[len(metrics) :]
    for ax in spare:
        ax.axis("off")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    for ax in axes.flat[: len(metrics)]:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    if spare:
        spare[0].legend(handles, labels, loc="center", fontsize=10, title="method")
    else:
        fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=9)
    kind = doc.get("config", {}).get("kind", "benchmark")
    spread = "" if many else " ± std"
    fig.suptitle(f"ictus benchmark ({kind}): mean{spread} per {group}")
    fig.tight_layout(rect=(0, 0.03 if not spare else 0, 1, 0.97))
    out = _save(fig, path)
    plt.close(fig)
    return out


def write_report(
    result: Any, doc: dict[str, Any], folder: str | os.PathLike, *, group: str = "model"
) -> list[Path]:
    """Every figure of a benchmark run into ``folder``: ``fig11_model<N>.png`` (or ``shape_<name>.png``),
    ``metrics.png``, plus ``summary.md``."""
    from ictus.compare.summary import render_summary
    from ictus.io.atomic import atomic_open

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for key, example in result.examples.items():
        if group == "model":
            paths.append(fig11(example, folder / f"fig11_model{key}.png"))
        else:
            paths.append(
                fig11(
                    example,
                    folder / f"shape_{key}.png",
                    beat=1,
                    title=f"LASA {key}: learned from the other demonstrations, held-out demonstration {example.seed} (black)",
                )
            )
    paths.append(metric_bars(doc, folder / "metrics.png", group=group))
    with atomic_open(folder / "summary.md", "w") as fh:
        fh.write(render_summary(doc))
    paths.append(folder / "summary.md")
    return paths
