"""Multivariate dynamic time warping (paper §3.4, Eq. 5) and warping of cycles onto a reference.

The accumulated-cost matrix comes from dtaidistance's C code; the path is traced back here (see ``docs/method.md``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ictus._validate import as_float_array, positive_int
from ictus.errors import DataError, ParameterError

__all__ = [
    "dtw_brute_force",
    "dtw_path",
    "feature_weights",
    "mean_path_time",
    "retime",
    "warp_to_reference",
    "warping_paths",
]


def _check_pair(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    x = as_float_array(x, "x")
    y = as_float_array(y, "y")
    if x.ndim == 1:
        x = x[:, None]
    if y.ndim == 1:
        y = y[:, None]
    if x.ndim != 2 or y.ndim != 2:
        raise DataError(f"x and y must be (n, d) arrays, got shapes {x.shape} and {y.shape}")
    if x.shape[1] != y.shape[1]:
        raise DataError(f"x and y must have the same number of channels, got {x.shape[1]} and {y.shape[1]}")
    # writable C-ordered copies: dtaidistance's C code refuses read-only buffers (Gestures data are read-only)
    return np.array(x, order="C"), np.array(y, order="C")


def _check_options(window: int | None, slope: float | None, n: int, m: int) -> tuple[int, float]:
    if window is None:
        band = 0  # dtaidistance: 0 means no band
    else:
        if isinstance(window, bool) or not isinstance(window, int | np.integer) or window < 0:
            raise ParameterError(f"window must be a non-negative integer number of samples, got {window!r}")
        # dtaidistance allows |i - j| < band + |n - m|; a band wider than both sequences constrains nothing and
        # is clamped (dtaidistance's C settings overflow beyond a ssize_t)
        band = min(int(window), max(n, m)) + 1
    if slope is None:
        penalty = 0.0
    else:
        penalty = float(slope)
        if not np.isfinite(penalty) or penalty < 0:
            raise ParameterError(f"slope (non-diagonal step penalty) must be >= 0, got {slope!r}")
    return band, penalty


def warping_paths(
    x: np.ndarray, y: np.ndarray, *, window: int | None = None, slope: float | None = None
) -> np.ndarray:
    """Accumulated-cost matrix of the DTW of ``x`` onto ``y`` (dtaidistance C, Euclidean local distance).

    Parameters
    ----------
    x : array, shape (n, d)
    y : array, shape (m, d)
    window, slope
        As in :func:`dtw_path`.

    Returns
    -------
    acc : array, shape (n + 1, m + 1)
        ``acc[i + 1, j + 1]`` is the cheapest cost of aligning ``x[:i+1]`` with ``y[:j+1]``; row and column 0
        are the boundary (0 at the origin, inf elsewhere).
    """
    from dtaidistance import dtw_ndim

    x, y = _check_pair(x, y)
    band, penalty = _check_options(window, slope, len(x), len(y))
    if (
        not band
    ):  # no band: the compiled matrix, equal to dtaidistance's to the bit (tests), without its wrapper
        from ictus.learn._kernels import dtw_cost

        return dtw_cost(x, y, penalty)
    _, acc = dtw_ndim.warping_paths(
        x, y, use_c=True, inner_dist="euclidean", window=band or None, penalty=penalty or None
    )
    return acc


def _backtrack(acc: np.ndarray, penalty: float) -> np.ndarray:
    # a plain loop over at most n + m steps: element access through .item is ~100 ns, cheaper than any
    # vectorised alternative for a path that must be traced sequentially
    i, j = acc.shape[0] - 1, acc.shape[1] - 1
    item = acc.item
    path = [(i - 1, j - 1)]
    while i > 1 or j > 1:
        if i == 1:
            j -= 1
        elif j == 1:
            i -= 1
        else:
            diag = item(i - 1, j - 1)
            up = item(i - 1, j) + penalty
            left = item(i, j - 1) + penalty
            if diag <= up and diag <= left:
                i -= 1
                j -= 1
            elif up <= left:
                i -= 1
            else:
                j -= 1
        path.append((i - 1, j - 1))
    return np.array(path[::-1], dtype=np.int64)


def dtw_path(
    x: np.ndarray, y: np.ndarray, *, window: int | None = None, slope: float | None = None
) -> tuple[np.ndarray, float]:
    """Optimal DTW alignment of two multivariate series with the Euclidean local distance (paper Eq. 5).

    The cost of a path ``P`` is ``sum_{(i, j) in P} ||x[i] - y[j]||_2 + slope * (number of non-diagonal steps)``;
    steps are (1, 1), (1, 0) and (0, 1); the path runs from (0, 0) to (n - 1, m - 1).

    Parameters
    ----------
    x : array, shape (n, d)
        Series to warp (e.g. one cycle).
    y : array, shape (m, d)
        Series to warp onto (e.g. the reference).
    window : int, optional
        Sakoe–Chiba band in samples: the path keeps ``-window - max(0, n - m) <= j - i <= window + max(0, m - n)``
        (dtaidistance's band). ``None`` = no band.
    slope : float, optional
        Penalty added to every horizontal or vertical step, in units of the local distance: a soft
        shape-preserving (slope) constraint that discourages long runs of one-sided warping. ``None`` = 0.

    Returns
    -------
    path : array of int, shape (n_steps, 2)
        Index pairs ``(i, j)``, monotone in both columns.
    cost : float
        Total path cost as defined above.

    Raises
    ------
    DataError
        Wrong shapes, channel mismatch, NaN.
    ParameterError
        Negative window or slope.

    Examples
    --------
    >>> import numpy as np
    >>> path, cost = dtw_path(np.array([[0.0], [1.0], [2.0]]), np.array([[0.0], [2.0]]))
    >>> path.tolist(), round(cost, 6)
    ([[0, 0], [1, 0], [2, 1]], 1.0)
    """
    x, y = _check_pair(x, y)
    _, penalty = _check_options(window, slope, len(x), len(y))
    from ictus.learn._kernels import backtrack

    acc = warping_paths(x, y, window=window, slope=slope)
    cost = float(acc[-1, -1])
    if not np.isfinite(cost):
        raise ParameterError(f"no warping path fits in window={window} for lengths {len(x)} and {len(y)}")
    # the compiled backtrack (same rule as _backtrack, which dtw_brute_force uses: the tests compare the two)
    return backtrack(np.ascontiguousarray(acc, dtype=np.float64), penalty), cost


def dtw_brute_force(
    x: np.ndarray, y: np.ndarray, *, window: int | None = None, slope: float | None = None
) -> tuple[np.ndarray, float]:
    """Textbook O(n m) dynamic programme in pure Python, the reference for :func:`dtw_path` in the tests.

    Same definition, parameters and return values as :func:`dtw_path`; slow, use only on small inputs.
    """
    x, y = _check_pair(x, y)
    _, penalty = _check_options(window, slope, len(x), len(y))
    n, m = len(x), len(y)
    lo = -np.inf if window is None else -(window + max(0, n - m))
    hi = np.inf if window is None else window + max(0, m - n)
    acc = np.full((n + 1, m + 1), np.inf)
    acc[0, 0] = 0.0
    for i in range(n):
        for j in range(m):
            if not lo <= j - i <= hi:
                continue
            d = float(np.sqrt(np.sum((x[i] - y[j]) ** 2)))
            acc[i + 1, j + 1] = d + min(acc[i, j], acc[i, j + 1] + penalty, acc[i + 1, j] + penalty)
    return _backtrack(acc, penalty), float(acc[-1, -1])


def feature_weights(cycles: np.ndarray, n_spatial: int) -> np.ndarray:
    """Per-channel weights that give positions and velocities equal say in the DTW's local distance.

    The gestures carry positions (metres) and velocities (metres per second) side by side; unweighted, the
    Euclidean distance is ruled by whichever group has the larger numbers, and which one that is depends on the
    units, the tempo and the pattern's size (on the simulator at 120 BPM the velocities' variance is ~20 times the
    positions'). Each group is divided by the root of its summed variance over every sample of every cycle, so
    both groups have unit total variance; within a group every channel gets the same weight, so the geometry
    (and a rotation of the pattern in its plane) is left as it is.

    Parameters
    ----------
    cycles : array, shape (n_cycles, n, d)
        The cycles to align (positions first, then velocities).
    n_spatial : int
        How many leading channels are positions (the rest are velocities; none is fine).

    Returns
    -------
    array, shape (d,)
        Weights to multiply the channels by before the distance (1 for a group with no variance).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> x = np.concatenate([rng.normal(0, 0.1, (5, 50, 2)), rng.normal(0, 2.0, (5, 50, 2))], axis=2)
    >>> w = feature_weights(x, 2)
    >>> [round(float(np.sum((x * w)[..., g].var(axis=(0, 1)))), 2) for g in (slice(0, 2), slice(2, 4))]
    [1.0, 1.0]
    """
    cycles = as_float_array(cycles, "cycles", ndim=3)
    n_spatial = positive_int(n_spatial, "n_spatial")
    if n_spatial > cycles.shape[2]:
        raise DataError(f"n_spatial={n_spatial} but the cycles have {cycles.shape[2]} channels")
    variance = cycles.reshape(-1, cycles.shape[2]).var(axis=0)
    weights = np.ones(cycles.shape[2])
    for group in (slice(0, n_spatial), slice(n_spatial, cycles.shape[2])):
        total = float(variance[group].sum())
        if total > 0:
            weights[group] = 1.0 / np.sqrt(total)
    return weights


def warp_to_reference(
    cycles: np.ndarray,
    reference: np.ndarray,
    *,
    window: int | None = None,
    slope: float | None = None,
    weights: np.ndarray | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> tuple[np.ndarray, list[np.ndarray]]:
    """Warp every cycle onto the reference's time axis by DTW (paper §3.4).

    Rule: after aligning cycle ``c`` to the reference, ``warped[c, j]`` is the **mean of the cycle samples
    mapped to reference index** ``j`` by the path (every ``j`` gets at least one sample, so the result has the
    reference's length and no gaps; where the cycle is stretched one sample is repeated, where it is
    compressed several are averaged).

    Parameters
    ----------
    cycles : array, shape (n_cycles, n, d)
    reference : array, shape (m, d)
    window, slope
        As in :func:`dtw_path` (``slope`` in units of the weighted distance).
    weights : array, shape (d,), optional
        Channel weights of the local distance (e.g. :func:`feature_weights`): the paths are those of the
        weighted cycles and reference; the warped cycles are returned in their own units. ``None``: unweighted.
    progress : callable, optional
        ``progress(description, completed, total)`` after each cycle.

    Returns
    -------
    warped : array, shape (n_cycles, m, d)
        Cycles on the reference time axis.
    paths : list of arrays of int, shape (n_steps, 2)
        The DTW path of every cycle (cycle index, reference index).
    """
    cycles = as_float_array(cycles, "cycles", ndim=3)
    reference = as_float_array(reference, "reference", ndim=2)
    if cycles.shape[2] != reference.shape[1]:
        raise DataError(f"cycles have {cycles.shape[2]} channels but the reference has {reference.shape[1]}")
    if weights is not None:
        w = as_float_array(weights, "weights", shape=(cycles.shape[2],))
        if not (w > 0).all():
            raise ParameterError("DTW channel weights must be positive")
        # the warped cycles are averages of cycle samples, linear in them: warp the weighted ones, unweight
        warped, paths = warp_to_reference(
            cycles * w, reference * w, window=window, slope=slope, progress=progress
        )
        return warped / w, paths
    m = reference.shape[0]
    band, penalty = _check_options(window, slope, cycles.shape[1], m)
    if not band:  # one compiled pass over every cycle: the same paths and averages as the loop below (tests)
        from ictus.learn._kernels import dtw_warp

        warped, padded, lengths, cost = dtw_warp(
            np.ascontiguousarray(cycles), np.ascontiguousarray(reference), penalty
        )
        if not np.isfinite(cost).all():
            raise ParameterError(f"no warping path fits for lengths {cycles.shape[1]} and {m}")
        if progress is not None:
            progress("DTW", cycles.shape[0], cycles.shape[0])
        return warped, [padded[c, :k] for c, k in enumerate(lengths)]
    warped = np.empty((cycles.shape[0], m, cycles.shape[2]))
    counts = np.empty(m)
    paths = []
    for c, cycle in enumerate(cycles):
        path, _ = dtw_path(cycle, reference, window=window, slope=slope)
        sums = np.zeros((m, cycles.shape[2]))
        np.add.at(sums, path[:, 1], cycle[path[:, 0]])
        counts[:] = np.bincount(path[:, 1], minlength=m)
        warped[c] = sums / counts[:, None]
        paths.append(path)
        if progress is not None:
            progress("DTW", c + 1, cycles.shape[0])
    return warped, paths


def mean_path_time(
    paths: list[np.ndarray], n_reference: int, *, bias_harmonics: int | None = None
) -> np.ndarray:
    """Mean cycle time of every reference sample over the DTW paths, shape (n_reference,), in samples.

    For each path, reference index ``j`` is matched to the mean of the cycle indices the path pairs with it;
    averaging that over cycles gives the population's own timing of each reference sample (non-decreasing,
    as an average of monotone maps).

    That is the mean of the cycles' *inverse* warps, which is not the inverse of their mean warp: with cycle
    warps ``w_c(t) = t + e_c(t)``, ``mean_c w_c^{-1} = w̄^{-1} + ½ d/dφ var_c(e_c) + O(e³)`` (Jensen; on the
    simulator's warps ``a T sin(2πu)/(2π)`` up to ~0.4 samples). With ``bias_harmonics`` that second-order
    term is removed: ``m(j) − ½ V'(j) / m'(j)``, with ``m`` the mean above and ``V`` the variance over cycles
    of their times of reference sample ``j`` kept to its first ``bias_harmonics`` harmonics over the span
    (the DTW's local alignment noise varies sample by sample and is not a warp; ``docs/method.md``); the
    result is clipped to ``[0, n_reference - 1]`` and kept non-decreasing.

    Parameters
    ----------
    paths : list of arrays of int, shape (n_steps, 2)
        DTW paths (cycle index, reference index), as :func:`warp_to_reference` returns them.
    n_reference : int
        Samples of the reference.
    bias_harmonics : int or None
        None (default): the plain mean. An integer >= 1: the Jensen-corrected mean, the variance smoothed
        to this many harmonics of the span.

    Returns
    -------
    array, shape (n_reference,)
        Cycle time of every reference sample, in samples.

    Examples
    --------
    >>> identity = np.column_stack([np.arange(5), np.arange(5)])
    >>> mean_path_time([identity, identity], 5).tolist()
    [0.0, 1.0, 2.0, 3.0, 4.0]
    >>> mean_path_time([identity, identity], 5, bias_harmonics=2).tolist()  # no spread: nothing to correct
    [0.0, 1.0, 2.0, 3.0, 4.0]
    """
    if not paths:
        raise DataError("need at least one DTW path")
    if bias_harmonics is not None:
        bias_harmonics = positive_int(bias_harmonics, "bias_harmonics")
    correct = bias_harmonics is not None and n_reference >= 3
    total = np.zeros(n_reference)
    total_sq = np.zeros(n_reference) if correct else None
    for path in paths:
        counts = np.bincount(path[:, 1], minlength=n_reference)
        time_j = np.bincount(path[:, 1], weights=path[:, 0], minlength=n_reference) / counts
        total += time_j
        if total_sq is not None:
            total_sq += time_j**2
    mean = total / len(paths)
    if total_sq is None:
        return mean
    # variance over cycles; streaming sums keep memory flat in the number of cycles (10,000-bar takes)
    spectrum = np.fft.rfft(np.maximum(total_sq / len(paths) - mean**2, 0.0))
    spectrum[bias_harmonics + 1 :] = 0.0
    variance = np.fft.irfft(spectrum, n=n_reference)  # [samples²]
    # m' floored at 0.2: where the mean timing all but stops, the correction must not blow up
    corrected = mean - 0.5 * np.gradient(variance) / np.maximum(np.gradient(mean), 0.2)
    return np.maximum.accumulate(np.clip(corrected, 0.0, n_reference - 1.0))


def retime(warped: np.ndarray, mean_time: np.ndarray) -> np.ndarray:
    """Move warped cycles from the reference's timing to the population's mean timing.

    ``out[c, n] = warped[c, j(n)]`` with ``j`` the inverse of :func:`mean_path_time` (linear interpolation):
    the shape is the DTW-aligned one, the timing the average of all cycles instead of the reference's own.
    This removes the single reference cycle's timing bias between key points (an ictus addition to the paper,
    ``docs/method.md``).

    Parameters
    ----------
    warped : array, shape (n_cycles, m, d)
    mean_time : array, shape (m,)
        Non-decreasing, in samples.

    Returns
    -------
    retimed : array, shape (n_cycles, m, d)
    """
    warped = as_float_array(warped, "warped", ndim=3)
    mean_time = as_float_array(mean_time, "mean_time", shape=(warped.shape[1],))
    if (np.diff(mean_time) < 0).any():
        raise DataError("mean_time must be non-decreasing")
    grid = np.arange(warped.shape[1], dtype=np.float64)
    j = np.interp(grid, mean_time, grid)
    lo = np.clip(np.floor(j).astype(np.int64), 0, grid.size - 1)
    hi = np.minimum(lo + 1, grid.size - 1)
    frac = (j - lo)[None, :, None]
    return warped[:, lo] * (1 - frac) + warped[:, hi] * frac
