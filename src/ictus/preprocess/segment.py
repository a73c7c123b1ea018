"""Bar segmentation (paper §3.2): cut a continuous signal at the bar lines and resample every bar to n samples.

Works with any (non-integer) number of frames per bar: samples are read off a cubic interpolant of the frames.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import make_interp_spline

from ictus._validate import as_float_array, positive_float, positive_int, strictly_increasing
from ictus.errors import DataError


def bar_lines(beat_times: np.ndarray, meter: int) -> np.ndarray:
    """Downbeats that start or end a whole bar: every ``meter``-th beat, shape (n_bars + 1,), seconds.

    Raises
    ------
    DataError
        Beat times not strictly increasing, or fewer than 3 whole bars.
    """
    beats = as_float_array(beat_times, "beat_times", ndim=1)
    strictly_increasing(beats, "beat_times")
    meter = positive_int(meter, "meter")
    n_bars = (beats.size - 1) // meter
    if n_bars < 3:
        raise DataError(
            f"need at least 3 whole bars ({3 * meter + 1} beats at meter {meter}), got {beats.size} beats"
        )
    return beats[: n_bars * meter + 1 : meter]


def bar_sample_times(lines: np.ndarray, n_samples: int) -> np.ndarray:
    """Sample instants of every bar: ``lines[m] + n (lines[m+1] - lines[m]) / n_samples``, shape (n_bars, n_samples)."""
    frac = np.arange(n_samples) / n_samples
    return lines[:-1, None] + frac[None, :] * np.diff(lines)[:, None]


def segment(
    signal: np.ndarray, *, sample_rate: float, lines: np.ndarray, n_samples: int = 200
) -> tuple[np.ndarray, np.ndarray]:
    """Resample a continuous signal bar by bar.

    Parameters
    ----------
    signal : array, shape (n_frames, n_dims)
        Frame ``i`` at ``i / sample_rate`` seconds; no NaN.
    sample_rate : float
        Hz.
    lines : array, shape (n_bars + 1,)
        Bar lines in seconds, strictly increasing.
    n_samples : int
        Samples per bar (paper: 200).

    Returns
    -------
    cycles : array, shape (n_bars, n_samples, n_dims)
        Each bar on its own time axis (cubic interpolation); bars not fully inside the take are NaN.
    inside : array of bool, shape (n_bars,)
        Whether each bar lies inside the recorded time span.

    Raises
    ------
    DataError
        NaN in ``signal``, non-increasing bar lines. ParameterError for a bad rate or ``n_samples``.

    Examples
    --------
    >>> import numpy as np
    >>> sig = np.arange(1000.0)[:, None]  # value = frame index
    >>> cycles, inside = segment(sig, sample_rate=100.0, lines=np.array([0.0, 2.5, 5.0]), n_samples=4)
    >>> np.round(cycles[1, :, 0], 6).tolist()
    [250.0, 312.5, 375.0, 437.5]
    """
    fs = positive_float(sample_rate, "sample_rate")
    n_samples = positive_int(n_samples, "n_samples", minimum=2)
    signal = as_float_array(signal, "signal", ndim=2)
    lines = as_float_array(lines, "bar lines", ndim=1)
    strictly_increasing(lines, "bar lines")
    n_frames, n_dims = signal.shape
    times = bar_sample_times(lines, n_samples)
    last = (n_frames - 1) / fs
    inside = (lines[:-1] >= -1e-9) & (lines[1:] <= last + 1e-9)
    cycles = np.full((lines.size - 1, n_samples, n_dims), np.nan)
    if inside.any():
        k = 3 if n_frames >= 4 else 1
        spline = make_interp_spline(np.arange(n_frames) / fs, signal, k=k, axis=0)
        cycles[inside] = spline(times[inside].ravel()).reshape(int(inside.sum()), n_samples, n_dims)
    return cycles, inside
