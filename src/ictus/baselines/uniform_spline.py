"""Paper §3.6 alternative 1: a cubic spline with equidistant knots fitted directly to the unwarped cycles."""

from __future__ import annotations

from numbers import Integral
from typing import Any, ClassVar

from sklearn.utils._param_validation import Interval

from ictus.baselines._base import span, spline_gesture, uniform_knots
from ictus.data import Gestures
from ictus.learn.base import BaseGeneraliser, Progress

DEFAULT_N_KNOTS = 8


class UniformSplineGeneraliser(BaseGeneraliser):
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
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "n_knots": [Interval(Integral, 1, None, closed="left")],
        "periodic": ["boolean"],
    }

    def __init__(self, *, n_knots: int = DEFAULT_N_KNOTS, periodic: bool = True) -> None:
        self.n_knots = n_knots
        self.periodic = periodic

    def _fit(self, gestures: Gestures, progress: Progress) -> None:
        """Fit the spline to every sample of every cycle of ``gestures`` (shape (n_cycles, n_samples, n_dims))."""
        n_knots = int(self.n_knots)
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
