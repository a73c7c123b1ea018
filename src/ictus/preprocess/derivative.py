"""Velocity by a local linear-regression filter (paper §3.2 step 3): a Savitzky–Golay order-1 derivative.

At 100 Hz the 0.100 s window is 11 samples; its gain follows the ideal differentiator ``2πf`` to within the
tolerance measured by :func:`response_error` (see ``docs/preprocessing.md``).
"""

from __future__ import annotations

import numpy as np
from scipy.signal import savgol_coeffs, savgol_filter

from ictus._validate import as_float_array, positive_float
from ictus.errors import DataError, ParameterError


def window_length(window: float, sample_rate: float) -> int:
    """Odd number of samples spanning ``window`` seconds: ``2 round(window fs / 2) + 1`` (11 for 0.1 s at 100 Hz).

    Raises
    ------
    ParameterError
        Non-positive window or rate, or a window shorter than 3 samples.
    """
    window = positive_float(window, "derivative window")
    fs = positive_float(sample_rate, "sample_rate")
    n = 2 * round(window * fs / 2) + 1
    if n < 3:
        raise ParameterError(
            f"derivative window {window:g} s is shorter than 3 samples at {fs:g} Hz; use at least {3 / fs:.3g} s"
        )
    return int(n)


def derivative(x: np.ndarray, *, sample_rate: float, window: float = 0.100, axis: int = 0) -> np.ndarray:
    """Time derivative of ``x`` by a least-squares line over a sliding ``window`` (Savitzky–Golay, order 1).

    Parameters
    ----------
    x : array, shape (n_frames, ...) (time along ``axis``)
        Signal, e.g. metres; NaN not allowed (fill gaps first).
    sample_rate : float
        Hz.
    window : float
        Regression window in seconds (paper: 0.100 s).
    axis : int
        Time axis.

    Returns
    -------
    array, same shape as ``x``
        Derivative in units of ``x`` per second. At the ends the line is fitted to the first / last window.

    Raises
    ------
    DataError
        NaN in ``x`` or fewer samples than the window.
    ParameterError
        Bad window or rate.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(100) / 100.0
    >>> float(np.round(derivative(3.0 * t, sample_rate=100.0)[50], 6))
    3.0
    """
    n = window_length(window, sample_rate)
    x = as_float_array(x, "signal to differentiate", allow_nan=False)
    if x.shape[axis] < n:
        raise DataError(f"signal has {x.shape[axis]} samples, fewer than the derivative window ({n})")
    return savgol_filter(x, n, 1, deriv=1, delta=1.0 / float(sample_rate), axis=axis, mode="interp")


def frequency_response(freqs: np.ndarray, *, sample_rate: float, window: float = 0.100) -> np.ndarray:
    """Gain of the derivative filter divided by the ideal differentiator's gain ``2πf``.

    The filter is antisymmetric, so its response is purely imaginary: ``H(f) = i Σ_k c_k sin(2πf k/fs)``
    with ``c_k = k fs / Σ k²``. The ratio is 1 for an ideal differentiator; it falls as ``1 - O(f²)``.

    Parameters
    ----------
    freqs : array, shape (n,)
        Frequencies in Hz, > 0.

    Returns
    -------
    array, shape (n,)
        ``|H(f)| / (2πf)``.
    """
    n = window_length(window, sample_rate)
    fs = float(sample_rate)
    coeffs = savgol_coeffs(n, 1, deriv=1, delta=1.0 / fs, use="dot")  # y[i] = Σ_j c_j x[i - M + j]
    k = np.arange(n) - n // 2
    freqs = np.asarray(freqs, dtype=np.float64)
    omega = 2 * np.pi * freqs
    response = np.exp(1j * omega[:, None] * k[None, :] / fs) @ coeffs
    return np.abs(response) / omega


def response_error(*, sample_rate: float, window: float = 0.100, f_max: float = 6.0) -> float:
    """Largest relative gain error ``max |ratio - 1|`` of the filter over ``(0, f_max]`` Hz."""
    freqs = np.linspace(0.01, f_max, 600)
    return float(np.max(np.abs(frequency_response(freqs, sample_rate=sample_rate, window=window) - 1.0)))
