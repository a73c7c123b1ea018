"""Figures of the preprocessing stage: Fig. 3 (the two normalisations), Fig. 4 (all normalised cycles)
and a picture of the simulator's five conducting models.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ictus.data import Gestures, Recording
from ictus.errors import DataError
from ictus.io.atomic import atomic_path


def _subplots(*args, figsize, **kwargs):
    """``pyplot.subplots`` without pyplot: a Figure of its own, so the caller's backend is never switched."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    return fig, fig.subplots(*args, **kwargs)


def _cmap(name: str):
    import matplotlib

    return matplotlib.colormaps[name]


def _save(fig, path: str | os.PathLike, dpi: int = 110) -> Path:
    target = Path(path)
    with atomic_path(target) as tmp:
        fig.savefig(tmp, dpi=dpi)
    return target


def normalisation_path(path: str | os.PathLike) -> Path:
    """Where Fig. 3 goes beside Fig. 4: ``fig.png`` → ``fig-normalisation.png``."""
    p = Path(path)
    return p.with_name(f"{p.stem}-normalisation{p.suffix}")


def _title(meta: dict) -> str:
    bits = []
    if "model" in meta:
        bits.append(f"model {meta['model']}" + (f" ({meta['model_name']})" if "model_name" in meta else ""))
    if "subject" in meta:
        bits.append(f"subject {meta['subject']}")
    return ", ".join(bits)


def plot_gestures(gestures: Gestures, path: str | os.PathLike, *, title: str | None = None) -> Path:
    """Paper Fig. 4: normalised positions (a) and velocities (b) of all cycles.

    Left column: the paths (pos_y against pos_x, vel_y against vel_x); right: every channel against the bar
    time, all cycles thin, their mean bold, beats dotted.

    Parameters
    ----------
    gestures : Gestures
        (n_cycles, n_samples, 4 or 6); only the lateral and vertical channels are drawn.
    path : path
        PNG to write (atomically).

    Returns
    -------
    Path
    """
    from matplotlib.collections import LineCollection

    pos, vel = gestures.positions, gestures.velocities
    fig, axes = _subplots(2, 3, figsize=(13, 7.5), gridspec_kw={"width_ratios": [1.2, 1, 1]})
    colours = _cmap("viridis")(np.linspace(0, 1, gestures.n_cycles))
    for row, (arr, unit, label) in enumerate(((pos, "m", "position"), (vel, "m/s", "velocity"))):
        ax = axes[row, 0]
        ax.add_collection(LineCollection(arr[:, :, :2], colors=colours, linewidths=0.6, alpha=0.7))
        mean = arr.mean(axis=0)
        ax.plot(mean[:, 0], mean[:, 1], color="k", lw=1.8, label="mean")
        beat_idx = np.searchsorted(gestures.t, gestures.goal_times)
        beat_idx = beat_idx[beat_idx < gestures.n_samples]
        ax.plot(mean[beat_idx, 0], mean[beat_idx, 1], "o", color="crimson", ms=6, label="at the beats")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(f"lateral {label} x ({unit})")
        ax.set_ylabel(f"vertical {label} y ({unit})")
        ax.set_title(f"({'ab'[row]}) {label}: {gestures.n_cycles} cycles")
        ax.legend(loc="best", fontsize=8)
        for col, axis_name in ((1, "x"), (2, "y")):
            ax = axes[row, col]
            k = 0 if axis_name == "x" else 1
            ax.plot(gestures.t, arr[:, :, k].T, lw=0.5, alpha=0.6)
            ax.plot(gestures.t, arr[:, :, k].mean(axis=0), color="k", lw=1.8)
            for gt in gestures.goal_times:
                ax.axvline(gt, color="grey", ls=":", lw=0.8)
            ax.set_xlabel("time in bar [s]")
            ax.set_ylabel(f"{'vel' if row else 'pos'}_{axis_name} ({unit})")
            ax.set_title(f"{'vel' if row else 'pos'}_{axis_name}")
    sub = title or _title(gestures.metadata)
    fig.suptitle(f"Normalised basic gestures ({gestures.normalisation})" + (f" — {sub}" if sub else ""))
    fig.tight_layout()
    return _save(fig, path)


def plot_normalisation(
    raw: np.ndarray,
    *,
    t: np.ndarray,
    bars: np.ndarray,
    bar_duration: float,
    path: str | os.PathLike,
    title: str | None = None,
) -> Path:
    """Paper Fig. 3: the two normalisations of the position channels over the whole take.

    Top: the raw lateral and vertical positions of every kept cycle against time, with method 1's trend
    (black, moving mean over one bar) and method 2's per-cycle means (red steps). Bottom: the signal
    normalised by each method (method 1 black, method 2 red).

    Parameters
    ----------
    raw : array, shape (n_cycles, n_samples, n_dims)
        Un-normalised cycles (positions m, then velocities m/s).
    t : array, shape (n_samples,)
        Seconds from the bar line.
    bars : array of int, shape (n_cycles,)
        Bar index of each cycle (places it on the time axis).
    bar_duration : float
        Seconds.
    path : path
        PNG to write.
    """
    from ictus.preprocess.normalise import cycle_mean, detrend_parts

    raw = np.asarray(raw, dtype=np.float64)
    if raw.ndim != 3 or raw.shape[1] != np.size(t) or raw.shape[0] != np.size(bars):
        raise DataError(
            f"raw cycles of shape {raw.shape} do not match t ({np.size(t)}) and bars ({np.size(bars)})"
        )
    trend, gain = detrend_parts(raw)
    m1 = (raw - trend) * gain
    m2 = cycle_mean(raw)
    means = raw.mean(axis=1)
    time = np.asarray(bars)[:, None] * bar_duration + np.asarray(t)[None, :]  # (n_cycles, n_samples) [s]

    def joined(values: np.ndarray) -> np.ndarray:
        # one polyline per series, NaN between cycles: fast to draw, and the gaps show dropped bars
        return np.column_stack([values, np.full(values.shape[0], np.nan)]).ravel()

    tt = joined(time)
    steps_t = joined(time[:, [0, -1]])
    fig, axes = _subplots(2, 2, figsize=(13, 6.5), sharex=True)
    for k, name in enumerate(("lateral x", "vertical y")):
        ax = axes[0, k]
        ax.plot(tt, joined(raw[:, :, k]), color="tab:blue", lw=0.7, label="raw")
        ax.plot(tt, joined(trend[:, :, k]), color="k", lw=1.4, label="method 1 trend")
        steps = joined(np.repeat(means[:, k : k + 1], 2, axis=1))
        ax.plot(steps_t, steps, color="red", lw=1.6, label="method 2 means")
        ax.set_ylabel(f"{name} position [m]")
        ax.set_title(f"{name}: raw, method 1 trend (black), method 2 cycle means (red)")
        ax.legend(loc="upper right", fontsize=7)
        ax = axes[1, k]
        ax.plot(tt, joined(m1[:, :, k]), color="k", lw=0.7, label="method 1")
        ax.plot(tt, joined(m2[:, :, k]), color="red", lw=0.7, alpha=0.8, label="method 2")
        ax.set_ylabel(f"normalised {name} [m]")
        ax.set_xlabel("time from the first downbeat [s]")
        ax.set_title("method 1 detrend + scale (black), method 2 cycle mean (red)")
        ax.legend(loc="upper right", fontsize=7)
    fig.suptitle("Two normalisation methods (paper Fig. 3)" + (f" — {title}" if title else ""))
    fig.tight_layout()
    return _save(fig, path)


def plot_models(path: str | os.PathLike, *, models: list[int] | None = None) -> Path:
    """The simulator's conducting models side by side: path, numbered beat points, direction arrows."""
    from ictus.simulate.models import MODELS, get_model

    numbers = models or sorted(MODELS)
    chosen = [get_model(n) for n in numbers]
    meters = sorted({m.meter for m in chosen}, reverse=True)
    fig, axes = _subplots(1, len(numbers), figsize=(3.6 * len(numbers), 4.2), squeeze=False)
    for ax, mdl in zip(axes[0], chosen, strict=True):
        _draw_model(ax, mdl)
    which = " and ".join(f"{m}/4" for m in meters)
    sep = " " if len(chosen) > 2 else "\n"
    fig.suptitle(
        f"ictus simulator: the {which} conducting models{sep}(conductor's view; beat points red, colour = speed)"
    )
    fig.tight_layout()
    return _save(fig, path)


def plot_subjects(
    path: str | os.PathLike, *, model: int | str = 1, subjects: list[int] | tuple[int, ...] = (1, 2, 3, 4)
) -> Path:
    """One model as performed by several simulated subjects (their styles), beside the plain model.

    Each panel is the subject's noise-free one-bar template (``simulate(...).truth``, cycle mean removed, as
    preprocessing gives it) with its beat points; the plain model (``style=0``) is drawn dashed for reference.

    Parameters
    ----------
    path : path
        PNG to write (atomically).
    model : int or str
        Model number or key (see :func:`ictus.simulate.models.get_model`).
    subjects : sequence of int
        Subjects to draw.

    Returns
    -------
    Path
    """
    from ictus.simulate import NO_VARIABILITY, simulate
    from ictus.simulate.models import get_model

    mdl = get_model(model)
    subjects = [int(s) for s in subjects]
    if not subjects:
        raise DataError("give at least one subject to draw")

    def template(subject: int, **style: float):
        tr = simulate(
            model=mdl.number, subject=subject, n_bars=3, random_state=0, **NO_VARIABILITY, **style
        ).truth
        beat_idx = np.round(tr.extremity_times / tr.bar_duration * tr.t.size).astype(int) % tr.t.size
        return tr.template[:, :2], tr.template[beat_idx, :2]

    plain, _ = template(subjects[0], style=0.0)
    fig, axes = _subplots(1, len(subjects), figsize=(3.4 * len(subjects), 3.9), squeeze=False, sharey=True)
    colours = _cmap("tab10")(np.arange(len(subjects)) % 10)
    for ax, subject, colour in zip(axes[0], subjects, colours, strict=True):
        curve, beats = template(subject)
        ax.plot(*np.vstack([plain, plain[:1]]).T, color="grey", lw=1.0, ls="--", label="plain model")
        ax.plot(*np.vstack([curve, curve[:1]]).T, color=colour, lw=2.0, label=f"subject {subject}")
        ax.plot(beats[:, 0], beats[:, 1], "o", color="crimson", ms=5)
        for k, (bx, by) in enumerate(beats):
            ax.annotate(str(k + 1), (bx, by), textcoords="offset points", xytext=(5, 5), color="crimson")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("lateral x [m]")
        ax.set_title(f"subject {subject}")
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right", fontsize=7)
    axes[0, 0].set_ylabel("vertical y [m]")
    fig.suptitle(
        f"model {mdl.number} ({mdl.key}, {mdl.name}) performed by {len(subjects)} simulated subjects "
        "(noise-free templates; beat points red)"
    )
    fig.tight_layout()
    return _save(fig, path)


def plot_model(number: int, path: str | os.PathLike) -> Path:
    """One model, for the docs."""
    from ictus.simulate.models import get_model

    fig, ax = _subplots(figsize=(4.4, 4.4))
    _draw_model(ax, get_model(number))
    fig.tight_layout()
    return _save(fig, path)


def _draw_model(ax, model) -> None:
    phi = np.linspace(0, 1, 400)
    p = model.position(phi)
    speed = np.linalg.norm(model.derivative(phi)[:, :2], axis=1)
    ax.scatter(p[:, 0], p[:, 1], c=speed, s=3, cmap="viridis")
    ax.plot(p[:, 0], p[:, 1], color="grey", lw=0.5)
    for a in np.arange(8) / 8 + 1 / 16:
        q, d = model.position(np.array([a]))[0], model.derivative(np.array([a]))[0]
        d = d[:2] / (np.linalg.norm(d[:2]) + 1e-12) * 0.03
        ax.annotate("", xy=q[:2] + d, xytext=q[:2], arrowprops={"arrowstyle": "->", "color": "k", "lw": 1})
    b = model.beat_points
    ax.plot(b[:, 0], b[:, 1], "o", color="crimson")
    for k, (bx, by) in enumerate(b):
        ax.annotate(
            str(k + 1), (bx, by), textcoords="offset points", xytext=(6, 6), color="crimson", fontsize=12
        )
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("lateral x [m]")
    ax.set_ylabel("vertical y [m]")
    ax.set_title(f"model {model.number} ({model.key}): {model.name}")


def plot_file(
    source: str | os.PathLike, path: str | os.PathLike, *, normalisation: str | os.PathLike | None = None
) -> list[Path]:
    """Figures of an ictus ``.npz``: Fig. 4 at ``path`` and, when the raw cycles are known, Fig. 3 beside it.

    A recording is preprocessed with the defaults; cycle-mean gestures give back their raw cycles from the
    ``cycle_means`` stored in their metadata; other gestures get Fig. 4 only. Fig. 3 goes to ``normalisation``
    (default :func:`normalisation_path` of ``path``).
    """
    from ictus.io.npz import load_any
    from ictus.preprocess import extract_cycles, preprocess

    obj = load_any(source)
    written: list[Path] = []
    if isinstance(obj, Recording):
        gestures = preprocess(obj)
        cyc = extract_cycles(obj)
        raw, t, bars, dur = cyc.data, cyc.t, cyc.bars, cyc.bar_duration
        sub = _title(obj.metadata)
    else:
        gestures = obj
        means = gestures.metadata.get("preprocess", {}).get("cycle_means")
        raw = None
        if gestures.normalisation == "cycle_mean" and means is not None:
            means = np.asarray(means, dtype=np.float64)
            if means.shape == (gestures.n_cycles, gestures.n_dims):
                raw = gestures.data + means[:, None, :]
        t, bars, dur = gestures.t, gestures.bars, gestures.bar_duration
        sub = _title(gestures.metadata)
    written.append(plot_gestures(gestures, path))
    if raw is not None:
        written.append(
            plot_normalisation(
                raw,
                t=t,
                bars=bars,
                bar_duration=dur,
                title=sub,
                path=normalisation_path(path) if normalisation is None else normalisation,
            )
        )
    return written
