"""Normalisation of the cycles (paper §3.2, Fig. 3): method 2 subtracts each cycle's mean (default);
method 1 treats the set as one long gesture, removes its slow trend and rescales its slowly varying size.
"""

from __future__ import annotations

import numpy as np

from ictus._validate import as_float_array
from ictus.errors import ParameterError

METHODS = ("cycle_mean", "detrend_scale", "none")


def method_name(normalisation: str) -> str:
    """Canonical name (``cycle-mean`` → ``cycle_mean``); raises :class:`ParameterError` for unknown methods."""
    name = str(normalisation).replace("-", "_").lower()
    if name not in METHODS:
        raise ParameterError(f"normalisation must be one of {', '.join(METHODS)}, got {normalisation!r}")
    return name


def cycle_mean(cycles: np.ndarray) -> np.ndarray:
    """Method 2: subtract every cycle's own mean from each channel.

    Parameters
    ----------
    cycles : array, shape (n_cycles, n_samples, n_dims)
        Positions (m) and velocities (m/s).

    Returns
    -------
    array, shape (n_cycles, n_samples, n_dims)
        Each cycle with zero mean per channel (same units).
    """
    cycles = as_float_array(cycles, "cycles", ndim=3)
    return cycles - cycles.mean(axis=1, keepdims=True)


def _moving_mean(x: np.ndarray, width: int) -> np.ndarray:
    """Centred moving mean over ``width`` samples along axis 0, held constant where the window leaves x."""
    n = x.shape[0]
    if n < width:
        return np.broadcast_to(x.mean(axis=0), x.shape).copy()
    csum = np.concatenate([np.zeros((1, *x.shape[1:])), np.cumsum(x, axis=0)])
    valid = (csum[width:] - csum[:-width]) / width  # mean of x[i : i + width], i = 0 .. n - width
    start = (width - 1) // 2
    out = np.empty_like(x)
    out[start : start + valid.shape[0]] = valid
    out[:start] = valid[0]
    out[start + valid.shape[0] :] = valid[-1]
    return out


def detrend_parts(cycles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Trend and gain of method 1.

    The kept cycles are concatenated into one long gesture. Its trend is the centred moving mean over one
    bar (a high-pass: it removes everything that is periodic with the bar, keeps slow drift). The gain is
    ``rms / local_rms`` where ``local_rms`` is the moving RMS over one bar of the detrended *position* of each
    spatial axis and ``rms`` its mean; the same gain multiplies that axis's velocity, so positions and
    velocities stay consistent (metres, m/s).

    Returns
    -------
    trend : array, shape (n_cycles, n_samples, n_dims)
        Metres and m/s.
    gain : array, shape (n_cycles, n_samples, n_dims)
        Dimensionless.
    """
    cycles = as_float_array(cycles, "cycles", ndim=3)
    n_c, n_s, n_d = cycles.shape
    if n_d % 2:
        raise ParameterError(f"cycles must hold positions then velocities (even channel count), got {n_d}")
    long = cycles.reshape(n_c * n_s, n_d)
    trend = _moving_mean(long, n_s)
    detrended = long - trend
    n_sp = n_d // 2
    local_rms = np.sqrt(_moving_mean(detrended[:, :n_sp] ** 2, n_s))
    local_rms = np.maximum(local_rms, 1e-12)
    gain_sp = local_rms.mean(axis=0) / local_rms
    gain = np.concatenate([gain_sp, gain_sp], axis=1)
    return trend.reshape(n_c, n_s, n_d), gain.reshape(n_c, n_s, n_d)


def detrend_scale(cycles: np.ndarray) -> np.ndarray:
    """Method 1: ``(x - trend) * gain`` with :func:`detrend_parts`; shape (n_cycles, n_samples, n_dims)."""
    trend, gain = detrend_parts(cycles)
    return (np.asarray(cycles, dtype=np.float64) - trend) * gain


def normalise(cycles: np.ndarray, method: str = "cycle_mean") -> np.ndarray:
    """Apply normalisation ``method`` (``cycle_mean``, ``detrend_scale`` or ``none``) to the cycles."""
    name = method_name(method)
    if name == "cycle_mean":
        return cycle_mean(cycles)
    if name == "detrend_scale":
        return detrend_scale(cycles)
    return as_float_array(cycles, "cycles", ndim=3).copy()
