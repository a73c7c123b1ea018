"""The simulated benchmark: every method × model × subject × seed, scored against the simulator's ground truth.

Each run simulates a take, preprocesses it, fits the five generalisers and scores their position trajectories
with :mod:`ictus.metrics`; :func:`aggregate` turns the runs into ``mean ± std`` rows for the JSON report.
"""

from __future__ import annotations

import functools
import logging
import os
import platform
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ictus import metrics
from ictus.compare.variants import DEFAULT_VARIANTS, VARIANTS, make_variant
from ictus.errors import DataError, ParameterError

logger = logging.getLogger(__name__)

#: the default method: KeypointGeneraliser() (``method="ictus"``); named in the JSON's ``config.default_method``
DEFAULT_METHOD = "keypoint"
BASELINES = ("uniform_spline", "gmr", "dba", "mean", "promp", "rhythmic_dmp")
#: the benchmark's rows by default: the default, the paper's method and its HSMM and retimed variants, baselines
METHODS = (DEFAULT_METHOD, *DEFAULT_VARIANTS, *BASELINES)
#: every method a run can ask for (``--methods``): also the other variants of :data:`VARIANTS`
ALL_METHODS = (DEFAULT_METHOD, *VARIANTS, *BASELINES)
#: metrics scored against a template; ``fit_seconds`` is added from the timing
TEMPLATE_METRICS = tuple(m for m in metrics.METRICS if m != "fit_seconds")
#: direction of "better" for each metric: -1 lower is better, 0 closest to 1 is better, None reported but not
#: judged (the raw jerk: judged by its distance to the truth's, ``jerk_rel_error`` and ``jerk_peak_rel_error``)
BETTER = {m: -1 for m in metrics.METRICS} | {
    "extrema_amplitude_ratio": 0,
    "jerk_ms": None,
    "jerk_peak": None,
}

Progress = Callable[[str, int, int], None] | None
#: maps ``fn`` over keyword-argument dicts, yielding the results in order (serial ``map`` by default)
Executor = Callable[[Callable[..., Any], list[dict[str, Any]]], Iterable[Any]]


@dataclass(frozen=True)
class Example:
    """One fitted set kept for the figures: the truth and every method's gesture."""

    model: int
    subject: int
    seed: int
    truth_t: np.ndarray
    truth: np.ndarray  # (n_samples, n_spatial) template positions
    goal_times: np.ndarray
    period: float
    gestures: dict[str, Any]
    periodic: bool = True


@dataclass(frozen=True)
class BenchmarkResult:
    """Raw per-run scores plus the examples for the figures.

    Attributes
    ----------
    records : list of dict
        ``{"model", "subject", "seed", "method", "metric", "value"}`` per run and metric.
    reference : list of dict
        Scores of the truth itself where meaningful (jerk), ``{"model", "subject", "seed", "metric", "value"}``.
    config : dict
    examples : dict
        ``model -> Example`` (the first subject and seed).
    """

    records: list[dict[str, Any]]
    reference: list[dict[str, Any]]
    config: dict[str, Any]
    examples: dict[int, Example] = field(default_factory=dict)


def thread_limit(threads: int | None) -> Any:
    """Context that limits BLAS/OpenMP threads (threadpoolctl, which scikit-learn ships); ``None``: no limit.

    On a small shared machine, multi-threaded BLAS inside scikit-learn's EM oversubscribes the cores: measured
    here, GMR's fit went from 1.31 s to 0.17 s with one thread (docs/benchmark.md). The benchmark therefore runs
    every method with one thread by default, so fit times compare like with like.
    """
    import contextlib

    if threads is None:
        return contextlib.nullcontext()
    if isinstance(threads, bool) or not isinstance(threads, int | np.integer) or threads < 1:
        raise ParameterError(f"threads must be a positive integer or None, got {threads!r}")
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - threadpoolctl comes with scikit-learn
        return contextlib.nullcontext()
    return threadpool_limits(limits=int(threads))


def machine_info() -> dict[str, Any]:
    """Platform, CPU count and library versions, for the JSON report."""
    import scipy
    import sklearn

    from ictus import __version__

    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor() or None,
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "scikit-learn": sklearn.__version__,
        "ictus": __version__,
    }


def score_trajectory(
    estimate: np.ndarray,
    truth: np.ndarray,
    *,
    period: float,
    goal_times: np.ndarray | None,
    periodic: bool = True,
    smooth_truth: bool,
) -> dict[str, float]:
    """Every template metric of one estimated trajectory against the truth (both (n_samples, n_dims)).

    Extrema metrics are NaN when the truth has no prominent extremum; ``goal_point_error`` is NaN when
    ``goal_times`` is None; ``jerk_rel_error`` and ``jerk_peak_rel_error`` are NaN unless ``smooth_truth`` (a noise-free template, whose jerk
    is the gesture's own) and the truth has jerk. ``smooth_truth`` has no default: a recorded demonstration's
    jerk is mostly its noise, so every caller says which kind of truth it scores against. The jerk is taken on the
    same grid as the truth (the recording rate).
    """
    n = truth.shape[0]
    dt = period / n if periodic else period / (n - 1)
    out = {
        "shape_rmse": metrics.shape_rmse(estimate, truth),
        "tw_rmse": metrics.tw_rmse(estimate, truth),
        "area": metrics.area(estimate, truth, periodic=periodic),
        "jerk_ms": metrics.jerk_ms(estimate, dt=dt, periodic=periodic),
        "jerk_peak": metrics.jerk_peak(estimate, dt=dt, periodic=periodic),
        "goal_point_error": float("nan"),
        "jerk_rel_error": float("nan"),
        "jerk_peak_rel_error": float("nan"),
    }
    if smooth_truth:
        try:
            out["jerk_rel_error"] = metrics.jerk_rel_error(estimate, truth, dt=dt, periodic=periodic)
            out["jerk_peak_rel_error"] = metrics.jerk_peak_rel_error(
                estimate, truth, dt=dt, periodic=periodic
            )
        except DataError:  # a truth without jerk (a straight line at constant speed)
            pass
    if goal_times is not None:
        out["goal_point_error"] = metrics.goal_point_error(
            estimate, truth, period=period, goal_times=goal_times, periodic=periodic
        )
    try:
        match = metrics.match_extrema(estimate, truth, period=period, periodic=periodic)
        out["extrema_amplitude_ratio"] = float(np.mean(match.ratio))
        out["extrema_amplitude_error"] = float(np.mean(np.abs(match.ratio - 1.0)))
        out["extrema_timing_ms"] = float(1000.0 * np.mean(np.abs(match.timing_error)))
    except DataError:
        out["extrema_amplitude_ratio"] = out["extrema_amplitude_error"] = out["extrema_timing_ms"] = float(
            "nan"
        )
    return out


def _n_components(keypoint: Any) -> int:
    dp = getattr(keypoint, "dpgmm_", None)
    k = getattr(dp, "n_components", dp)
    if isinstance(k, int | np.integer) and not isinstance(k, bool) and k >= 1:
        return int(k)
    raise DataError(f"cannot read the DPGMM component count from the key-point learner (dpgmm_={dp!r})")


def make_estimators(
    methods: Sequence[str], *, periodic: bool, random_state: int, n_knots: int, n_components: int
) -> dict[str, Any]:
    """The baselines configured like the fitted key-point learner (same knot count, DPGMM component count)."""
    from ictus.baselines import (
        DBAGeneraliser,
        DMPGeneraliser,
        GMRGeneraliser,
        MeanGeneraliser,
        ProMPGeneraliser,
        UniformSplineGeneraliser,
    )

    factories = {
        "uniform_spline": lambda: UniformSplineGeneraliser(n_knots=n_knots, periodic=periodic),
        "gmr": lambda: GMRGeneraliser(
            n_components=n_components, periodic=periodic, random_state=random_state
        ),
        "dba": lambda: DBAGeneraliser(n_knots=n_knots, periodic=periodic),
        "mean": lambda: MeanGeneraliser(periodic=periodic),
        # 20 basis functions per channel (movement_primitives' default is 10; 20 is measured closer on model 1)
        "promp": lambda: ProMPGeneraliser(periodic=periodic),
        # rhythmic for bars; with periodic=False (LASA) the same row is the discrete DMP
        "rhythmic_dmp": lambda: DMPGeneraliser(periodic=periodic),
    }
    return {m: factories[m]() for m in methods if m in factories}


def fit_all(
    gestures: Any, *, methods: Sequence[str] = METHODS, periodic: bool = True, random_state: int = 0
) -> tuple[dict[str, Any], dict[str, float]]:
    """Fit the default key-point learner, the requested variants, then every baseline.

    The baselines take their knot and component counts from the paper's key-point learner (the same DPGMM:
    same seed), fitted for that even when its row is not requested. Returns the fitted gestures by method and
    the wall-clock fit time of each (perf_counter around ``fit``).
    """
    from ictus.baselines import interior_knot_count
    from ictus.learn.generaliser import KeypointGeneraliser

    fitted: dict[str, Any] = {}
    seconds: dict[str, float] = {}
    sizing = None
    for name in (DEFAULT_METHOD, *VARIANTS):
        if name not in methods and not (name == "paper" and sizing is None):
            continue
        if name == DEFAULT_METHOD:
            est = KeypointGeneraliser(periodic=periodic, random_state=random_state)
        else:
            est = make_variant(name, periodic=periodic, random_state=random_state)
        start = time.perf_counter()
        est.fit(gestures)
        if name in methods:
            seconds[name] = time.perf_counter() - start
            fitted[name] = est.gesture_
        if name == "paper":
            sizing = est
    estimators = make_estimators(
        methods,
        periodic=periodic,
        random_state=random_state,
        n_knots=max(1, interior_knot_count(sizing.gesture_)),
        n_components=_n_components(sizing),
    )
    for name, est in estimators.items():
        start = time.perf_counter()
        est.fit(gestures)
        seconds[name] = time.perf_counter() - start
        fitted[name] = est.gesture_
    order = [m for m in methods if m in fitted]
    return {m: fitted[m] for m in order}, {m: seconds[m] for m in order}


def check_methods(methods: Sequence[str]) -> list[str]:
    """``keypoint`` (the default) first, then the requested methods in :data:`ALL_METHODS` order; unknown names
    are an error."""
    bad = [m for m in methods if m not in ALL_METHODS]
    if bad:
        raise ParameterError(f"unknown methods {bad}; choose from {', '.join(ALL_METHODS)}")
    return [DEFAULT_METHOD, *[m for m in ALL_METHODS if m in methods and m != DEFAULT_METHOD]]


def _check_list(values: Iterable[int], name: str, allowed: range | None = None) -> list[int]:
    out = []
    for v in values:
        if (
            isinstance(v, bool)
            or not isinstance(v, int | np.integer)
            or (allowed is not None and v not in allowed)
        ):
            where = f" in {allowed.start}..{allowed.stop - 1}" if allowed is not None else ""
            raise ParameterError(f"{name} must be integers{where}, got {v!r}")
        out.append(int(v))
    if not out:
        raise ParameterError(f"{name} must not be empty")
    return out


def run_benchmark(
    *,
    models: Sequence[int] = (1, 2, 3, 4, 5),
    subjects: Sequence[int] = (1,),
    seeds: int = 3,
    n_bars: int = 40,
    methods: Sequence[str] = METHODS,
    realism: dict[str, Any] | None = None,
    threads: int | None = 1,
    progress: Progress = None,
    executor: Executor | None = None,
) -> BenchmarkResult:
    """Run every method on simulated takes with known templates (issue 4 §3).

    For each model, subject and seed ``0..seeds-1``: :func:`ictus.simulate.simulate` → :func:`ictus.preprocess.
    preprocess` → :func:`fit_all` → :func:`score_trajectory` of each method's position trajectory
    (``gesture.position`` at the truth's sample times) against ``truth.template``'s positions.

    Parameters
    ----------
    models : sequence of int
        Conducting models: 1–5 the 4/4 patterns, 6 the 3/4 and 7 the 2/4 pattern.
    subjects : sequence of int
        Simulated subjects (>= 1).
    seeds : int
        Number of random takes per model and subject.
    n_bars : int
        Bars per take (the paper: 40, 38 kept).
    methods : sequence of str
        Subset of :data:`ALL_METHODS`; ``keypoint`` is always fitted (the baselines take their sizes from it).
    realism : dict, optional
        Overrides of the simulator's realism parameters (e.g. ``{"warp": 0.3}`` for more temporal variation).
    threads : int or None
        BLAS/OpenMP threads while fitting (:func:`thread_limit`; default 1, ``None`` = library default).
    progress : callable, optional
        ``progress("benchmark", done, total)`` after each take.
    executor : callable, optional
        ``executor(fn, cells)`` → the results of ``fn(**cell)`` for each cell, in order (an iterator is fine);
        ``None`` runs the cells here, one after the other. ``ictus benchmark --workers N`` passes a Dask map
        (:func:`ictus.batch.engine.dask_executor`); the results do not depend on it (only ``fit_seconds``).

    Returns
    -------
    BenchmarkResult
    """
    models = _check_list(models, "models", range(1, 8))
    subjects = _check_list(subjects, "subjects", range(1, 1000))
    if isinstance(seeds, bool) or not isinstance(seeds, int | np.integer) or seeds < 1:
        raise ParameterError(f"seeds must be a positive number of takes, got {seeds!r}")
    methods = check_methods(methods)
    cells = [
        {"model": model, "subject": subject, "seed": seed}
        for model in models
        for subject in subjects
        for seed in range(seeds)
    ]
    run = functools.partial(run_cell, n_bars=n_bars, methods=methods, realism=realism, threads=threads)
    results = map(lambda cell: run(**cell), cells) if executor is None else executor(run, cells)
    records: list[dict[str, Any]] = []
    reference: list[dict[str, Any]] = []
    examples: dict[int, Example] = {}
    for done, cell in enumerate(results, 1):  # in the order of ``cells``, whatever ran them
        records.extend(cell.records)
        reference.extend(cell.reference)
        examples.setdefault(cell.example.model, cell.example)
        logger.debug(
            "model %d subject %d seed %d done", cell.example.model, cell.example.subject, cell.example.seed
        )
        if progress is not None:
            progress("benchmark", done, len(cells))
    config = benchmark_config(
        models=models,
        subjects=subjects,
        seeds=seeds,
        n_bars=n_bars,
        methods=methods,
        realism=realism,
        threads=threads,
    )
    return BenchmarkResult(records=records, reference=reference, config=config, examples=examples)


def benchmark_config(
    *,
    models: Sequence[int],
    subjects: Sequence[int],
    seeds: int,
    n_bars: int,
    methods: Sequence[str],
    realism: dict[str, Any] | None,
    threads: int | None,
) -> dict[str, Any]:
    """The ``config`` block of the report (what was run), for :func:`run_benchmark` and batch runs alike."""
    return {
        "kind": "simulated",
        "models": list(models),
        "subjects": list(subjects),
        "seeds": int(seeds),
        "n_bars": int(n_bars),
        "realism": dict(realism or {}),
        "threads": threads,
        "methods": list(methods),
        "default_method": DEFAULT_METHOD,
        "metrics": list(metrics.METRICS),
        "channels": "position",
        "evaluation": "gesture.position at the truth's sample times (recording rate) vs truth.template",
    }


@dataclass(frozen=True)
class CellResult:
    """What one benchmark cell produced: its score records, the truth's own scores and the fitted example."""

    records: list[dict[str, Any]]
    reference: list[dict[str, Any]]
    example: Example


def run_cell(
    *,
    model: int,
    subject: int,
    seed: int,
    n_bars: int = 40,
    methods: Sequence[str] = METHODS,
    realism: dict[str, Any] | None = None,
    threads: int | None = 1,
) -> CellResult:
    """One cell of the benchmark, a pure function of its arguments: simulate → preprocess → fit → score.

    Every method in ``methods`` (already checked by :func:`check_methods`) is scored on the take of ``model``,
    ``subject`` and ``seed``; only the ``fit_seconds`` records depend on the machine. Cells are independent, so
    :func:`run_benchmark` may run them anywhere (``executor``) and still produce the same report.
    """
    from ictus.preprocess import preprocess
    from ictus.simulate import simulate

    sim = simulate(model=model, subject=subject, n_bars=n_bars, random_state=seed, **(realism or {}))
    gestures = preprocess(sim.recording)
    truth = sim.truth
    n_sp = gestures.n_spatial
    truth_pos = np.asarray(truth.template)[:, :n_sp]
    phase = np.asarray(truth.t) / truth.bar_duration
    with thread_limit(threads):
        fitted, seconds = fit_all(gestures, methods=methods, random_state=seed)
    key = {"model": model, "subject": subject, "seed": seed}
    dt = truth.bar_duration / truth_pos.shape[0]
    reference = [
        {**key, "metric": metric, "value": value}
        for metric, value in (
            ("jerk_ms", metrics.jerk_ms(truth_pos, dt=dt)),
            ("jerk_peak", metrics.jerk_peak(truth_pos, dt=dt)),
        )
    ]
    records = []
    for method, gesture in fitted.items():
        est = gesture.position(phase * gesture.period)
        scores = score_trajectory(
            est,
            truth_pos,
            period=truth.bar_duration,
            goal_times=np.asarray(truth.goal_times),
            smooth_truth=True,
        )
        scores["fit_seconds"] = seconds[method]
        for metric in metrics.METRICS:
            records.append({**key, "method": method, "metric": metric, "value": float(scores[metric])})
    example = Example(
        model=model,
        subject=subject,
        seed=seed,
        truth_t=np.asarray(truth.t),
        truth=truth_pos,
        goal_times=np.asarray(truth.goal_times),
        period=float(truth.bar_duration),
        gestures=fitted,
    )
    return CellResult(records=records, reference=reference, example=example)


def aggregate(records: Iterable[dict[str, Any]], *, group: str = "model") -> list[dict[str, Any]]:
    """``mean``, ``std`` (sample, ddof=1; 0 for one value) and ``n`` of the finite values per group/method/metric.

    Groups keep their first-seen order; NaN values (a metric undefined for that run) are left out of ``n``.
    """
    buckets: dict[tuple[Any, str, str], list[float]] = {}
    for r in records:
        buckets.setdefault((r[group], r.get("method", "truth"), r["metric"]), []).append(float(r["value"]))
    rows = []
    for (g, method, metric), values in buckets.items():
        v = np.asarray(values)
        v = v[np.isfinite(v)]
        rows.append(
            {
                group: g,
                "method": method,
                "metric": metric,
                "mean": float(v.mean()) if v.size else None,
                "std": float(v.std(ddof=1)) if v.size > 1 else (0.0 if v.size else None),
                "n": int(v.size),
            }
        )
    return rows


def to_json(result: BenchmarkResult, *, group: str = "model") -> dict[str, Any]:
    """The report document: ``{"results": [...], "reference": [...], "machine": {...}, "config": {...}}``."""
    return {
        "results": aggregate(result.records, group=group),
        "reference": aggregate(result.reference, group=group),
        "machine": machine_info(),
        "config": result.config,
    }
