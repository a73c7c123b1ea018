"""Leave-one-out benchmark on real demonstrations: the LASA handwriting set (non-periodic shapes).

No ground truth exists, so for every shape and every demonstration k: learn from the others, align demonstration k
to the learned trajectory by DTW and score it (time-warped RMSE), plus the extrema statistics of k.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import Any

import numpy as np

from ictus.compare.lasa import lasa_gestures, lasa_names, load_lasa, resample_demo
from ictus.compare.run import (
    METHODS,
    BenchmarkResult,
    Example,
    Progress,
    check_methods,
    fit_all,
    machine_info,
    score_trajectory,
    thread_limit,
)
from ictus.errors import ParameterError

logger = logging.getLogger(__name__)

#: metrics that make sense without a template: no goal points in handwriting
REAL_METRICS = (
    "shape_rmse",
    "tw_rmse",
    "area",
    "extrema_amplitude_ratio",
    "extrema_amplitude_error",
    "extrema_timing_ms",
    "jerk_ms",
    "jerk_peak",
    "fit_seconds",
)


def run_real(
    *,
    shapes: Sequence[str] | None = None,
    holdout: Sequence[int] | None = None,
    n_samples: int = 200,
    methods: Sequence[str] = METHODS,
    random_state: int = 0,
    folder: Any = None,
    threads: int | None = 1,
    progress: Progress = None,
) -> BenchmarkResult:
    """Leave-one-out over the demonstrations of every LASA shape, every method with ``periodic=False``.

    For held-out demonstration :math:`k` (resampled to ``n_samples`` over its own duration) and the trajectory
    :math:`\\hat x` learned from the other demonstrations (sampled at ``n_samples`` instants over its range),
    ``tw_rmse`` is the RMSE along the DTW path of :math:`\\hat x` onto demonstration :math:`k` (the held-out
    error), ``shape_rmse`` the same without alignment (time-normalised), ``area`` the area between the paths,
    and the extrema metrics compare the estimate's extrema with demonstration :math:`k`'s (amplitudes about each
    curve's mean; timing on the normalised time axis, in ms of the training set's mean duration).

    Parameters
    ----------
    shapes : sequence of str, optional
        Shape names (file stems); default all 30.
    holdout : sequence of int, optional
        Which demonstrations to hold out in turn (default every one).
    n_samples : int
        Samples per demonstration.
    methods : sequence of str
        Subset of :data:`~ictus.compare.run.METHODS` (``keypoint`` is always fitted).
    random_state : int
        Seed of the random steps (DPGMM, GMR).
    folder : path, optional
        LASA folder (default: the shared data folder).
    threads : int or None
        BLAS/OpenMP threads while fitting (see :func:`~ictus.compare.run.thread_limit`).
    progress : callable, optional
        ``progress("leave-one-out", done, total)`` per fold.

    Returns
    -------
    BenchmarkResult
        Records keyed by ``shape`` (and ``fold``) instead of model and seed.
    """
    names = lasa_names(folder) if shapes is None else list(shapes)
    if not names:
        raise ParameterError("shapes must not be empty")
    methods = check_methods(methods)
    loaded = [load_lasa(name, folder) for name in names]
    folds = [
        list(range(s.n_demos)) if holdout is None else [k for k in holdout if 0 <= k < s.n_demos]
        for s in loaded
    ]
    if not all(folds):
        raise ParameterError(f"holdout {list(holdout or [])} selects no demonstration of some shape")
    total = sum(len(f) for f in folds)
    records: list[dict[str, Any]] = []
    examples: dict[Any, Example] = {}
    done = 0
    for shape, shape_folds in zip(loaded, folds, strict=True):
        for k in shape_folds:
            train = lasa_gestures(
                shape, n_samples=n_samples, demos=[i for i in range(shape.n_demos) if i != k]
            )
            held = resample_demo(shape.t[k], shape.pos[k], n_samples)
            with thread_limit(threads):
                fitted, seconds = fit_all(train, methods=methods, periodic=False, random_state=random_state)
            span = float(train.t[-1] - train.t[0])
            grid = train.t[0] + np.linspace(0.0, span, n_samples)
            for method, gesture in fitted.items():
                est = gesture.position(grid)
                scores = score_trajectory(
                    est, held, period=span, goal_times=None, periodic=False, smooth_truth=False
                )
                scores["fit_seconds"] = seconds[method]
                for metric in REAL_METRICS:
                    records.append(
                        {
                            "shape": shape.name,
                            "fold": k,
                            "method": method,
                            "metric": metric,
                            "value": float(scores[metric]),
                        }
                    )
            if shape.name not in examples:
                examples[shape.name] = Example(
                    model=-1,
                    subject=0,
                    seed=k,
                    truth_t=grid,
                    truth=held,
                    goal_times=np.zeros(0),
                    period=span,
                    gestures=fitted,
                    periodic=False,
                )
            done += 1
            if progress is not None:
                progress("leave-one-out", done, total)
    config = {
        "kind": "lasa_leave_one_out",
        "shapes": names,
        "n_samples": int(n_samples),
        "methods": methods,
        "default_method": "keypoint",
        "metrics": list(REAL_METRICS),
        "periodic": False,
        "threads": threads,
        "evaluation": "held-out demonstration vs trajectory learned from the others; tw_rmse after DTW",
        "unit": "LASA positions read as mm, reported in metres",
    }
    return BenchmarkResult(records=records, reference=[], config=config, examples=examples)


def real_json(result: BenchmarkResult) -> dict[str, Any]:
    """JSON document of a LASA run: per-shape rows plus ``"shape": "all"`` rows pooled over shapes and folds."""
    from ictus.compare.run import aggregate

    pooled = [{**r, "shape": "all"} for r in result.records]
    return {
        "results": aggregate(pooled, group="shape") + aggregate(result.records, group="shape"),
        "machine": machine_info(),
        "config": result.config,
    }
