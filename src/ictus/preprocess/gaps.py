"""Marker drop-outs: fill short NaN gaps by cubic interpolation, report the long ones.

A gap of ``k`` missing frames lasts ``k / sample_rate`` seconds; gaps at the very start or end of a take are
never filled (nothing to interpolate from).
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline

from ictus._validate import as_float_array, positive_float
from ictus.errors import DataError, ParameterError


def nan_runs(missing: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Runs of True in a 1-D boolean array: ``(starts, stops)`` with ``missing[starts[i]:stops[i]]`` all True."""
    padded = np.concatenate([[False], np.asarray(missing, dtype=bool), [False]])
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    return edges[0::2], edges[1::2]


def fill_gaps(x: np.ndarray, *, sample_rate: float, max_gap: float = 0.2) -> tuple[np.ndarray, np.ndarray]:
    """Fill every NaN gap of at most ``max_gap`` seconds, column by column, with a cubic spline.

    Parameters
    ----------
    x : array, shape (n_frames, ...)
        Signal with NaN drop-outs (time on axis 0), e.g. markers (n_frames, n_markers, 3), metres.
    sample_rate : float
        Hz.
    max_gap : float
        Longest gap filled, seconds (0 fills nothing).

    Returns
    -------
    filled : array, same shape as ``x``
        Short gaps interpolated through the valid samples (not-a-knot cubic spline of the whole column).
    unfilled : array of bool, shape (n_frames,)
        Frames where some value is still NaN (long gaps, gaps touching either end, all-NaN columns).

    Raises
    ------
    DataError
        ``x`` has infinite values or fewer than 4 valid samples in a column that has gaps to fill.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.arange(10.0); x[4:6] = np.nan
    >>> filled, unfilled = fill_gaps(x, sample_rate=10.0, max_gap=0.2)
    >>> filled[4:6].tolist(), bool(unfilled.any())
    ([4.0, 5.0], False)
    """
    fs = positive_float(sample_rate, "sample_rate")
    max_gap = float(max_gap)
    if not np.isfinite(max_gap) or max_gap < 0:
        raise ParameterError(f"max_gap must be >= 0 seconds, got {max_gap!r}")
    x = as_float_array(x, "signal with gaps", allow_nan=True)
    flat = x.reshape(x.shape[0], -1).copy()
    n = flat.shape[0]
    t = np.arange(n) / fs
    max_frames = int(np.floor(max_gap * fs + 1e-9))
    for col in np.flatnonzero(np.isnan(flat).any(axis=0)):
        missing = np.isnan(flat[:, col])
        starts, stops = nan_runs(missing)
        short = (stops - starts <= max_frames) & (starts > 0) & (stops < n)
        if not short.any():
            continue
        valid = ~missing
        if valid.sum() < 4:
            raise DataError(f"column {col} has only {int(valid.sum())} valid samples; cannot fill its gaps")
        # frames of the short runs, without a per-frame Python loop
        lengths = stops[short] - starts[short]
        idx = np.repeat(starts[short] - np.cumsum(np.r_[0, lengths[:-1]]), lengths) + np.arange(lengths.sum())
        flat[idx, col] = CubicSpline(t[valid], flat[valid, col])(t[idx])
    filled = flat.reshape(x.shape)
    unfilled = np.isnan(flat).any(axis=1)
    return filled, unfilled
