"""The simplest baseline: the plain sample-by-sample mean of the cycles, with no alignment at all."""

from __future__ import annotations

from typing import Any, ClassVar

from ictus.baselines._base import dense_knots, spline_gesture
from ictus.data import Gestures
from ictus.learn.base import BaseGeneraliser, Progress


class MeanGeneraliser(BaseGeneraliser):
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
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {"periodic": ["boolean"]}

    def __init__(self, *, periodic: bool = True) -> None:
        self.periodic = periodic

    def _fit(self, gestures: Gestures, progress: Progress) -> None:
        """Average the cycles of ``gestures`` (shape (n_cycles, n_samples, n_dims))."""
        self.mean_ = gestures.data.mean(axis=0)
        self.gesture_ = spline_gesture(
            gestures,
            self.mean_,
            dense_knots(gestures.t),
            periodic=bool(self.periodic),
            method=self.method,
            metadata={"n_cycles": gestures.n_cycles},
        )
