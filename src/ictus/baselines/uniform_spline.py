"""Paper §3.6 alternative 1: a cubic spline with equidistant knots fitted directly to the unwarped cycles."""

from __future__ import annotations

import time
from typing import Any

from ictus.baselines._base import check_gestures, check_n_knots, span, spline_gesture, uniform_knots

DEFAULT_N_KNOTS = 8


class UniformSplineGeneraliser:
    """Least-squares cubic spline with ``n_knots`` equidistant interior knots over all cycles, no DTW.

    Minimises ``sum_m sum_n ||X[m, n] - s(t[n])||^2`` with interior knots at
    ``t_j = j * T / (n_knots + 1)``, ``j = 1..n_knots`` (``T`` the bar, periodic: value, slope and curvature
    join at the bar line). To compare like with like, give it the key-point method's number of interior knots
    (``ictus.baselines.interior_knot_count(keypoint.gesture_)``); then both splines have the same number of
    coefficients and differ only in knot placement and alignment.

    Parameters
    ----------
    n_knots : int
        Interior knots (default 8).
    periodic : bool
        Periodic (default) or open spline.

    Attributes
    ----------
    knot_times_ : array, shape (n_knots,)
        Interior knot times in seconds.
    gesture_ : GeneralisedGesture
        ``method="uniform_spline"``.
    fit_seconds_ : float
        Wall-clock duration of :meth:`fit`.
    """

    method = "uniform_spline"

    def __init__(self, *, n_knots: int = DEFAULT_N_KNOTS, periodic: bool = True) -> None:
        self.n_knots = n_knots
        self.periodic = periodic

    def fit(self, gestures: Any) -> UniformSplineGeneraliser:
        """Fit the spline to every sample of every cycle of ``gestures`` (shape (n_cycles, n_samples, n_dims))."""
        start_clock = time.perf_counter()
        gestures = check_gestures(gestures)
        n_knots = check_n_knots(self.n_knots) or DEFAULT_N_KNOTS
        periodic = bool(self.periodic)
        start, end = span(gestures, periodic)
        self.knot_times_ = uniform_knots(n_knots, start, end)
        self.gesture_ = spline_gesture(
            gestures,
            gestures.data,
            self.knot_times_,
            periodic=periodic,
            method=self.method,
            metadata={"n_knots": n_knots, "n_cycles": gestures.n_cycles},
        )
        self.fit_seconds_ = time.perf_counter() - start_clock
        return self
