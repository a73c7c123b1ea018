"""An improvement of the key-point method tried in the benchmark: put the DTW-aligned shape back on the mean time.

The key-point method keeps the reference cycle's own timing inside every HMM state; :func:`retimed_keypoint`
re-times the warped mean by the average DTW path, which the benchmark shows removes most of its shape error.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ictus.errors import DataError


def mean_warp_times(paths: Sequence[np.ndarray], n_reference: int, dt: float) -> np.ndarray:
    """Average cycle time aligned with every reference sample, over all DTW paths.

    .. math:: \\tau(j) = \\frac{\\Delta t}{\\sum_c |P_c(j)|} \\sum_c \\sum_{(i, j) \\in P_c} i

    made non-decreasing (a running maximum) with a 1 ns ramp so that it is strictly increasing.

    Parameters
    ----------
    paths : sequence of arrays of int, shape (n_steps, 2)
        ``(cycle index, reference index)`` pairs, as in ``KeypointGeneraliser.paths_``.
    n_reference : int
        Reference length in samples.
    dt : float
        Sample spacing in seconds.

    Returns
    -------
    tau : array, shape (n_reference,)
        Seconds.
    """
    total = np.zeros(n_reference)
    count = np.zeros(n_reference)
    for p in paths:
        p = np.asarray(p, dtype=np.int64)
        np.add.at(total, p[:, 1], p[:, 0])
        count += np.bincount(p[:, 1], minlength=n_reference)
    if np.any(count == 0):
        raise DataError("every reference sample must appear in the DTW paths")
    tau = np.maximum.accumulate(total / count * dt)
    return tau + np.arange(n_reference) * 1e-9


def retimed_keypoint(keypoint: Any, gestures: Any) -> Any:
    """The key-point gesture with the warped mean placed on the average timing of the cycles.

    ``shape[j]`` = mean of ``keypoint.warped_[:, j]`` (the DTW-aligned cycles, sharp extrema) is drawn at time
    :math:`\\tau(j)` (:func:`mean_warp_times`) instead of the reference's time ``j Δt``, resampled on the bar grid,
    and fitted by the same spline with the knots (the time vector) mapped through :math:`\\tau`.

    Parameters
    ----------
    keypoint : KeypointGeneraliser
        Fitted (uses ``paths_``, ``warped_``, ``time_vector_``, ``periodic``).
    gestures : Gestures
        The cycles it was fitted on (time axis, bar duration, channels).

    Returns
    -------
    GeneralisedGesture
        ``method="keypoint_retimed"``.
    """
    from ictus.learn.spline import fit_periodic_spline, gesture_from_spline

    periodic = bool(keypoint.periodic)
    n = gestures.n_samples
    dt = gestures.bar_duration / n
    t = np.asarray(gestures.t) - gestures.t[0]
    tau = mean_warp_times(keypoint.paths_, n, dt)
    shape = np.asarray(keypoint.warped_).mean(axis=0)
    period = gestures.bar_duration if periodic else None
    values = np.column_stack([np.interp(t, tau, shape[:, d], period=period) for d in range(shape.shape[1])])
    knots = np.interp(np.asarray(keypoint.time_vector_), np.arange(n) * dt, tau)
    k, c = fit_periodic_spline(gestures.t, values, knots + gestures.t[0], period, periodic=periodic)
    return gesture_from_spline(
        k,
        c,
        period=gestures.bar_duration if periodic else float(gestures.t[-1] - gestures.t[0]),
        channels=gestures.channels,
        meter=gestures.meter,
        keypoint_times=knots,
        periodic=periodic,
        method="keypoint_retimed",
        metadata={"variant": "key-point shape on the mean DTW timing"},
    )
