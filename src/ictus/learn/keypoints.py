"""Key points from Viterbi paths, the time vector, the time-stretched reference and the DTW key points (§3.3–3.4).

Left-to-right state paths are monotone, so a cycle's key points are the cumulative state occupancies: the first
sample of each state after the first.
"""

from __future__ import annotations

import numpy as np

from ictus._validate import as_float_array, positive_int
from ictus.errors import DataError

__all__ = [
    "dtw_keypoints",
    "state_boundaries",
    "state_durations",
    "stretch_reference",
    "time_vector",
]


def state_durations(states: np.ndarray, n_states: int) -> np.ndarray:
    """Samples spent in every state by every cycle, shape (n_cycles, n_states) (0 for a skipped state).

    Parameters
    ----------
    states : array of int, shape (n_cycles, T)
        Viterbi paths.
    n_states : int
    """
    states = np.asarray(states)
    if states.ndim != 2 or not np.issubdtype(states.dtype, np.integer):
        raise DataError(f"states must be a 2-D integer array, got shape {states.shape} dtype {states.dtype}")
    k = positive_int(n_states, "n_states")
    if states.size and (states.min() < 0 or states.max() >= k):
        raise DataError(f"states must lie in [0, {k}), got [{states.min()}, {states.max()}]")
    if (np.diff(states, axis=1) < 0).any():
        raise DataError("states must be non-decreasing along each cycle (a left-to-right path)")
    offsets = states + k * np.arange(states.shape[0])[:, None]
    return np.bincount(offsets.ravel(), minlength=k * states.shape[0]).reshape(states.shape[0], k)


def state_boundaries(states: np.ndarray, n_states: int) -> np.ndarray:
    """HMM key points: the sample index where each state ``1 … K-1`` begins, shape (n_cycles, K - 1).

    A skipped state begins where the next one does (zero duration); a state never reached begins at ``T``.
    """
    return np.cumsum(state_durations(states, n_states), axis=1)[:, :-1]


def time_vector(states: np.ndarray, n_states: int, sample_period: float) -> np.ndarray:
    """Mean state durations over all cycles, cumulated over one bar (paper §3.4, step 1).

    Parameters
    ----------
    states : array of int, shape (n_cycles, T)
    n_states : int
    sample_period : float
        Seconds per sample.

    Returns
    -------
    markers : array, shape (n_states - 1,)
        Time (s) of every state transition inside the bar; ``markers[-1] < T * sample_period``.
    """
    mean = state_durations(states, n_states).mean(axis=0)  # [samples]
    return np.cumsum(mean)[:-1] * sample_period


def stretch_reference(
    cycle: np.ndarray, boundaries: np.ndarray, markers: np.ndarray, *, periodic: bool = True
) -> np.ndarray:
    """Time-stretch one cycle piecewise linearly so its key points land on the time vector (§3.4, step 2).

    Output sample ``n`` (in samples from the bar line) is read from the cycle at source time ``f(n)``, where
    ``f`` is the piecewise-linear map sending ``[0, markers…, T]`` onto ``[0, boundaries…, T]``; the cycle is
    read by linear interpolation, wrapping to its first sample after the last one when ``periodic``.

    Parameters
    ----------
    cycle : array, shape (T, d)
    boundaries : array, shape (K - 1,)
        The cycle's key points in samples (:func:`state_boundaries`).
    markers : array, shape (K - 1,)
        The time vector in samples (not seconds).
    periodic : bool

    Returns
    -------
    reference : array, shape (T, d)
    """
    cycle = as_float_array(cycle, "cycle", ndim=2)
    n_t = cycle.shape[0]
    b = as_float_array(boundaries, "boundaries", ndim=1, allow_empty=True)
    m = as_float_array(markers, "markers", ndim=1, allow_empty=True)
    if b.shape != m.shape:
        raise DataError(f"boundaries and markers must have the same length, got {b.size} and {m.size}")
    target = np.r_[0.0, m, n_t]
    source = np.r_[0.0, b, n_t]
    if (np.diff(target) < 0).any() or (np.diff(source) < 0).any():
        raise DataError("key points and time vector must be non-decreasing")
    src = np.interp(np.arange(n_t, dtype=np.float64), target, source)
    if periodic:
        xp = np.arange(n_t + 1, dtype=np.float64)
        fp = np.vstack([cycle, cycle[:1]])
    else:
        xp = np.arange(n_t, dtype=np.float64)
        fp = cycle
    return np.stack([np.interp(src, xp, fp[:, j]) for j in range(cycle.shape[1])], axis=1)


def dtw_keypoints(warped: np.ndarray, markers: np.ndarray) -> np.ndarray:
    """Values of the warped cycles at the time vector, by linear interpolation (§3.4, step 4).

    Parameters
    ----------
    warped : array, shape (n_cycles, T, d)
    markers : array, shape (K - 1,)
        Time vector in samples.

    Returns
    -------
    keypoints : array, shape (n_cycles, K - 1, d)
    """
    warped = as_float_array(warped, "warped", ndim=3)
    m = as_float_array(markers, "markers", ndim=1, allow_empty=True)
    n_t = warped.shape[1]
    lo = np.clip(np.floor(m).astype(np.int64), 0, n_t - 1)
    hi = np.minimum(lo + 1, n_t - 1)
    frac = (m - lo)[None, :, None]
    return warped[:, lo] * (1 - frac) + warped[:, hi] * frac
