"""The simplest baseline: the plain sample-by-sample mean of the cycles, with no alignment at all."""

from __future__ import annotations

import time
from typing import Any

from ictus.baselines._base import check_gestures, dense_knots, spline_gesture


class MeanGeneraliser:
    """Generalised gesture = arithmetic mean of the (unwarped) cycles, as a dense cubic spline.

    ``mean[n] = (1 / M) sum_m X[m, n]``; the spline has a knot every other sample, so it follows the mean
    closely and only removes the sampling. Temporal variation between cycles is averaged away, which flattens
    and widens the extrema: this is the floor every other method should beat.

    Parameters
    ----------
    periodic : bool
        Join the end of the bar to its start (conducting) or not (LASA shapes).

    Attributes
    ----------
    mean_ : array, shape (n_samples, n_dims)
        The mean cycle.
    gesture_ : GeneralisedGesture
        ``method="mean"``.
    fit_seconds_ : float
        Wall-clock duration of :meth:`fit`.

    Examples
    --------
    >>> from ictus.simulate import simulate  # doctest: +SKIP
    >>> MeanGeneraliser().fit(gestures).gesture_.method  # doctest: +SKIP
    'mean'
    """

    method = "mean"

    def __init__(self, *, periodic: bool = True) -> None:
        self.periodic = periodic

    def fit(self, gestures: Any) -> MeanGeneraliser:
        """Average the cycles of ``gestures`` (``Gestures``, shape (n_cycles, n_samples, n_dims))."""
        start = time.perf_counter()
        gestures = check_gestures(gestures)
        self.mean_ = gestures.data.mean(axis=0)
        self.gesture_ = spline_gesture(
            gestures,
            self.mean_,
            dense_knots(gestures.t),
            periodic=bool(self.periodic),
            method=self.method,
            metadata={"n_cycles": gestures.n_cycles},
        )
        self.fit_seconds_ = time.perf_counter() - start
        return self
