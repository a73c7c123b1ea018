"""Cubic spline regression with given (non-uniform) knots, periodic or not (paper §3.5).

One least-squares B-spline per channel through FITPACK (``scipy.interpolate.splrep``), fitted to every sample of
every cycle; :func:`gesture_from_spline` wraps the result as a :class:`~ictus.learn.gesture.GeneralisedGesture`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ictus._validate import as_float_array, positive_float
from ictus.data import CHANNELS_2D
from ictus.errors import DataError, ParameterError
from ictus.learn.gesture import DEFAULT_VELOCITY_SOURCE, GeneralisedGesture

__all__ = [
    "SmoothingBasis",
    "clean_knots",
    "evaluate_spline",
    "fit_periodic_spline",
    "fit_smoothing_spline",
    "gesture_from_spline",
    "jerk_penalty",
    "smoothing_risk",
]

DEGREE = 3


def clean_knots(interior_knots: Any, start: float, end: float, *, min_gap: float) -> np.ndarray:
    """Sorted interior knots strictly inside ``(start, end)``, at least ``min_gap`` apart and from the ends.

    A knot closer than ``min_gap`` (s) to the previous kept knot or to either end is dropped, so that every knot
    interval holds data (Schoenberg–Whitney) and the least-squares problem stays well conditioned.

    Parameters
    ----------
    interior_knots : array, shape (n_knots,)
        Candidate knots in seconds (e.g. the time vector; values at the bar line are dropped).
    start, end : float
        Data range in seconds.
    min_gap : float
        Smallest allowed distance in seconds.

    Returns
    -------
    knots : array, shape (n_kept,)
    """
    knots = np.sort(as_float_array(interior_knots, "interior_knots", ndim=1, allow_empty=True))
    kept: list[float] = []
    last = start
    for k in knots:
        if k - last >= min_gap and end - k >= min_gap:
            kept.append(float(k))
            last = k
    return np.asarray(kept, dtype=np.float64)


def _as_cycles(values: Any, n: int) -> np.ndarray:
    values = as_float_array(values, "values")
    if values.ndim == 1:
        values = values[None, :, None]
    elif values.ndim == 2:
        values = values[None]
    if values.ndim != 3 or values.shape[1] != n:
        raise DataError(
            f"values must have shape (n_cycles, {n}, n_dims), ({n}, n_dims) or ({n},), got {values.shape}"
        )
    return values


def fit_periodic_spline(
    t: Any,
    values: Any,
    interior_knots: Any,
    period: float | None = None,
    *,
    periodic: bool = True,
    min_gap: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares cubic spline with the given interior knots, one per channel, over all cycles.

    Minimises ``sum_c sum_n ||values[c, n] - s(t[n])||^2``. Because every cycle shares the time axis, this equals a
    weighted fit to the cycle mean with weights ``sqrt(n_cycles)`` (FITPACK's periodic fit refuses repeated
    abscissae), which is what is computed. With ``periodic=True`` the data range is ``[t[0], t[0] + period]``
    and the spline joins itself there with equal value, slope and curvature (``splrep(..., per=True)``;
    evaluate with ``BSpline(..., extrapolate='periodic')``). With ``periodic=False`` the range is
    ``[t[0], t[-1]]`` with free ends (for non-periodic shapes such as the LASA handwriting set).

    Parameters
    ----------
    t : array, shape (n,)
        Sample times in seconds, strictly increasing, all in ``[t[0], t[0] + period)``.
    values : array, shape (n_cycles, n, n_dims), (n, n_dims) or (n,)
        Samples of every cycle (e.g. the DTW-warped cycles).
    interior_knots : array, shape (n_knots,)
        Knot times in seconds (e.g. the key-point time vector); cleaned by :func:`clean_knots`.
    period : float, optional
        Bar duration in seconds; required when ``periodic``.
    periodic : bool
        Periodic (default) or open spline.
    min_gap : float, optional
        Minimum knot spacing in seconds; default two sample steps.

    Returns
    -------
    knots : array, shape (n_total_knots,)
        Full knot vector in seconds.
    coefs : array, shape (n_total_knots - 4, n_dims)
        B-spline coefficients.

    Raises
    ------
    DataError
        Bad shapes, NaN, samples outside one period, or FITPACK rejecting the knots.
    ParameterError
        Missing or non-positive period.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(100) / 100
    >>> knots, coefs = fit_periodic_spline(t, np.sin(2 * np.pi * t), [0.25, 0.5, 0.75], 1.0)
    >>> float(np.round(evaluate_spline(knots, coefs, 0.25)[0], 1))
    1.0
    """
    t = as_float_array(t, "t", ndim=1)
    if t.size > 1 and (np.diff(t) <= 0).any():
        raise DataError("t must be strictly increasing")
    cycles = _as_cycles(values, t.size)
    n_dims = cycles.shape[2]
    step = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    gap = 2 * step if min_gap is None else positive_float(min_gap, "min_gap")
    if periodic:
        if period is None:
            raise ParameterError("period is required for a periodic spline; pass the bar duration in seconds")
        period = positive_float(period, "period")
        end = t[0] + period
        if t[-1] >= end - 1e-12:
            raise DataError(f"samples must lie in one period [{t[0]:g}, {end:g}), last is at {t[-1]:g}")
        x = np.r_[t, end]
    else:
        end = t[-1]
        x = t
    if t.size < 2 * (DEGREE + 1):
        raise DataError(f"need at least {2 * (DEGREE + 1)} samples for a cubic spline, got {t.size}")
    inner = clean_knots(interior_knots, t[0], end, min_gap=gap)
    mean = cycles.mean(axis=0)  # (n, n_dims)
    weight = np.full(x.size, np.sqrt(cycles.shape[0]))
    from scipy.interpolate import splrep

    coefs = []
    knots = None
    for dim in range(n_dims):
        y = np.r_[mean[:, dim], mean[0, dim]] if periodic else mean[:, dim]
        try:
            knots, c, _ = splrep(x, y, w=weight, t=inner, k=DEGREE, per=periodic)
        except ValueError as exc:
            raise DataError(
                f"spline fit failed for channel {dim} with knots {inner.round(4).tolist()}: {exc}"
            ) from None
        coefs.append(c[: knots.size - DEGREE - 1])
    return np.asarray(knots, dtype=np.float64), np.stack(coefs, axis=1)


def evaluate_spline(knots: Any, coefs: Any, t: Any, *, nu: int = 0, periodic: bool = True) -> np.ndarray:
    """Evaluate the spline of :func:`fit_periodic_spline` (or its ``nu``-th derivative) at ``t`` (s).

    Returns an array of shape ``t.shape + (n_dims,)``; periodic splines wrap beyond the data range, open ones
    are clamped to it.
    """
    from scipy.interpolate import BSpline

    knots = np.asarray(knots, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64)
    if not periodic:
        t = np.clip(t, knots[DEGREE], knots[-DEGREE - 1])
    spline = BSpline(knots, np.asarray(coefs), DEGREE, extrapolate="periodic" if periodic else False)
    return spline(t, nu=nu)


def gesture_from_spline(
    knots: np.ndarray,
    coefs: np.ndarray,
    *,
    period: float,
    channels: tuple[str, ...] = CHANNELS_2D,
    meter: int = 4,
    keypoint_times: Any = (),
    periodic: bool = True,
    velocity_source: str = DEFAULT_VELOCITY_SOURCE,
    method: str = "keypoint",
    metadata: dict[str, Any] | None = None,
    spread: np.ndarray | None = None,
) -> GeneralisedGesture:
    """Wrap a fitted spline as a :class:`~ictus.learn.gesture.GeneralisedGesture`.

    ``keypoint_times`` are stored sorted and de-duplicated (seconds inside the bar). For an open spline,
    ``period`` is the length of the data range.
    """
    kp = np.unique(np.asarray(keypoint_times, dtype=np.float64))
    return GeneralisedGesture(
        knots=knots,
        coefs=coefs,
        period=period,
        channels=channels,
        meter=meter,
        keypoint_times=kp,
        degree=DEGREE,
        periodic=periodic,
        velocity_source=velocity_source,
        method=method,
        metadata=dict(metadata or {}),
        spread=spread,
    )


def spread_about(t: np.ndarray, cycles: np.ndarray, knots: np.ndarray, coefs: np.ndarray, *, periodic: bool):
    """RMS distance of the cycles (n_cycles, n, n_dims) from the spline at their times ``t``, per sample and channel.

    ``sqrt(mean_c (cycles[c, n] - s(t[n]))^2)``, shape (n, n_dims): the variance along the gesture (paper §5's
    quality view; GMR/ProMP-style), stored as the gesture's ``spread``.
    """
    fit = evaluate_spline(knots, coefs, t, periodic=periodic)
    return np.sqrt(np.mean((np.asarray(cycles) - fit[None]) ** 2, axis=0))


def _full_knots(inner: np.ndarray, start: float, end: float, periodic: bool) -> tuple[np.ndarray, int]:
    """Full cubic knot vector over ``[start, end]`` and the number of free coefficients.

    Periodic: the knots of one period (``start`` and ``inner``) extended by ``DEGREE`` (+1) knots on each side,
    shifted by the period, as FITPACK's ``splrep(per=True)`` lays them out; the last ``DEGREE`` coefficients
    repeat the first ones, so one period has ``len(inner) + 1`` free coefficients. Open: ``start`` and ``end``
    repeated ``DEGREE + 1`` times (clamped), ``len(inner) + DEGREE + 1`` coefficients.
    """
    if periodic:
        period = end - start
        base = np.r_[start, inner]
        m = base.size
        knots = np.r_[base[m - DEGREE :] - period, base, base[: DEGREE + 1] + period]
        return knots, m
    knots = np.r_[[start] * (DEGREE + 1), inner, [end] * (DEGREE + 1)]
    return knots, knots.size - DEGREE - 1


def _basis(knots: np.ndarray, n_free: int, x: np.ndarray, *, nu: int = 0) -> np.ndarray:
    """Values (or ``nu``-th derivatives) of every free basis function at ``x``, shape (x.size, n_free).

    Periodic bases fold the repeated coefficients onto the first ones (coefficient ``j`` is ``j mod n_free``).
    """
    from scipy.interpolate import BSpline

    n_coef = knots.size - DEGREE - 1
    fold = np.zeros((n_coef, n_free))
    fold[np.arange(n_coef), np.arange(n_coef) % n_free] = 1.0
    return BSpline(knots, fold, DEGREE, extrapolate=False)(x, nu=nu)


def fit_smoothing_spline(
    t: Any,
    values: Any,
    interior_knots: Any,
    period: float | None = None,
    *,
    periodic: bool = True,
    lam: float,
    min_gap: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Cubic spline on the given knots with a jerk penalty: a smoothing spline for a robot to follow.

    Minimises, per channel, ``sum_n (ybar[n] - s(t[n]))^2 + lam * integral (d^3 s / dt^3)^2 dt`` with ``ybar``
    the mean of the cycles (the least-squares term equals :func:`fit_periodic_spline`'s over all cycles up to a
    constant factor, so ``lam=0`` is that fit). Penalising the third derivative targets the jerk a robot
    following the gesture feels. On samples ``dt`` apart the fit damps a sinusoid of frequency ``f`` by about
    ``1 / (1 + lam dt (2 pi f)^6)``; :func:`jerk_penalty` turns a cut-off frequency into ``lam``. Solved for
    every channel at once in the Demmler–Reinsch basis (one Cholesky factor and one eigendecomposition).

    Parameters
    ----------
    t, values, interior_knots, period, periodic, min_gap
        As :func:`fit_periodic_spline`.
    lam : float
        Penalty weight (s^5 times the units of the squared residual), >= 0.

    Returns
    -------
    knots : array
        Full knot vector in seconds (the layout of :func:`fit_periodic_spline`).
    coefs : array, shape (len(knots) - 4, n_dims)

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(100) / 100
    >>> y = np.sin(2 * np.pi * t)
    >>> knots, coefs = fit_smoothing_spline(t, y, [0.25, 0.5, 0.75], 1.0, lam=0.0)
    >>> bool(np.allclose(coefs, fit_periodic_spline(t, y, [0.25, 0.5, 0.75], 1.0)[1]))
    True
    """
    lam = _check_lam(lam)
    cycles = _as_cycles(values, np.size(t))
    return SmoothingBasis(t, interior_knots, period, periodic=periodic, min_gap=min_gap)._fit(cycles, lam)


def jerk_penalty(cutoff: float, sample_period: float) -> float:
    """The :func:`fit_smoothing_spline` weight that halves a sinusoid of frequency ``cutoff`` (Hz).

    ``lam = 1 / (dt (2 pi f_c)^6)``: components well below ``f_c`` pass, those above are damped as ``(f_c/f)^6``.

    Examples
    --------
    >>> f"{jerk_penalty(5.0, 0.01):.3e}"
    '1.040e-07'
    """
    dt = positive_float(sample_period, "sample_period")
    return 1.0 / (dt * (2 * np.pi * positive_float(cutoff, "cutoff")) ** 6)


def _check_lam(lam: Any) -> float:
    lam = float(lam)
    if not np.isfinite(lam) or lam < 0:
        raise ParameterError(f"lam must be a finite number >= 0, got {lam!r}")
    return lam


def _check_spread(cycles: np.ndarray) -> None:
    if cycles.shape[0] < 2:
        raise DataError(f"the risk needs at least 2 cycles for their spread, got {cycles.shape[0]}")


def _check_lams(lams: Any) -> np.ndarray:
    lams = as_float_array(lams, "lams", ndim=1)
    if not np.isfinite(lams).all() or (lams < 0).any():
        raise ParameterError(f"lams must be finite numbers >= 0, got {lams.tolist()!r}")
    return lams


class SmoothingBasis:
    """The Demmler–Reinsch basis of a jerk-penalised cubic spline on given knots, built once for many fits.

    With the design ``B`` (B-splines at the samples) and the jerk penalty ``P``: ``B'B = L L'`` and
    ``L^-1 P L^-T = U diag(s) U'``; in the coordinates ``Q' y`` (``Q = B L^-T U``, orthonormal columns) the
    penalised fit is a diagonal shrinkage by ``1 / (1 + lam s)``. :func:`fit_smoothing_spline` and
    :func:`smoothing_risk` each build one; a caller that first reads the risk and then fits (the key-point
    generaliser's ``smoothing="risk"``) builds it once and calls :meth:`risk` and :meth:`fit`.

    Parameters
    ----------
    t, interior_knots, period, periodic, min_gap
        As :func:`fit_periodic_spline`.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(100) / 100
    >>> y = np.sin(2 * np.pi * t)
    >>> basis = SmoothingBasis(t, [0.25, 0.5, 0.75], 1.0)
    >>> knots, coefs = basis.fit(y, lam=1e-6)
    >>> bool(np.allclose(coefs, fit_smoothing_spline(t, y, [0.25, 0.5, 0.75], 1.0, lam=1e-6)[1]))
    True
    """

    def __init__(
        self,
        t: Any,
        interior_knots: Any,
        period: float | None = None,
        *,
        periodic: bool = True,
        min_gap: float | None = None,
    ) -> None:
        t = as_float_array(t, "t", ndim=1)
        self.n_samples = t.size
        self.knots, self.n_free, self.design, self.inv_l, self.s, self.u = _demmler_reinsch(
            t, interior_knots, period, periodic, min_gap
        )

    def fit(self, values: Any, lam: float) -> tuple[np.ndarray, np.ndarray]:
        """Knots and coefficients of :func:`fit_smoothing_spline` on this basis."""
        lam = _check_lam(lam)
        return self._fit(_as_cycles(values, self.n_samples), lam)

    def risk(self, values: Any, lams: Any, *, channels: Any = None) -> np.ndarray:
        """:func:`smoothing_risk` on this basis."""
        lams = _check_lams(lams)
        cycles = _as_cycles(values, self.n_samples)
        _check_spread(cycles)
        return self._risk(cycles, lams, channels)

    def _fit(self, cycles: np.ndarray, lam: float) -> tuple[np.ndarray, np.ndarray]:
        z = self.u.T @ (self.inv_l @ (self.design.T @ cycles.mean(axis=0)))  # (n_free, n_dims)
        free = self.inv_l.T @ (self.u @ (z / (1.0 + lam * self.s[:, None])))
        n_coef = self.knots.size - DEGREE - 1
        return self.knots, free[np.arange(n_coef) % self.n_free]

    def _risk(self, cycles: np.ndarray, lams: np.ndarray, channels: Any) -> np.ndarray:
        cycles = cycles[..., slice(None) if channels is None else channels]
        # (n_cycles, n_free, n_channels); a broadcast matmul, 60x faster than the same einsum (3 ms at 38 cycles)
        zc = (self.design @ (self.inv_l.T @ self.u)).T @ cycles
        z2 = zc.mean(axis=0) ** 2
        v = zc.var(axis=0, ddof=1) / cycles.shape[0]
        d = 1.0 / (1.0 + lams[:, None, None] * self.s[None, :, None])  # (n_lams, n_free, 1)
        return np.sum((1.0 - d) ** 2 * (z2 - v) + d**2 * v, axis=(1, 2))


def _demmler_reinsch(
    t: np.ndarray, interior_knots: Any, period: float | None, periodic: bool, min_gap: float | None
) -> tuple[np.ndarray, int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Knots, free coefficients, design ``B``, ``L^-1``, penalty eigenvalues ``s`` (>= 0) and ``U``."""
    n = t.size
    if t.size > 1 and (np.diff(t) <= 0).any():
        raise DataError("t must be strictly increasing")
    step = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    gap = 2 * step if min_gap is None else positive_float(min_gap, "min_gap")
    if periodic:
        if period is None:
            raise ParameterError("period is required for a periodic spline; pass the bar duration in seconds")
        end = t[0] + positive_float(period, "period")
        if t[-1] >= end - 1e-12:
            raise DataError(f"samples must lie in one period [{t[0]:g}, {end:g}), last is at {t[-1]:g}")
    else:
        end = float(t[-1])
    if n < 2 * (DEGREE + 1):
        raise DataError(f"need at least {2 * (DEGREE + 1)} samples for a cubic spline, got {n}")
    inner = clean_knots(interior_knots, t[0], end, min_gap=gap)
    knots, n_free = _full_knots(inner, float(t[0]), float(end), periodic)
    design = _basis(knots, n_free, t)  # (n, n_free)
    edges = np.unique(np.r_[t[0], inner, end])
    third = _basis(knots, n_free, 0.5 * (edges[1:] + edges[:-1]), nu=3)  # constant on every knot interval
    penalty = third.T @ (np.diff(edges)[:, None] * third)
    try:
        chol = np.linalg.cholesky(design.T @ design)
    except np.linalg.LinAlgError:
        raise DataError(f"the knots {inner.round(4).tolist()} leave a basis function without data") from None
    inv_l = np.linalg.inv(chol)
    s, u = np.linalg.eigh(inv_l @ penalty @ inv_l.T)
    return knots, n_free, design, inv_l, np.clip(s, 0.0, None), u


def smoothing_risk(
    t: Any,
    values: Any,
    interior_knots: Any,
    period: float | None = None,
    *,
    lams: Any,
    periodic: bool = True,
    channels: Any = None,
    min_gap: float | None = None,
) -> np.ndarray:
    r"""Stein's unbiased estimate of the squared error of :func:`fit_smoothing_spline`, for every ``lam``.

    The error is against the cycles' *population* mean ``mu`` (what their mean ``ybar`` estimates), summed over
    the samples of one cycle and over ``channels``. In the orthonormal Demmler–Reinsch coordinates ``z = Q' ybar``
    the fit shrinks ``z_i`` by ``d_i = 1 / (1 + lam s_i)`` and ``z_i`` has the variance ``v_i`` of ``Q' y_c``
    over cycles divided by their number, so

    .. math:: R(\lambda) = \sum_i (1 - d_i)^2 (z_i^2 - v_i) + d_i^2 v_i

    estimates ``||fit - mu||^2`` up to a term that does not depend on ``lam`` (the part of ``mu`` outside the
    spline's span); its minimum is where noise left in costs as much as detail smoothed away. It assumes the
    cycles are independent draws around ``mu``.

    Parameters
    ----------
    t, values, interior_knots, period, periodic, min_gap
        As :func:`fit_smoothing_spline`; ``values`` must hold at least 2 cycles.
    lams : array-like, shape (n_lams,)
        Penalty weights, >= 0.
    channels : slice, sequence of int or None
        The channels the error is summed over (default: all).

    Returns
    -------
    array, shape (n_lams,)
        :math:`R(\lambda)` in the squared units of ``values``.

    Raises
    ------
    DataError
        Fewer than 2 cycles, or as :func:`fit_smoothing_spline`.
    ParameterError
        A negative or non-finite ``lam``.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> t = np.arange(100) / 100
    >>> cycles = np.sin(2 * np.pi * t)[None, :, None] + 0.3 * rng.standard_normal((20, 100, 1))
    >>> knots = np.arange(1, 50) / 50
    >>> risk = smoothing_risk(t, cycles, knots, 1.0, lams=[0.0, jerk_penalty(3.0, 0.01)])
    >>> bool(risk[1] < risk[0])  # smoothing the noise away beats the unpenalised fit
    True
    """
    lams = _check_lams(lams)
    cycles = _as_cycles(values, np.size(t))
    _check_spread(cycles)  # before the basis is built: the cheaper refusal first
    basis = SmoothingBasis(t, interior_knots, period, periodic=periodic, min_gap=min_gap)
    return basis._risk(cycles, lams, channels)
