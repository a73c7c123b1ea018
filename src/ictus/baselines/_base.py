"""Shared plumbing of the baselines: input checks, knot layouts and the spline that turns samples into a gesture.

Every baseline ends in :func:`ictus.learn.spline.fit_periodic_spline`, the key-point method's own spline code.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ictus.data import Gestures
from ictus.learn.gesture import GeneralisedGesture


def span(gestures: Gestures, periodic: bool) -> tuple[float, float]:
    """Start and end (s) of the spline's data range: one bar if periodic, the sampled span otherwise."""
    t = gestures.t
    return float(t[0]), float(t[0] + gestures.bar_duration if periodic else t[-1])


def uniform_knots(n_knots: int, start: float, end: float) -> np.ndarray:
    """``n_knots`` equidistant interior knots in ``(start, end)``: ``start + j (end - start) / (n_knots + 1)``."""
    return start + np.arange(1, n_knots + 1) * (end - start) / (n_knots + 1)


def dense_knots(t: np.ndarray) -> np.ndarray:
    """Candidate knots at every sample; the spline keeps every other one (its minimum gap is two samples)."""
    return np.asarray(t[1:], dtype=np.float64)


def interior_knot_count(gesture: GeneralisedGesture) -> int:
    """Number of interior knots of a fitted gesture's spline (its full knot vector minus the 2 (k + 1) ends)."""
    return int(gesture.knots.size - 2 * (gesture.degree + 1))


def spline_gesture(
    gestures: Gestures,
    values: np.ndarray,
    interior_knots: np.ndarray,
    *,
    periodic: bool,
    method: str,
    metadata: dict[str, Any],
    t: np.ndarray | None = None,
    spread: np.ndarray | None = None,
) -> GeneralisedGesture:
    """Least-squares cubic spline through ``values`` (cycles or one curve on ``t``) as a gesture.

    Parameters
    ----------
    gestures : Gestures
        Source of the time axis, bar duration, channels and meter.
    values : array, shape (n_cycles, n_samples, n_dims) or (n_samples, n_dims)
    interior_knots : array, shape (n_knots,)
        Seconds; knots closer than two samples are dropped by the spline code.
    periodic : bool
    method, metadata
        Stored in the gesture.
    t : array, shape (n_samples,), optional
        Time axis of ``values``; default ``gestures.t``.
    """
    from ictus.learn.spline import fit_periodic_spline, gesture_from_spline

    t = gestures.t if t is None else t
    start, end = span(gestures, periodic)
    knots, coefs = fit_periodic_spline(
        t, values, interior_knots, gestures.bar_duration if periodic else None, periodic=periodic
    )
    return gesture_from_spline(
        knots,
        coefs,
        period=end - start,
        channels=gestures.channels,
        meter=gestures.meter,
        periodic=periodic,
        method=method,
        metadata=metadata,
        spread=spread,
    )
