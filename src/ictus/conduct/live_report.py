"""What a live run measured, and its files: online beat scores against a reference, lock times, goal-point
timing, compute cost and latency, jerk; ``trajectory.csv``, ``beats.txt`` and ``live_report.json``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

TRAJECTORY_CSV = "trajectory.csv"
BEATS_TXT = "beats.txt"
REPORT_JSON = "live_report.json"
#: Reference beats count as locked when this many in a row are each matched by exactly one tracked beat.
LOCK_RUN = 4
#: A tempo change in the reference: consecutive inter-beat intervals differ by more than this ratio.
TEMPO_CHANGE_RATIO = 1.15


def _matched(ref: np.ndarray, est: np.ndarray, i: int) -> bool:
    """Reference beats ``i … i + LOCK_RUN - 1`` are each hit by exactly one tracked beat (CML tolerance)."""
    if i + LOCK_RUN > ref.size or est.size == 0:
        return False
    ibi = np.diff(ref)
    for j in range(i, i + LOCK_RUN):
        period = ibi[min(j, ibi.size - 1)]
        tol = min(0.07, 0.175 * period)
        if np.count_nonzero(np.abs(est - ref[j]) <= tol) != 1:
            return False
    lo, hi = (
        ref[i] - 0.5 * ibi[min(i, ibi.size - 1)],
        ref[i + LOCK_RUN - 1] + 0.5 * ibi[min(i + LOCK_RUN - 2, ibi.size - 1)],
    )
    return np.count_nonzero((est > lo) & (est < hi)) == LOCK_RUN  # no extra (doubled) beats in between


def lock_after(ref: np.ndarray, est: np.ndarray, start: int) -> int | None:
    """Reference beats from index ``start`` until a run of :data:`LOCK_RUN` matched beats begins (None: never)."""
    for i in range(start, ref.size - LOCK_RUN + 1):
        if _matched(ref, est, i):
            return i - start
    return None


def tempo_changes(ref: np.ndarray) -> list[int]:
    """Indices of reference beats where the inter-beat interval jumps by more than :data:`TEMPO_CHANGE_RATIO`."""
    ibi = np.diff(ref)
    if ibi.size < 2:
        return []
    out: list[int] = []
    k = 3  # the tempo must hold: median of the 3 intervals after a beat against the 3 before it
    for j in range(k, ibi.size - k + 1):
        before, after = np.median(ibi[j - k : j]), np.median(ibi[j : j + k])
        ratio = after / before
        if (ratio > TEMPO_CHANGE_RATIO or ratio < 1 / TEMPO_CHANGE_RATIO) and (not out or j - out[-1] > 8):
            out.append(int(j))
    return [j for j in out if j + LOCK_RUN < ref.size]


def live_scores(reference: np.ndarray, beats: np.ndarray, goals: np.ndarray) -> dict[str, Any]:
    """Online scores of a live run against reference beat times (s).

    Parameters
    ----------
    reference : array, shape (n_ref,)
        Annotated beat times (s).
    beats : array, shape (n,)
        Beats as the tracker declared them live (s).
    goals : array, shape (m,)
        Music times (s) at which the hand passed its goal points.

    Returns
    -------
    dict
        ``f_measure``, ``cmlt``, ``amlt`` (mir_eval rules, first 5 s not scored), ``lock_beats`` (the worst of
        the start and every sudden tempo change; ``None`` if it never locked), ``lock_start``,
        ``lock_changes``, ``goal_error_ms_median`` / ``_p95`` (|hand at goal point − nearest annotated beat|
        after lock at the start), ``octave_error``, ``n_beats`` (tracked).
    """
    from ictus.music.evaluate import evaluate_beats, is_octave_error

    ref = np.asarray(reference, dtype=np.float64)
    est = np.asarray(beats, dtype=np.float64)
    scores = evaluate_beats(ref, est) if est.size else {"f_measure": 0.0, "cmlt": 0.0, "amlt": 0.0}
    start = lock_after(ref, est, 0)
    changes = tempo_changes(ref)
    after = [lock_after(ref, est, c) for c in changes]
    locks = [start, *after]
    worst = None if any(v is None for v in locks) else max(locks)
    goal_ms: np.ndarray = np.zeros(0)
    if start is not None and goals.size:
        t_lock = ref[start]
        last = ref[-1] + 0.5 * float(np.diff(ref)[-1]) if ref.size > 1 else ref[-1]
        g = goals[(goals >= t_lock - 0.05) & (goals <= last)]  # not the bar finished after the music
        if g.size:
            nearest = ref[np.clip(np.searchsorted(ref, g), 1, ref.size - 1)]
            before = ref[np.clip(np.searchsorted(ref, g) - 1, 0, ref.size - 1)]
            err = np.where(np.abs(g - nearest) < np.abs(g - before), g - nearest, g - before)
            goal_ms = np.abs(err) * 1000.0
    octave = bool(est.size >= 4 and is_octave_error(ref[ref >= 5.0], est[est >= 5.0]))
    return {
        "f_measure": float(scores["f_measure"]),
        "cmlt": float(scores["cmlt"]),
        "amlt": float(scores["amlt"]),
        "lock_beats": worst,
        "lock_start": start,
        "lock_changes": after,
        "tempo_change_beats": changes,
        "goal_error_ms_median": float(np.median(goal_ms)) if goal_ms.size else None,
        "goal_error_ms_p95": float(np.percentile(goal_ms, 95)) if goal_ms.size else None,
        "octave_error": octave,
        "n_beats": int(est.size),
    }


def cost_scores(block_s, latency_s, jerk_peak: float, block_cpu_s=None) -> dict[str, Any]:
    """Per-block compute time (ms: median, p99, max; wall clock, and the thread's CPU time if given), latency
    (ms: median, p99) and the streamed peak jerk.

    ``block_s``, ``latency_s`` and ``block_cpu_s`` are :class:`~ictus.conduct.live.DurationLog` (what a live
    run keeps) or sequences of seconds.
    """

    def summary(x) -> tuple[float | None, float | None, float | None, int]:
        if hasattr(x, "percentile"):
            if not len(x):
                return None, None, None, 0
            return 1000 * x.percentile(50), 1000 * x.percentile(99), 1000 * x.max, len(x)
        a = np.asarray(x, dtype=np.float64) * 1000.0
        if not a.size:
            return None, None, None, 0
        return float(np.percentile(a, 50)), float(np.percentile(a, 99)), float(a.max()), int(a.size)

    b_med, b_p99, b_max, n_blocks = summary(block_s)
    l_med, l_p99, _, _ = summary(latency_s)
    c_med, c_p99, _, _ = summary(block_cpu_s if block_cpu_s is not None else [])
    return {
        "block_cpu_ms_median": c_med,
        "block_cpu_ms_p99": c_p99,
        "block_ms_median": b_med,
        "block_ms_p99": b_p99,
        "block_ms_max": b_max,
        "latency_ms_median": l_med,
        "latency_ms_p99": l_p99,
        "jerk_peak": float(jerk_peak),
        "n_blocks": n_blocks,
    }


def write_report(path: str | os.PathLike, report: dict[str, Any]) -> Path:
    """``report`` as JSON (schema ``ictus.live_report`` version 1), atomically."""
    from ictus.io.atomic import atomic_open
    from ictus.io.jsonfile import json_default

    doc = {"schema": "ictus.live_report", "version": 1, **report}
    with atomic_open(path, "w") as fh:
        json.dump(doc, fh, indent=1, default=json_default, allow_nan=False)
        fh.write("\n")
    return Path(path)


def write_live_outputs(
    folder: str | os.PathLike, conductor, report: dict[str, Any], *, song: str
) -> list[Path]:
    """``trajectory.csv`` (every tick), ``beats.txt`` (as tracked live) and ``live_report.json`` into ``folder``."""
    from ictus.io.atomic import atomic_open
    from ictus.io.csv_export import trajectory_to_csv

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    n_sp = conductor.gesture.n_spatial
    rows = np.vstack(conductor.ticks) if conductor.ticks else np.zeros((0, 2 + 2 * n_sp))
    channels = conductor.gesture.channels
    written = [trajectory_to_csv(folder / TRAJECTORY_CSV, rows[:, 0], rows[:, 1 : 1 + 2 * n_sp], channels)]
    with atomic_open(folder / BEATS_TXT, "w") as fh:
        fh.write(f"# beats tracked live by ictus live for {song}; columns: time_s beat_in_bar\n")
        for b in conductor.tracker.state.beats:
            fh.write(f"{b.time:.6f}\t{b.beat_in_bar}\n")
    written.append(folder / BEATS_TXT)
    written.append(write_report(folder / REPORT_JSON, report))
    return written
