"""DTW barycenter averaging (Petitjean, Ketterlin & Gançarski 2011), then the key-point method's periodic spline.

The loop runs over :func:`ictus.learn.dtw.dtw_path` (dtaidistance's C code), the same DTW the key-point method
uses; ``docs/benchmark.md`` compares it with tslearn's ``dtw_barycenter_averaging``.
"""

from __future__ import annotations

import logging
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from numbers import Integral, Real
from typing import Any, ClassVar

import numpy as np
from sklearn.utils._param_validation import Interval

from ictus._validate import as_float_array
from ictus.baselines._base import dense_knots, span, spline_gesture, uniform_knots
from ictus.data import Gestures
from ictus.errors import ConvergenceWarning, DataError, ParameterError
from ictus.learn.base import BaseGeneraliser, Progress

logger = logging.getLogger(__name__)

DEFAULT_N_KNOTS = 8


@dataclass(frozen=True)
class DBAResult:
    """Outcome of :func:`dba`.

    Attributes
    ----------
    average : array, shape (n_samples, n_dims)
        The barycenter.
    init_index : int
        Cycle used as the starting average (-1: the plain mean).
    costs : array, shape (n_iter,)
        Squared-distance inertia of each update over its paths, per iteration (decreasing in practice).
    converged : bool
        False only if ``tol`` was given and not reached.
    """

    average: np.ndarray
    init_index: int
    costs: np.ndarray
    converged: bool


def _inertia(series: np.ndarray, average: np.ndarray, paths: list[np.ndarray]) -> float:
    return float(
        sum(np.sum((s[p[:, 0]] - average[p[:, 1]]) ** 2) for s, p in zip(series, paths, strict=True))
    )


def dba(
    series: Any,
    *,
    init: int | str | None = "mean",
    max_iter: int = 10,
    tol: float | None = None,
    window: int | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> DBAResult:
    """DTW barycenter averaging: the average that every series aligns to best, under DTW.

    Start from the plain mean (default, as tslearn), a given series, or (``init=None``) the series closest in DTW
    cost to the plain mean (a cheap medoid).
    Then repeat: align every series :math:`s_m` to the current average :math:`a` by DTW (Eq. 5 local distance);
    every average sample becomes the barycenter of all samples associated with it,

    .. math:: a'[j] = \\frac{\\sum_m \\sum_{(i, j) \\in P_m} s_m[i]}{\\sum_m |\\{i : (i, j) \\in P_m\\}|}

    for ``max_iter`` iterations, or until the inertia
    :math:`\\sum_m \\sum_{(i,j) \\in P_m} \\lVert s_m[i] - a[j] \\rVert^2` changes by less than ``tol``
    (relative). The paths minimise the summed Euclidean distance (Eq. 5, the key-point method's DTW) while the
    update minimises the squared one, so unlike Petitjean's squared-distance DBA the inertia is not guaranteed
    to decrease at every step (it does in practice). On cycles that differ in amplitude as well as timing it keeps
    creeping down for tens of iterations while the average's time axis drifts; like Petitjean et al., ictus
    runs a fixed budget of 10 iterations by default (measured in ``docs/benchmark.md``).

    Parameters
    ----------
    series : array, shape (n_series, n_samples, n_dims)
    init : "mean", int or None
        ``"mean"``: the plain mean; an int: that series; ``None``: the series nearest the mean.
    max_iter : int
        Iterations (at most, when ``tol`` is given).
    tol : float, optional
        Relative change of inertia that counts as converged; with it, a
        :class:`~ictus.errors.ConvergenceWarning` if ``max_iter`` is reached first. ``None``: fixed budget.
    window : int, optional
        Sakoe–Chiba band of the DTW (samples).
    progress : callable, optional
        ``progress("DBA", iteration, max_iter)``.

    Returns
    -------
    DBAResult

    Examples
    --------
    >>> t = np.linspace(0, 1, 50)
    >>> s = np.stack([np.sin(2 * np.pi * t ** p)[:, None] for p in (0.9, 1.0, 1.1)])
    >>> r = dba(s, tol=1e-3)
    >>> r.average.shape, bool(r.converged)
    ((50, 1), True)
    """
    from ictus.learn.dtw import dtw_path

    # a writable copy: dtaidistance's C code refuses read-only buffers (Gestures data are read-only)
    x = np.array(as_float_array(series, "series", ndim=3), dtype=np.float64, order="C")
    n_series, n_samples, n_dims = x.shape
    if n_series < 1:
        raise DataError("dba needs at least one series")
    if isinstance(max_iter, bool) or not isinstance(max_iter, int) or max_iter < 1:
        raise ParameterError(f"max_iter must be a positive integer, got {max_iter!r}")
    if isinstance(init, str) and init == "mean":
        average = x.mean(axis=0)
        init_index = -1
    else:
        if init is None:
            plain = x.mean(axis=0)
            init = int(np.argmin([dtw_path(s, plain, window=window)[1] for s in x]))
        elif isinstance(init, bool) or not isinstance(init, int | np.integer) or not 0 <= init < n_series:
            raise ParameterError(
                f"init must be None, 'mean' or a series index in [0, {n_series}), got {init!r}"
            )
        init_index = int(init)
        average = x[init_index].copy()
    costs: list[float] = []
    converged = False
    for it in range(max_iter):
        paths = [dtw_path(s, average, window=window)[0] for s in x]
        sums = np.zeros((n_samples, n_dims))
        counts = np.zeros(n_samples)
        for s, p in zip(x, paths, strict=True):
            np.add.at(sums, p[:, 1], s[p[:, 0]])
            counts += np.bincount(p[:, 1], minlength=n_samples)
        average = sums / counts[:, None]
        costs.append(_inertia(x, average, paths))
        if progress is not None:
            progress("DBA", it + 1, max_iter)
        if tol is not None and len(costs) > 1 and abs(costs[-2] - costs[-1]) <= tol * max(costs[-2], 1e-300):
            converged = True
            break
    if tol is None:
        converged = True
    elif not converged:
        warnings.warn(
            f"DBA did not converge in max_iter={max_iter} iterations (last relative change "
            f"{abs(costs[-2] - costs[-1]) / max(costs[-2], 1e-300) if len(costs) > 1 else float('nan'):.2g}); "
            "raise max_iter or tol",
            ConvergenceWarning,
            stacklevel=2,
        )
    logger.debug("DBA: %d iterations, inertia %s", len(costs), costs[-1])
    return DBAResult(average=average, init_index=init_index, costs=np.asarray(costs), converged=converged)


class DBAGeneraliser(BaseGeneraliser):
    """DBA average of the cycles, then a periodic cubic spline with ``n_knots`` equidistant interior knots.

    The barycenter (:func:`dba`) removes the temporal variance as the key-point method's DTW does, but aligns to
    an evolving average instead of one HMM-chosen reference, and needs no HMM. Its time axis is that of the
    starting average (the plain mean by default). With ``n_knots`` equal to the key-point method's count the two splines have the same number
    of coefficients; ``n_knots=None`` gives a dense spline (a knot every other sample).

    Parameters
    ----------
    n_knots : int or None
        Interior knots of the final spline (default 8; ``None`` = dense).
    periodic : bool
        Periodic (default) or open spline.
    max_iter, tol, window
        As in :func:`dba`.

    Attributes
    ----------
    dba_ : DBAResult
    gesture_ : GeneralisedGesture
        ``method="dba"``.
    fit_seconds_ : float
    """

    method = "dba"
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "n_knots": [Interval(Integral, 1, None, closed="left"), None],
        "periodic": ["boolean"],
        "max_iter": [Interval(Integral, 1, None, closed="left")],
        "tol": [Interval(Real, 0, None, closed="left"), None],
        "window": [Interval(Integral, 0, None, closed="left"), None],
    }

    def __init__(
        self,
        *,
        n_knots: int | None = DEFAULT_N_KNOTS,
        periodic: bool = True,
        max_iter: int = 10,
        tol: float | None = None,
        window: int | None = None,
    ) -> None:
        self.n_knots = n_knots
        self.periodic = periodic
        self.max_iter = max_iter
        self.tol = tol
        self.window = window

    def _fit(self, gestures: Gestures, progress: Progress) -> None:
        """Average the cycles of ``gestures`` by DBA and fit the spline to the barycenter."""
        n_knots = self.n_knots
        periodic = bool(self.periodic)
        self.dba_ = dba(
            gestures.data, max_iter=self.max_iter, tol=self.tol, window=self.window, progress=progress
        )
        start, end = span(gestures, periodic)
        knots = dense_knots(gestures.t) if n_knots is None else uniform_knots(n_knots, start, end)
        self.gesture_ = spline_gesture(
            gestures,
            self.dba_.average,
            knots,
            periodic=periodic,
            method=self.method,
            metadata={
                "n_knots": n_knots,
                "n_cycles": gestures.n_cycles,
                "dba_iterations": int(self.dba_.costs.size),
                "dba_init": self.dba_.init_index,
            },
        )
