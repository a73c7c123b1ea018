"""Benchmark metrics: how close a generalised trajectory is to a known template (paper §3.6, Eq. 6).

Every metric is a pure function of sampled trajectories, with its formula in the docstring. Trajectories are
arrays ``(n_samples, n_dims)`` sampled on the uniform grid ``t[n] = n * period / n_samples`` of one bar (periodic)
or of one movement (``periodic=False``); the benchmark passes the position channels (metres).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ictus._validate import as_float_array, positive_float
from ictus.errors import DataError, NotFittedError, ParameterError

__all__ = [
    "METRICS",
    "ExtremaMatch",
    "area",
    "extrema_amplitude_error",
    "extrema_amplitude_ratio",
    "extrema_timing_ms",
    "fit_seconds",
    "goal_point_error",
    "jerk_ms",
    "jerk_peak",
    "jerk_peak_rel_error",
    "jerk_rel_error",
    "match_extrema",
    "shape_rmse",
    "tw_rmse",
]

#: every metric the benchmark reports, in table order; lower is better except the amplitude ratio (1 = best) and
#: the raw jerk (``jerk_ms``, ``jerk_peak``), which is reported but judged by its distance to the truth's own
#: (``jerk_rel_error``, ``jerk_peak_rel_error``): below the truth's jerk, lower is only flatter
METRICS = (
    "shape_rmse",
    "tw_rmse",
    "area",
    "extrema_amplitude_ratio",
    "extrema_amplitude_error",
    "extrema_timing_ms",
    "goal_point_error",
    "jerk_ms",
    "jerk_peak",
    "jerk_rel_error",
    "jerk_peak_rel_error",
    "fit_seconds",
)


def _pair(estimate: Any, truth: Any) -> tuple[np.ndarray, np.ndarray]:
    est = as_float_array(estimate, "estimate")
    ref = as_float_array(truth, "truth")
    if est.ndim == 1:
        est = est[:, None]
    if ref.ndim == 1:
        ref = ref[:, None]
    if est.ndim != 2 or est.shape != ref.shape:
        raise DataError(
            f"estimate and truth must be sampled alike as (n_samples, n_dims), got {est.shape} and {ref.shape}"
        )
    if est.shape[0] < 4:
        raise DataError(f"need at least 4 samples to compare trajectories, got {est.shape[0]}")
    return est, ref


def shape_rmse(estimate: Any, truth: Any) -> float:
    """Root-mean-square distance between two trajectories sampled at the same instants (paper Eq. 6).

    .. math:: \\mathrm{RMSE} = \\sqrt{\\frac{1}{N} \\sum_{i=1}^{N} \\lVert x(i) - y(i) \\rVert^2}

    Parameters
    ----------
    estimate, truth : array, shape (n_samples, n_dims)
        The two trajectories on the same time grid (metres).

    Returns
    -------
    float
        RMSE in the unit of the inputs.

    Examples
    --------
    >>> shape_rmse([[0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]], [[3.0, 4.0]] * 4)
    5.0
    """
    est, ref = _pair(estimate, truth)
    return float(np.sqrt(np.mean(np.sum((est - ref) ** 2, axis=-1))))


def tw_rmse(estimate: Any, truth: Any, *, window: int | None = None) -> float:
    """Time-warped RMSE: Eq. 6 along the DTW alignment of ``estimate`` onto ``truth`` (paper §3.6).

    With :math:`P = \\{(i_l, j_l)\\}_{l=1}^{L}` the optimal DTW path (Euclidean local distance, Eq. 5),

    .. math:: \\mathrm{twRMSE} = \\sqrt{\\frac{1}{L} \\sum_{l=1}^{L} \\lVert x(i_l) - y(j_l) \\rVert^2}

    It forgives timing errors and keeps shape errors; the reference of the alignment is the truth.

    Parameters
    ----------
    estimate, truth : array, shape (n_samples, n_dims)
    window : int, optional
        Sakoe–Chiba band half-width in samples (no constraint by default).

    Returns
    -------
    float
        In the unit of the inputs; 0 when one is a re-timing of the other.
    """
    from ictus.learn.dtw import dtw_path

    est, ref = _pair(estimate, truth)
    path, _ = dtw_path(np.array(est), np.array(ref), window=window)  # writable copies for dtaidistance
    path = np.asarray(path, dtype=np.int64)
    diff = est[path[:, 0]] - ref[path[:, 1]]
    return float(np.sqrt(np.mean(np.sum(diff**2, axis=-1))))


def _arc_resample(curve: np.ndarray, n_points: int, closed: bool) -> tuple[np.ndarray, float]:
    pts = np.vstack([curve, curve[:1]]) if closed else curve
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=-1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    length = float(s[-1])
    if length <= 0:
        return np.repeat(curve[:1], n_points, axis=0), 0.0
    # closed curves: n_points in [0, L); open curves: n_points in [0, L]
    targets = np.arange(n_points) * length / n_points if closed else np.linspace(0.0, length, n_points)
    out = np.column_stack([np.interp(targets, s, pts[:, d]) for d in range(pts.shape[1])])
    return out, length


def area(estimate: Any, truth: Any, *, n_points: int = 1000, periodic: bool = True) -> float:
    """Area between two curves in space, ignoring their timing (paper §3.6, "area between the curves").

    Both paths are resampled to ``M = n_points`` points equally spaced in arc length, starting from their first
    samples (the bar line); with :math:`\\tilde x_k, \\tilde y_k` the resampled points and :math:`L_x, L_y` the
    path lengths,

    .. math:: A = \\frac{L_x + L_y}{2} \\cdot \\frac{1}{M} \\sum_{k=1}^{M} \\lVert \\tilde x_k - \\tilde y_k \\rVert

    i.e. the distance between arc-length-matched points integrated along the curve. For two concentric circles
    of radii :math:`r_1, r_2` (same start) this is exactly the annulus area :math:`\\pi |r_1^2 - r_2^2|`.

    Parameters
    ----------
    estimate, truth : array, shape (n_samples, n_dims)
        Paths (metres); ``periodic`` closes them (last point joins the first).
    n_points : int
        Resampling resolution.
    periodic : bool
        Whether the curves are closed.

    Returns
    -------
    float
        Square metres (unit of the inputs squared).
    """
    est, ref = _pair(estimate, truth)
    if n_points < 4:
        raise ParameterError(f"n_points must be >= 4, got {n_points}")
    a, la = _arc_resample(est, n_points, periodic)
    b, lb = _arc_resample(ref, n_points, periodic)
    return float(0.5 * (la + lb) * np.mean(np.linalg.norm(a - b, axis=-1)))


@dataclass(frozen=True)
class ExtremaMatch:
    """The truth's extrema and the estimate's matched to them, one row per extremum.

    Attributes
    ----------
    coordinate : array of int, shape (n_extrema,)
        Column of the trajectory the extremum belongs to.
    kind : array of int, shape (n_extrema,)
        +1 for a maximum, -1 for a minimum.
    true_time, estimate_time : array, shape (n_extrema,)
        Instants in seconds.
    true_amplitude, estimate_amplitude : array, shape (n_extrema,)
        Extremum value minus the mean of its own signal.
    """

    coordinate: np.ndarray
    kind: np.ndarray
    true_time: np.ndarray
    estimate_time: np.ndarray
    true_amplitude: np.ndarray
    estimate_amplitude: np.ndarray
    period: float
    periodic: bool

    @property
    def ratio(self) -> np.ndarray:
        """estimate_amplitude / true_amplitude, shape (n_extrema,); 1 is perfect, < 1 flattened."""
        return self.estimate_amplitude / self.true_amplitude

    @property
    def timing_error(self) -> np.ndarray:
        """Signed estimate_time - true_time in seconds (wrapped to ±period/2 when periodic)."""
        d = self.estimate_time - self.true_time
        if self.periodic:
            d = (d + self.period / 2) % self.period - self.period / 2
        return d


def _find_extrema(y: np.ndarray, prominence: float, periodic: bool) -> tuple[np.ndarray, np.ndarray]:
    from scipy.signal import find_peaks

    n = y.size
    out_idx: list[np.ndarray] = []
    out_kind: list[np.ndarray] = []
    for sign in (1, -1):
        sig = sign * y
        if periodic:
            peaks, _ = find_peaks(np.concatenate([sig, sig, sig]), prominence=prominence)
            peaks = peaks[(peaks >= n) & (peaks < 2 * n)] - n
        else:
            peaks, _ = find_peaks(sig, prominence=prominence)
        out_idx.append(peaks)
        out_kind.append(np.full(peaks.size, sign))
    idx = np.concatenate(out_idx)
    order = np.argsort(idx, kind="stable")
    return idx[order], np.concatenate(out_kind)[order]


def match_extrema(
    estimate: Any,
    truth: Any,
    *,
    period: float,
    periodic: bool = True,
    prominence: float = 0.1,
    search: float = 0.125,
) -> ExtremaMatch:
    """Find every prominent extremum of the truth, per coordinate, and the estimate's extremum matched to it.

    The truth's extrema of coordinate :math:`d` are its local maxima and minima whose prominence is at least
    ``prominence`` × its peak-to-peak range (circularly when ``periodic``). The matching extremum of the estimate
    for a truth maximum (minimum) at :math:`\\tau` is the estimate's maximum (minimum) over the window
    :math:`|t - \\tau| \\le` ``search`` × ``period``; its amplitude is measured from the estimate's own mean,
    :math:`a = x(t^*) - \\bar x`, as the truth's is from its own mean.

    Parameters
    ----------
    estimate, truth : array, shape (n_samples, n_dims)
        Sampled on ``t[n] = n * period / n_samples``.
    period : float
        Duration in seconds of the sampled span.
    periodic : bool
        Circular search (bar cycle) or not (one movement).
    prominence : float
        Minimum prominence of a truth extremum, as a fraction of the coordinate's range.
    search : float
        Half-width of the matching window, as a fraction of ``period``.

    Returns
    -------
    ExtremaMatch

    Raises
    ------
    DataError
        If the truth has no prominent extremum at all (a constant signal).
    """
    est, ref = _pair(estimate, truth)
    period = positive_float(period, "period")
    if not 0 < prominence < 1 or not 0 < search <= 0.5:
        raise ParameterError(
            f"need 0 < prominence < 1 and 0 < search <= 0.5, got prominence={prominence}, search={search}"
        )
    n = ref.shape[0]
    dt = period / n
    half = max(1, round(search * period / dt))
    rows: list[tuple[int, int, float, float, float, float]] = []
    for d in range(ref.shape[1]):
        y = ref[:, d]
        span = float(np.ptp(y))
        if span <= 0:
            continue
        x = est[:, d]
        idx, kinds = _find_extrema(y, prominence * span, periodic)
        for i, kind in zip(idx, kinds, strict=True):
            offsets = np.arange(-half, half + 1)
            cand = i + offsets
            if periodic:
                cand = cand % n
            else:
                cand = cand[(cand >= 0) & (cand < n)]
            j = int(cand[np.argmax(kind * x[cand])])
            rows.append((d, int(kind), i * dt, j * dt, float(y[i] - y.mean()), float(x[j] - x.mean())))
    if not rows:
        raise DataError("the truth has no prominent extremum (constant signal?); extrema metrics undefined")
    cols = list(zip(*rows, strict=True))
    return ExtremaMatch(
        coordinate=np.asarray(cols[0], dtype=np.int64),
        kind=np.asarray(cols[1], dtype=np.int64),
        true_time=np.asarray(cols[2]),
        estimate_time=np.asarray(cols[3]),
        true_amplitude=np.asarray(cols[4]),
        estimate_amplitude=np.asarray(cols[5]),
        period=period,
        periodic=periodic,
    )


def extrema_amplitude_ratio(estimate: Any, truth: Any, *, period: float, periodic: bool = True) -> float:
    """Mean amplitude ratio of the matched extrema (paper §3.6, "preservation of the extrema"); 1 is perfect.

    .. math:: R = \\frac{1}{E} \\sum_{e=1}^{E} \\frac{x_{d_e}(t^*_e) - \\bar x_{d_e}}{y_{d_e}(\\tau_e) - \\bar y_{d_e}}

    over the truth's extrema :math:`e` (coordinate :math:`d_e`, instant :math:`\\tau_e`) and the estimate's
    matched extrema :math:`t^*_e` (see :func:`match_extrema`). Below 1: the estimate flattens the extrema.

    Examples
    --------
    >>> t = np.arange(200) / 200
    >>> y = np.sin(2 * np.pi * t)[:, None]
    >>> round(extrema_amplitude_ratio(0.5 * y, y, period=1.0), 6)
    0.5
    """
    return float(np.mean(match_extrema(estimate, truth, period=period, periodic=periodic).ratio))


def extrema_amplitude_error(estimate: Any, truth: Any, *, period: float, periodic: bool = True) -> float:
    """Mean absolute deviation of the matched extrema's amplitude ratio from 1 (0 is perfect).

    .. math:: D = \\frac{1}{E} \\sum_{e=1}^{E} \\left| r_e - 1 \\right|, \\qquad r_e = \\text{ratio of extremum } e

    (see :func:`extrema_amplitude_ratio`). Unlike the mean ratio, an overshoot on one extremum and a flattening on
    another do not cancel.

    Examples
    --------
    >>> t = np.arange(200) / 200
    >>> y = np.sin(2 * np.pi * t)[:, None]
    >>> round(extrema_amplitude_error(0.5 * y, y, period=1.0), 6)
    0.5
    """
    return float(
        np.mean(np.abs(match_extrema(estimate, truth, period=period, periodic=periodic).ratio - 1.0))
    )


def extrema_timing_ms(estimate: Any, truth: Any, *, period: float, periodic: bool = True) -> float:
    """Mean absolute timing error of the matched extrema, in milliseconds (paper §3.6).

    .. math:: T = \\frac{1000}{E} \\sum_{e=1}^{E} \\lvert t^*_e - \\tau_e \\rvert

    with the differences wrapped to ±period/2 when ``periodic`` (see :func:`match_extrema`).

    Examples
    --------
    >>> t = np.arange(200) / 200
    >>> y = np.sin(2 * np.pi * t)[:, None]
    >>> round(extrema_timing_ms(np.roll(y, 4, axis=0), y, period=1.0), 6)
    20.0
    """
    match = match_extrema(estimate, truth, period=period, periodic=periodic)
    return float(1000.0 * np.mean(np.abs(match.timing_error)))


def _interp(values: np.ndarray, times: np.ndarray, period: float, periodic: bool) -> np.ndarray:
    n = values.shape[0]
    grid = np.arange(n) * period / n if periodic else np.linspace(0.0, period, n)
    return np.column_stack(
        [
            np.interp(times, grid, values[:, d], period=period if periodic else None)
            for d in range(values.shape[1])
        ]
    )


def goal_point_error(
    estimate: Any,
    truth: Any,
    *,
    period: float,
    goal_times: Any,
    periodic: bool = True,
) -> float:
    """Mean position error at the goal points, the beat instants in the bar (paper §4).

    .. math:: G = \\frac{1}{K} \\sum_{k=1}^{K} \\lVert x(g_k) - y(g_k) \\rVert

    with :math:`g_k` the goal times (``k * period / meter`` for a metronome bar), values linearly
    interpolated between samples.

    Parameters
    ----------
    estimate, truth : array, shape (n_samples, n_dims)
    period : float
        Seconds spanned by the samples.
    goal_times : array, shape (n_goals,)
        Seconds within ``[0, period)``.
    periodic : bool
        Whether the grid wraps (``t[n] = n * period / n``) or spans ``[0, period]`` inclusive.

    Returns
    -------
    float
        In the unit of the inputs.
    """
    est, ref = _pair(estimate, truth)
    period = positive_float(period, "period")
    goals = as_float_array(goal_times, "goal_times", ndim=1)
    diff = _interp(est, goals, period, periodic) - _interp(ref, goals, period, periodic)
    return float(np.mean(np.linalg.norm(diff, axis=-1)))


def _jerk(trajectory: Any, dt: float, periodic: bool) -> np.ndarray:
    x = as_float_array(trajectory, "trajectory")
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2 or x.shape[0] < 5:
        raise DataError(f"trajectory must be (n_samples >= 5, n_dims), got shape {x.shape}")
    dt = positive_float(dt, "dt")
    if periodic:
        # central 5-point stencil of the third derivative, wrapping at the bar line
        j = (np.roll(x, -2, 0) - 2 * np.roll(x, -1, 0) + 2 * np.roll(x, 1, 0) - np.roll(x, 2, 0)) / (
            2 * dt**3
        )
    else:
        # the same stencil on the interior only (two samples lost at each end)
        j = (x[4:] - 2 * x[3:-1] + 2 * x[1:-3] - x[:-4]) / (2 * dt**3)
    return np.linalg.norm(j, axis=-1)


def jerk_ms(trajectory: Any, *, dt: float, periodic: bool = True) -> float:
    """Mean squared jerk of a trajectory (paper §3.6, suitability for a robot).

    .. math:: J = \\frac{1}{N} \\sum_{i=1}^{N} \\lVert \\dddot x(i) \\rVert^2, \\quad
       \\dddot x(i) \\approx \\frac{x_{i+2} - 2x_{i+1} + 2x_{i-1} - x_{i-2}}{2\\,\\Delta t^3}

    (the central stencil wraps when ``periodic``; otherwise it skips the two samples at each end).

    Parameters
    ----------
    trajectory : array, shape (n_samples, n_dims)
        Positions (metres) sampled every ``dt`` seconds.
    dt : float
        Sample spacing in seconds.

    Returns
    -------
    float
        m²/s⁶.

    Examples
    --------
    >>> t = np.arange(1000) / 1000
    >>> round(jerk_ms(np.sin(2 * np.pi * t), dt=1e-3) / ((2 * np.pi) ** 6 / 2), 3)
    1.0
    """
    return float(np.mean(_jerk(trajectory, dt, periodic) ** 2))


def jerk_peak(trajectory: Any, *, dt: float, periodic: bool = True) -> float:
    """Peak jerk magnitude :math:`\\max_i \\lVert \\dddot x(i) \\rVert` in m/s³ (stencil as in :func:`jerk_ms`)."""
    return float(np.max(_jerk(trajectory, dt, periodic)))


def jerk_rel_error(estimate: Any, truth: Any, *, dt: float, periodic: bool = True) -> float:
    """How far the estimate's mean squared jerk is from the truth's own, relative to it (0 is exact).

    .. math:: E_J = \\left| \\frac{J(\\hat x)}{J(y)} - 1 \\right|

    with :math:`J` the mean squared jerk of :func:`jerk_ms`. :func:`jerk_ms` alone rewards any smoothing,
    down to a flattened trajectory that has lost the gesture's detail; this one asks how close the estimate
    comes to the *demonstrated* smoothness: an estimate twice as jerky as the truth and one with no jerk at all
    are equally wrong (1). It is reported beside the raw jerk, which stays as it is, and only against a
    noise-free truth (the simulator's template): a recorded demonstration's jerk is mostly its noise.

    Parameters
    ----------
    estimate, truth : array, shape (n_samples, n_dims)
        Positions (metres) sampled at the same instants, every ``dt`` seconds.
    dt : float
        Sample spacing in seconds.
    periodic : bool
        Whether the stencil wraps (a closed cycle) or skips the two samples at each end.

    Returns
    -------
    float
        :math:`E_J`, dimensionless (0 is the truth's own mean squared jerk).

    Raises
    ------
    DataError
        If the two are not sampled alike, or the truth has no jerk (a constant or linear signal).

    Examples
    --------
    >>> t = np.arange(200) / 200
    >>> y = np.sin(2 * np.pi * t)[:, None]
    >>> round(jerk_rel_error(0.5 * y, y, dt=1 / 200), 6)
    0.75
    """
    return _jerk_vs_truth(jerk_ms, estimate, truth, dt=dt, periodic=periodic)


def _jerk_vs_truth(
    measure: Callable[..., float], estimate: Any, truth: Any, *, dt: float, periodic: bool
) -> float:
    """``|measure(estimate) / measure(truth) - 1|`` for a jerk measure (:func:`jerk_ms`, :func:`jerk_peak`)."""
    est, ref = _pair(estimate, truth)
    reference = measure(ref, dt=dt, periodic=periodic)
    if not reference > 0:
        raise DataError("the truth has no jerk (constant or linear); the relative jerk error is undefined")
    return float(abs(measure(est, dt=dt, periodic=periodic) / reference - 1.0))


def jerk_peak_rel_error(estimate: Any, truth: Any, *, dt: float, periodic: bool = True) -> float:
    """How far the estimate's peak jerk is from the truth's own, relative to it (0 is exact).

    .. math:: E_P = \\left| \\frac{\\max_i \\lVert \\dddot{\\hat x}(i) \\rVert}
       {\\max_i \\lVert \\dddot y(i) \\rVert} - 1 \\right|

    The peak-jerk counterpart of :func:`jerk_rel_error` (same stencil, :func:`jerk_peak`): a flattened estimate
    (no jerk at all) is 1 off, as is one twice as jerky at its peak as the truth.

    Parameters
    ----------
    estimate, truth : array, shape (n_samples, n_dims)
        Positions (metres) sampled at the same instants, every ``dt`` seconds.
    dt : float
        Sample spacing in seconds.
    periodic : bool
        Whether the stencil wraps (a closed cycle) or skips the two samples at each end.

    Returns
    -------
    float
        :math:`E_P`, dimensionless (0 is the truth's own peak jerk).

    Raises
    ------
    DataError
        If the two are not sampled alike, or the truth has no jerk (a constant or linear signal).

    Examples
    --------
    >>> t = np.arange(200) / 200
    >>> y = np.sin(2 * np.pi * t)[:, None]
    >>> round(jerk_peak_rel_error(0.5 * y, y, dt=1 / 200), 6), round(jerk_peak_rel_error(0 * y, y, dt=1 / 200), 6)
    (0.5, 1.0)
    """
    return _jerk_vs_truth(jerk_peak, estimate, truth, dt=dt, periodic=periodic)


def fit_seconds(estimator: Any) -> float:
    """Wall-clock seconds the estimator's last ``fit`` took (its ``fit_seconds_``, measured with perf_counter).

    Raises
    ------
    NotFittedError
        If the estimator has not been fitted.
    """
    value = getattr(estimator, "fit_seconds_", None)
    if value is None:
        raise NotFittedError(f"{type(estimator).__name__} is not fitted; call fit(gestures) first")
    return float(value)
