"""The gesture heat-map (paper §5): a local feature coloured along the path of every cycle.

Speed, jerk or the deviation from a generalised gesture, drawn on the hand paths and as a cycles × bar-time
image, to inspect a performance and spot odd cycles before they are averaged.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ictus.data import Gestures
from ictus.errors import DataError, ParameterError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ictus.learn.gesture import GeneralisedGesture

FEATURES = {
    "speed": ("speed", "m/s"),
    "jerk": ("jerk magnitude", "m/s³"),
    "deviation": ("deviation from the generalised gesture", "m"),
}


def local_feature(
    gestures: Gestures, *, feature: str = "speed", gesture: GeneralisedGesture | None = None
) -> np.ndarray:
    """A scalar feature at every sample of every cycle.

    Parameters
    ----------
    gestures : Gestures
        Preprocessed cycles (positions in m, velocities in m/s).
    feature : {"speed", "jerk", "deviation"}
        ``speed`` = ``|v|`` from the velocity channels (m/s); ``jerk`` = ``|d²v/dt²|`` by finite differences on
        the bar time axis (m/s³); ``deviation`` = ``|p(t) - ĝ(t)|``, the distance to the generalised gesture
        at the same bar phase (m; needs ``gesture``).
    gesture : GeneralisedGesture, optional
        The learned gesture, for ``deviation``.

    Returns
    -------
    array, shape (n_cycles, n_samples)

    Raises
    ------
    ParameterError
        Unknown feature, or ``deviation`` without a gesture.
    DataError
        A gesture whose dimension or meter differs from the cycles'.
    """
    check_feature(feature, gesture)
    if feature == "speed":
        return np.linalg.norm(gestures.velocities, axis=-1)
    if feature == "jerk":
        dt = gestures.bar_duration / gestures.n_samples  # [s/sample]
        acc = np.gradient(gestures.velocities, dt, axis=1)
        return np.linalg.norm(np.gradient(acc, dt, axis=1), axis=-1)
    if gesture.n_spatial != gestures.n_spatial:
        raise DataError(
            f"the gesture is {gesture.n_spatial}-D but the cycles are {gestures.n_spatial}-D; use matching files"
        )
    if gesture.meter != gestures.meter:
        raise DataError(
            f"the gesture is in {gesture.meter}/4 but the cycles are in {gestures.meter}/4; use a gesture learned "
            "from bars of the same meter"
        )
    target = gesture.position(gestures.t / gestures.bar_duration * gesture.period)
    return np.linalg.norm(gestures.positions - target[None], axis=-1)


def plot_heatmap(
    gestures: Gestures,
    *,
    feature: str = "speed",
    gesture: GeneralisedGesture | None = None,
    outlier_bars: np.ndarray | list[int] | None = None,
    out: str | os.PathLike | None = None,
    cmap: str = "viridis",
    dpi: int = 120,
) -> Figure:
    """Draw the gesture heat-map: feature along every cycle's path (left), and per cycle over bar time (right).

    Parameters
    ----------
    gestures : Gestures
        The cycles; the first two position channels are drawn (x lateral, y vertical).
    feature, gesture
        As in :func:`local_feature`. A given gesture is also drawn over the paths, with its goal points.
    outlier_bars : list of int, optional
        Bars to mark (e.g. ``OutlierReport.bars``): drawn dashed on the left and flagged on the right.
    out : path, optional
        Save the figure there (PNG/SVG/PDF by extension), atomically.
    cmap : str
        Matplotlib colour map.
    dpi : int
        Resolution of the saved figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    values = local_feature(gestures, feature=feature, gesture=gesture)
    from matplotlib.collections import LineCollection
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure

    label, unit = FEATURES[feature]
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        raise DataError("the feature is not finite anywhere; check the gestures")
    # every feature is a magnitude: start the scale at 0 so that a uniform performance looks uniform, and clip
    # the top 1 % so one spike does not wash the rest out
    hi = float(np.percentile(finite, 99))
    norm = Normalize(vmin=0.0, vmax=hi if hi > 0 else 1e-12)
    outliers = set(int(b) for b in (outlier_bars if outlier_bars is not None else []))

    fig = Figure(figsize=(12, 5.2), layout="constrained")
    ax_path, ax_img = fig.subplots(1, 2, width_ratios=[1.0, 1.25])
    pos = gestures.positions[..., :2]
    for c in range(gestures.n_cycles):
        points = pos[c]
        segments = np.stack([points[:-1], points[1:]], axis=1)
        seg_values = 0.5 * (values[c, :-1] + values[c, 1:])
        dashed = int(gestures.bars[c]) in outliers
        lines = LineCollection(
            segments,
            cmap=cmap,
            norm=norm,
            linewidths=1.6 if dashed else 0.9,
            linestyles="--" if dashed else "-",
            alpha=0.95 if dashed else 0.7,
        )
        lines.set_array(seg_values)
        ax_path.add_collection(lines)
    if gesture is not None:
        t = np.linspace(0, gesture.period, 400, endpoint=False)
        g = gesture.position(t)[:, :2]
        ax_path.plot(
            np.r_[g[:, 0], g[:1, 0]],
            np.r_[g[:, 1], g[:1, 1]],
            color="black",
            lw=1.2,
            ls="--",
            label="generalised gesture",
        )
        goals = gesture.position(gesture.goal_times)[:, :2]
        ax_path.scatter(goals[:, 0], goals[:, 1], color="red", zorder=5, s=30, label="goal points (beats)")
        for k, (x, y) in enumerate(goals, start=1):
            ax_path.annotate(
                str(k), (x, y), textcoords="offset points", xytext=(5, 5), fontsize=9, color="red"
            )
        ax_path.legend(loc="best", fontsize=8)
    ax_path.autoscale_view()
    ax_path.set_aspect("equal", adjustable="datalim")
    ax_path.set_xlabel("lateral position x [m]")
    ax_path.set_ylabel("vertical position y [m]")
    ax_path.set_title(f"along the path of {gestures.n_cycles} cycles")
    ax_path.grid(alpha=0.3)

    image = ax_img.imshow(
        values,
        aspect="auto",
        origin="lower",
        cmap=cmap,
        norm=norm,
        interpolation="nearest",
        extent=(0.0, gestures.bar_duration, -0.5, gestures.n_cycles - 0.5),
    )
    for beat in gestures.goal_times:
        ax_img.axvline(beat, color="white", lw=0.8, ls=":")
    ticks = np.arange(gestures.n_cycles)
    step = max(1, gestures.n_cycles // 12)
    ax_img.set_yticks(ticks[::step], [str(int(b)) for b in gestures.bars[::step]])
    rows = [c for c, bar in enumerate(gestures.bars) if int(bar) in outliers]
    if rows:  # one red marker per outlier row just right of the image: adjacent rows never collide
        ax_img.scatter(np.full(len(rows), gestures.bar_duration * 1.012), rows, marker="<", s=28, color="red",
                       clip_on=False, zorder=5, label="outlier bar")  # fmt: skip
        ax_img.set_xlim(0.0, gestures.bar_duration)
    ax_img.set_xlabel("time in bar [s]; dotted lines = beats")
    ax_img.set_ylabel("bar of the recording")
    ax_img.set_title("per cycle, over the bar" + ("; ◀ red: outlier bars" if rows else ""))
    fig.colorbar(image, ax=ax_img, label=f"{label} [{unit}]", pad=0.04)
    fig.suptitle(f"Gesture heat-map: {label}")
    if out is not None:
        from ictus.io.atomic import atomic_path

        with atomic_path(Path(out)) as tmp:
            fig.savefig(tmp, dpi=dpi)
    return fig


def check_feature(feature: str, gesture: object | None) -> str:
    """Validate a feature name (and that ``deviation`` has its gesture) before any work; returns it."""
    if not isinstance(feature, str) or feature not in FEATURES:
        raise ParameterError(f"feature must be one of {', '.join(FEATURES)}, got {feature!r}")
    if feature == "deviation" and gesture is None:
        raise ParameterError(
            "feature 'deviation' needs the generalised gesture (gesture=..., --gesture FILE)"
        )
    return feature


def plot_heatmap_file(
    source: str | os.PathLike,
    path: str | os.PathLike,
    *,
    feature: str = "speed",
    gesture: str | os.PathLike | GeneralisedGesture | None = None,
    threshold: float = 3.5,
) -> tuple[Path, list[int]]:
    """The heat-map of an ictus ``.npz`` (gestures, or a recording preprocessed with the defaults).

    The cycles are screened with :func:`ictus.preprocess.outliers.find_outliers` (``threshold``) and the
    outliers flagged on the figure.

    Parameters
    ----------
    source : path
        Gestures or recording ``.npz``.
    path : path
        Figure to write (atomically).
    feature : {"speed", "jerk", "deviation"}
        See :func:`local_feature`.
    gesture : path or GeneralisedGesture, optional
        A learned gesture (JSON from ``ictus learn``), needed for ``deviation`` and drawn when given.
    threshold : float
        Robust z-score of the outlier screening.

    Returns
    -------
    (Path, list of int)
        The figure written and the outlier bars flagged on it.
    """
    check_feature(feature, gesture)
    from ictus.data import Recording
    from ictus.io.npz import load_any
    from ictus.preprocess import preprocess
    from ictus.preprocess.outliers import find_outliers

    if gesture is not None and not hasattr(gesture, "position"):
        from ictus.learn.gesture import GeneralisedGesture

        gesture = GeneralisedGesture.load(gesture)
    obj = load_any(source)
    gestures = preprocess(obj) if isinstance(obj, Recording) else obj
    report = find_outliers(gestures, threshold=threshold)
    bars = sorted(int(b) for b in report.bars)

    plot_heatmap(gestures, feature=feature, gesture=gesture, outlier_bars=bars, out=path)
    return Path(path), bars
