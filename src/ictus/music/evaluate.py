"""Score estimated beats against reference beats with mir_eval's beat metrics (the MIREX definitions).

Both lists are trimmed with ``mir_eval.beat.trim_beats`` (beats before 5 s are dropped) exactly as
``mir_eval.beat.evaluate`` does, so the numbers match mir_eval's own.
"""

from __future__ import annotations

import warnings

import numpy as np

from ictus._validate import as_float_array
from ictus.errors import DataError, ParameterError

#: Keys of :func:`evaluate_beats`'s result, in display order, with mir_eval's long names.
METRIC_NAMES = {
    "f_measure": "F-measure",
    "cemgil": "Cemgil",
    "cemgil_best": "Cemgil Best Metric Level",
    "goto": "Goto",
    "p_score": "P-score",
    "cmlc": "Correct Metric Level Continuous",
    "cmlt": "Correct Metric Level Total",
    "amlc": "Any Metric Level Continuous",
    "amlt": "Any Metric Level Total",
    "information_gain": "Information gain",
}


#: Closest two beats may be in a beat list (s): 1200 BPM, 20 beats a second.
MIN_BEAT_INTERVAL_S = 0.05
#: Latest beat time accepted (s): mir_eval's own sanity limit, 30 000 s.
MAX_TIME_S = 30_000.0


def _times(value, name: str) -> np.ndarray:
    if hasattr(value, "times") and not isinstance(value, np.ndarray):
        value = value.times
    arr = as_float_array(value, name, ndim=1, allow_empty=True)
    if arr.size > 1 and (np.diff(arr) <= 0).any():
        raise DataError(f"{name} must be strictly increasing beat times in seconds")
    if (arr < 0).any():
        raise DataError(f"{name} contains negative times; beat times are seconds from the start")
    if arr.size > 1 and np.diff(arr).min() < MIN_BEAT_INTERVAL_S:
        i = int(np.argmin(np.diff(arr)))
        raise DataError(
            f"{name}: beats {i + 1} and {i + 2} are {np.diff(arr)[i] * 1e3:.3g} ms apart (at most 1200 BPM is "
            f"plausible, {MIN_BEAT_INTERVAL_S * 1e3:g} ms); are the times in seconds?"
        )
    if arr.size and arr[-1] > MAX_TIME_S:
        raise DataError(
            f"{name} reach {arr[-1]:.6g} s, beyond {MAX_TIME_S:g} s; give times in seconds (not ms or µs)"
        )
    return arr


def check_reference(times, duration: float, *, source: str = "reference") -> np.ndarray:
    """Reference beat times (s) that belong to a piece of ``duration`` seconds, or a DataError saying why not.

    Refused: beats closer than :data:`MIN_BEAT_INTERVAL_S`, any beat more than 1 s after the end (a file of
    another piece, or in milliseconds), fewer than 2 beats inside the piece.
    """
    arr = _times(times, source)
    if arr.size and arr[-1] > duration + 1.0:
        step = float(np.median(np.diff(arr))) / 1000.0 if arr.size > 1 else 0.0
        hint = (
            "; are the times in milliseconds?"
            if 0.15 <= step <= 2.0
            else "; is it the beat file of another piece?"
        )
        where = "all lie" if arr[0] > duration else "reach"
        raise DataError(
            f"{source}: the beats {where} beyond the end of the audio ({arr[-1]:.6g} s > {duration:.2f} s){hint}"
        )
    if arr.size < 2:
        raise DataError(f"{source} holds {arr.size} beat(s); scoring needs at least 2")
    return arr


def _p_score(ref: np.ndarray, est: np.ndarray, threshold: float = 0.2) -> float:
    """mir_eval's P-score without its O(n²) full correlation of 100 Hz impulse trains.

    mir_eval correlates the two impulse trains fully and sums the lags within ±``threshold`` × median
    reference interval; that sum is the number of (reference, estimate) impulse pairs at most that many
    10 ms steps apart, which is counted here directly (identical integers, so identical scores).
    """
    if ref.size <= 1 or est.size <= 1:
        return 0.0
    offset = min(est.min(), ref.min())
    ref_idx = np.unique(np.ceil((ref - offset) * 100).astype(np.int64))
    est_idx = np.unique(np.ceil((est - offset) * 100).astype(np.int64))
    win = int(np.round(threshold * np.median(np.diff(ref_idx))))
    pairs = np.searchsorted(ref_idx, est_idx + win, side="right") - np.searchsorted(
        ref_idx, est_idx - win, side="left"
    )
    return float(pairs.sum()) / max(est.size, ref.size)


def evaluate_beats(reference_times, estimated_times, *, min_beat_time: float = 5.0) -> dict[str, float]:
    """Compute mir_eval's beat metrics.

    Parameters
    ----------
    reference_times, estimated_times : array, shape (n_ref,) and (n_est,), or Beats
        Beat times in seconds, strictly increasing.
    min_beat_time : float
        Beats before this time (s) are ignored in both lists (mir_eval's ``trim_beats``; default 5 s).

    Returns
    -------
    dict
        ``f_measure`` (70 ms window), ``cemgil`` and ``cemgil_best`` (40 ms Gaussian), ``goto``, ``p_score``,
        ``cmlc``, ``cmlt``, ``amlc``, ``amlt`` (continuity, 17.5 % tolerance) and ``information_gain``
        (bits, 41 bins), all floats (P-score is counted directly instead of by mir_eval's full correlation,
        with identical results, about 1000× faster on long lists); the keys' mir_eval names are in :data:`METRIC_NAMES`.
        Empty lists (after trimming) score 0.

    Raises
    ------
    DataError
        If a list is not 1-D, finite, non-negative and strictly increasing.

    Examples
    --------
    >>> import numpy as np
    >>> ref = np.arange(0, 30, 0.5)
    >>> round(evaluate_beats(ref, ref + 0.01)["f_measure"], 3)
    1.0
    """
    import mir_eval

    if not np.isfinite(min_beat_time) or min_beat_time < 0:
        raise ParameterError(f"min_beat_time must be a non-negative number of seconds, got {min_beat_time!r}")
    ref = mir_eval.beat.trim_beats(
        _times(reference_times, "reference beat times"), min_beat_time=min_beat_time
    )
    est = mir_eval.beat.trim_beats(
        _times(estimated_times, "estimated beat times"), min_beat_time=min_beat_time
    )
    if ref.size == 0 or est.size == 0:
        return dict.fromkeys(METRIC_NAMES, 0.0)
    with warnings.catch_warnings():
        # mir_eval warns (then returns 0) on degenerate input such as a single beat; the zeros are the answer.
        warnings.simplefilter("ignore", UserWarning)
        # … and its Goto score takes numpy means of empty slices on very short lists (a few downbeats)
        warnings.simplefilter("ignore", RuntimeWarning)
        cemgil, cemgil_best = mir_eval.beat.cemgil(ref, est)
        cmlc, cmlt, amlc, amlt = mir_eval.beat.continuity(ref, est)
        scores = {
            "f_measure": mir_eval.beat.f_measure(ref, est),
            "cemgil": cemgil,
            "cemgil_best": cemgil_best,
            "goto": mir_eval.beat.goto(ref, est),
            "p_score": _p_score(ref, est),
            "cmlc": cmlc,
            "cmlt": cmlt,
            "amlc": amlc,
            "amlt": amlt,
            "information_gain": mir_eval.beat.information_gain(ref, est),
        }
    return {key: float(value) for key, value in scores.items()}


def octave_ratio(reference_times, estimated_times) -> float:
    """Ratio of median estimated tempo to median reference tempo (2 = double-tempo octave error).

    Parameters
    ----------
    reference_times, estimated_times : array, shape (n,), or Beats
        Beat times in seconds (at least two each).

    Returns
    -------
    float
        ``median(diff(ref)) / median(diff(est))``; NaN if either list has fewer than two beats.
    """
    ref = _times(reference_times, "reference beat times")
    est = _times(estimated_times, "estimated beat times")
    if ref.size < 2 or est.size < 2:
        return float("nan")
    return float(np.median(np.diff(ref)) / np.median(np.diff(est)))


def is_octave_error(reference_times, estimated_times, *, tolerance: float = 0.08) -> bool:
    """True if the estimated tempo is about 2×, 3×, ½ or ⅓ of the reference (within ``tolerance``, relative)."""
    ratio = octave_ratio(reference_times, estimated_times)
    if not np.isfinite(ratio):
        return False
    return any(abs(ratio / r - 1.0) <= tolerance for r in (2.0, 3.0, 0.5, 1.0 / 3.0, 1.5, 2.0 / 3.0))
