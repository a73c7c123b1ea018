"""The key-point generaliser: DPGMM → Bakis HMM → key points → DTW → periodic non-uniform spline (§3.3–3.5).

:class:`KeypointGeneraliser` chains the pure functions of :mod:`ictus.learn` in scikit-learn style; every
intermediate is a fitted attribute, so each stage can be inspected and plotted (``ictus.render.learn_figures``).
"""

from __future__ import annotations

import logging
import time
from numbers import Integral, Real
from typing import Any, ClassVar

import numpy as np
from sklearn.utils._param_validation import Interval, StrOptions

from ictus._validate import check_random_state, seed_int
from ictus.data import Gestures
from ictus.errors import DataError, ParameterError
from ictus.learn.base import BaseGeneraliser, Progress, as_gestures
from ictus.learn.dpgmm import best_gesture, fit_dpgmm, merge_flicker, segments_of
from ictus.learn.dtw import feature_weights, mean_path_time, warp_to_reference
from ictus.learn.dtw import retime as retime_cycles
from ictus.learn.gesture import VELOCITY_SOURCES
from ictus.learn.hmm import HMMParams, bakis_transmat, baum_welch, cycle_log_likelihood, viterbi
from ictus.learn.hsmm import fit_durations, hsmm_keypoints
from ictus.learn.keypoints import (
    dtw_keypoints,
    state_boundaries,
    state_durations,
    stretch_reference,
    time_vector,
)
from ictus.learn.spline import (
    SmoothingBasis,
    fit_periodic_spline,
    gesture_from_spline,
    jerk_penalty,
    spread_about,
)

__all__ = ["KeypointGeneraliser", "as_gestures"]

logger = logging.getLogger(__name__)
STAGES = ("dpgmm", "hmm", "viterbi", "reference", "dtw", "spline")
#: Widest DTW band (samples of a bar) accepted: far beyond any bar's length, and an integer every reader accepts.
MAX_DTW_WINDOW = 10**6
#: the previous default's smoothing cut-off for bars, harmonics per *beat* (10 per 4/4 bar, 7.5 per 3/4, 5 per
#: 2/4): one number cannot serve a legato circle and a staccato box (docs/method.md). Now the ceiling of the
#: default's cut-off: the cycles may ask for more smoothing, never for less than this
SMOOTHING_PER_BEAT = 2.5
#: the default's cut-off for bars (``smoothing="risk"``): SMOOTHING_RISK_FACTOR times the cut-off, on the grid
#: SMOOTHING_RISK_GRID (harmonics per bar), that minimises Stein's unbiased estimate of the position error against
#: the cycles' population mean (``spline.smoothing_risk``), at most SMOOTHING_PER_BEAT per beat. The risk's own
#: minimum is a little smooth for the jerk (it weighs position error only); the factor was chosen on tuning takes
#: (simulator seeds 100-105, subjects 1-2, models 1-7) and checked on seeds 109-114, never the benchmark's seeds
#: 0-2. The ceiling: an artefact the alignment leaves in every cycle alike (a kink at the bar line) has no spread
#: over cycles, so the risk reads it as detail (docs/method.md, sixth session)
SMOOTHING_RISK_FACTOR = 1.25
SMOOTHING_RISK_GRID = np.arange(3.0, 24.0 + 1e-9, 0.25)
HSMM_ROUNDS = 2  # segmentations with re-estimated durations (the second changes boundaries by < 1 sample)
#: open shapes (``periodic=False``, LASA): the default refines the reference until it changes by less than
#: REFINE_TOL (RMS, relative to the reference's RMS) or REFINE_ROUNDS rounds, keeps the refined average's own time
#: axis (no retiming since issue 14's fifth session) and smooths with a cut-off of SMOOTHING_OPEN harmonics per
#: movement; chosen on ``lasa_names()[0::2]`` only (docs/method.md). The refinement starts from the key-point
#: reference and from the plain mean, and keeps the result whose training demonstrations lie closer to it (the
#: lower summed DTW cost), as a local optimiser is restarted (issue 14, seventh session; same tuning half). The
#: cut-off went 6 -> 7 in the eighth session: where demonstrations start from several places the refined average
#: passes quickly from one path to the next and a time-domain jerk penalty blurs those passages (lighter smoothing
#: was closer under DTW on all 10 multi-start tuning sets, the single-start shapes unchanged; it costs jerk)
REFINE_ROUNDS = 20
REFINE_TOL = 3e-4
SMOOTHING_OPEN = 7.0
#: the default's retiming for 4/4 bars: the mean of the cycles' inverse warps corrected to the inverse of their
#: mean warp (second order, ``dtw.mean_path_time``), the cycle-time variance kept to this many harmonics per bar;
#: chosen on tuning takes (simulator seeds 100-105, checked on 106-108; never the benchmark's seeds 0-2). Only for
#: bars of RETIME_BIAS_METER beats: on the 3/4 and 2/4 patterns it cost shape or extrema timing (docs/method.md)
RETIME_BIAS_HARMONICS = 2
RETIME_BIAS_METER = 4
#: the DTW's local distance for the default on bars: positions and velocities each scaled to unit total variance
#: (``dtw.feature_weights``). Unweighted, the velocities (m/s) outweigh the positions (m) ~20:1 at 120 BPM, and the
#: alignment follows the velocity's amplitude, which changes with each bar's local tempo; chosen on tuning takes
#: (simulator seeds 100-105, checked on 109-114; never the benchmark's seeds 0-2; docs/method.md)
DTW_FEATURES = ("raw", "balanced")


def _extrema(mean: np.ndarray, n_spatial: int, *, periodic: bool) -> list[tuple[int, int, np.ndarray]]:
    """Prominent extrema of every position channel of ``mean`` (n, d): ``(channel, sign, sample indices)``.

    Extremum: a local maximum (sign +1) or minimum (-1) with prominence >= 10 % of the channel's range (circular
    when periodic), as ``ictus.metrics.match_extrema`` defines them.
    """
    from scipy.signal import find_peaks

    n = mean.shape[0]
    found = []
    for d in range(n_spatial):
        y = mean[:, d]
        prom = 0.1 * float(np.ptp(y))
        for sign in (1, -1):
            sig = sign * y
            if periodic:
                peaks, _ = find_peaks(np.concatenate([sig, sig, sig]), prominence=prom)
                peaks = peaks[(peaks >= n) & (peaks < 2 * n)] - n
            else:
                peaks, _ = find_peaks(sig, prominence=prom)
            found.append((d, sign, peaks))
    return found


def _extrema_and_goal_times(mean: np.ndarray, g: Gestures, *, periodic: bool) -> np.ndarray:
    """Times (s from the bar line) of the prominent extrema of each position channel of ``mean`` and the goal points."""
    dt = g.bar_duration / mean.shape[0]
    found = [peaks * dt for _, _, peaks in _extrema(mean, g.n_spatial, periodic=periodic)]
    goals = g.goal_times if periodic else np.empty(0)
    return np.concatenate([*found, goals])


def _method_defaults(paper: bool, periodic: bool, meter: int = 4) -> dict[str, Any]:
    """What ``method`` sets when the options are left at ``None`` / ``"auto"`` (bars of ``meter`` beats, or open
    shapes)."""
    if paper:
        return {
            "retime": False,
            "extra_knots": False,
            "smoothing": None,
            "refine": 0,
            "refine_start": "keypoint",
            "retime_bias": None,
            "dtw_features": "raw",
        }
    if periodic:
        return {
            "retime": True,
            "extra_knots": True,
            "smoothing": "risk",
            "refine": 0,
            "refine_start": "keypoint",
            "retime_bias": RETIME_BIAS_HARMONICS if meter == RETIME_BIAS_METER else None,
            "dtw_features": "balanced",
        }
    return {
        "retime": False,
        "extra_knots": True,
        "smoothing": SMOOTHING_OPEN,
        "refine": "auto",
        "refine_start": "best",
        "retime_bias": None,
        "dtw_features": "raw",
    }


def _gesture_method(
    paper: bool,
    retime: bool,
    extra_knots: bool,
    duration_model: str,
    smoothing: Any = None,
    *,
    periodic: bool = True,
    refine: Any = 0,
    meter: int = 4,
    retime_bias: Any = None,
    refine_start: str = "keypoint",
    dtw_features: str | None = None,
) -> str:
    """The gesture's method name: ``keypoint`` (ictus's default), ``keypoint_paper`` or what was changed."""
    defaults = _method_defaults(paper, periodic, meter)
    used = {
        "retime": retime,
        "extra_knots": extra_knots,
        "smoothing": smoothing,
        "refine": refine,
        # without refinement there is nothing to start: not a change of the method
        "refine_start": refine_start if refine != 0 else defaults["refine_start"],
        # without retiming there is no timing to correct: not a change of the method
        "retime_bias": retime_bias if retime else defaults["retime_bias"],
        "dtw_features": defaults["dtw_features"] if dtw_features is None else dtw_features,
    }
    changed = [f"{k}={v}" for k, v in used.items() if v != defaults[k]]
    if duration_model != "hmm":
        changed.append(f"duration_model={duration_model}")
    return ",".join(["keypoint_paper" if paper else "keypoint", *changed])


def _fill_knots(knots: np.ndarray, span: float, spacing: float) -> np.ndarray:
    """``knots`` (s, inside ``[0, span)``) plus evenly spaced ones in every gap of at least 2 ``spacing`` (s).

    The added knots are at least ``spacing`` apart and from the given ones, so the spline's minimum knot gap
    (``clean_knots``) never drops a given knot (extrema, beats) for an added one.
    """
    import itertools

    edges = np.unique(np.r_[0.0, np.asarray(knots, dtype=np.float64), span])
    out = [edges[:-1]]
    for a, b in itertools.pairwise(edges):
        n = int(np.floor((b - a) / spacing + 1e-9))
        if n > 1:
            out.append(a + (b - a) * np.arange(1, n) / n)
    return np.unique(np.concatenate(out))[1:]  # 0 (the bar line) is the spline's own boundary knot


def _risk_cutoff(
    basis: SmoothingBasis, cycles: np.ndarray, n_spatial: int, period: float, dt: float
) -> float:
    """SMOOTHING_RISK_FACTOR x the grid cut-off (harmonics per ``period``) of least estimated position error
    (:func:`~ictus.learn.spline.smoothing_risk` on ``basis``, the spline fit's own)."""
    lams = [jerk_penalty(c / period, dt) for c in SMOOTHING_RISK_GRID]
    risk = basis.risk(cycles, lams, channels=slice(0, n_spatial))
    return SMOOTHING_RISK_FACTOR * float(SMOOTHING_RISK_GRID[int(np.argmin(risk))])


def _equal_segments(n_samples: int, n_states: int) -> tuple[np.ndarray, np.ndarray]:
    edges = np.round(np.linspace(0, n_samples, n_states + 1)).astype(np.int64)
    return edges[:-1], np.diff(edges)


class KeypointGeneraliser(BaseGeneraliser):
    """Learn a generalised gesture with the key-point method (paper §3.3–3.5, or ictus's improved default).

    Parameters
    ----------
    max_components : int
        Upper bound on DPGMM components (truncation of the Dirichlet process); see
        :func:`~ictus.learn.dpgmm.fit_dpgmm`.
    n_states : int, optional
        Force the number of HMM states. Default: the number of segments of the best gesture (Eq. 3). When
        forced, the best gesture is cut into ``n_states`` equal segments whose pooled samples (over all cycles)
        initialise the emissions, and Eq. 4 uses their durations.
    min_segment : int
        Runs of the best gesture's labels shorter than this (samples) are merged into a neighbour
        (:func:`~ictus.learn.dpgmm.merge_flicker`).
    dtw_window : int, optional
        Sakoe–Chiba band in samples for the DTW (``None`` = unconstrained).
    dtw_slope : float, optional
        Non-diagonal step penalty of the DTW (soft slope constraint), in units of its local distance (so of the
        weighted one with ``dtw_features="balanced"``); ``None`` = 0.
    dtw_features : {"auto", "raw", "balanced"}
        The DTW's local distance. ``"raw"``: Euclidean over the channels as they are (the paper; positions in m,
        velocities in m/s, so the velocities rule it). ``"balanced"``: positions and velocities each scaled to
        unit total variance over the cycles (:func:`~ictus.learn.dtw.feature_weights`). ``"auto"`` (default):
        ``"balanced"`` for bars with ``method="ictus"``, ``"raw"`` for ``"paper"`` and for open shapes (not
        measured on LASA). On the simulator's tuning takes it brought the peak jerk to within one sd of the
        best baseline's on every model with shape and goal points better (``docs/method.md``).
    velocity_source : {"fitted", "derivative"}
        Velocity target the gesture gives a robot: the separately fitted velocity channels (default, as in the
        paper) or the time derivative of the position spline. On the simulator the fitted channels are 30–50 %
        closer to the true velocity and a PD-tracked robot ends closer to the true gesture with less jerk;
        the derivative is consistent with the position target by construction (``docs/method.md``).
    periodic : bool
        Periodic spline (conducting bars) or open (non-periodic shapes such as LASA).
    hmm_iter : int
        Maximum Baum–Welch iterations.
    hmm_backend : {"numpy", "hmmlearn"}
        Baum–Welch implementation (same result; numpy is faster).
    hmm_max_cycles : int or None
        Baum–Welch trains on at most this many cycles, evenly spread over the take (default 500; ``None`` = all).
        The paper's 38 cycles are all used; on an archive-scale take (10,000 bars) it bounds the EM's time, which
        otherwise grows with the cycles *and* with the iterations a larger set needs (``docs/method.md``). Viterbi,
        the reference's likelihood, DTW and the spline always use every cycle.
    method : {"ictus", "paper"}
        ``"paper"``: exactly the paper's method (every cycle on the reference cycle's time axis, knots at the
        time vector only). ``"ictus"`` (default): the variant that wins the benchmark (``docs/benchmark.md``):
        ``retime`` and ``extra_knots`` on, a jerk-penalised spline; for open shapes (``periodic=False``) the
        reference is refined until it stops changing and the spline fitted on its own time axis instead of
        retimed. ``retime``, ``retime_bias``, ``extra_knots``, ``refine`` and ``smoothing`` left at ``None`` /
        ``"auto"`` follow ``method`` (and ``periodic``); a value overrides it.
    retime : bool or None
        After DTW, move the warped cycles from the reference cycle's own timing to the population's mean timing
        (:func:`~ictus.learn.dtw.retime`) before the spline fit, and the knots with them. On the simulator this
        halves the shape RMSE (``docs/method.md``). ``None``: on for ``method="ictus"`` on bars, off for open
        shapes (on LASA the refined reference's own time axis is held out better, above all where the
        demonstrations take different paths; ``docs/method.md``) and for ``"paper"``.
    retime_bias : "auto", int or None
        With ``retime``: the mean of the cycles' DTW times of each reference sample is the mean of their
        *inverse* warps, biased (Jensen, second order in the warps' spread) against the inverse of their mean
        warp; an integer ``k`` removes that term, the cycle-time variance kept to ``k`` harmonics of the bar
        (:func:`~ictus.learn.dtw.mean_path_time`). ``None``: the plain mean. ``"auto"`` (default):
        ``RETIME_BIAS_HARMONICS`` = 2 for 4/4 bars with ``method="ictus"``; ``None`` for other meters (on the
        3/4 and 2/4 patterns it cost shape or extrema timing), for ``"paper"`` and for open shapes (not measured
        on LASA). On 4/4 tuning takes (simulator models 1-5, seeds 100-105) it lowered the extrema timing error
        and the shape RMSE on every model (``docs/method.md``).
    duration_model : {"hmm", "hsmm"}
        ``"hmm"``: key points and time vector from the Bakis HMM's Viterbi paths (paper). ``"hsmm"``: explicit
        Gaussian state durations (paper §5's hidden semi-Markov model; :mod:`ictus.learn.hsmm`) estimated from
        the Viterbi durations, then every cycle segmented by the segmental Viterbi with the HMM's emissions and
        those durations (durations re-estimated from the segmentations, twice); its boundaries are the key
        points, its mean boundaries the time vector, its best-scoring cycle the reference.
    refine : int or "auto"
        Iterative reference refinement: this many times, the aligned mean becomes the reference and every cycle
        is aligned to it again (DTW barycenter averaging's update, started from the key-point reference; with
        ``retime`` the cycles are retimed once, from the last alignment); 0 = off. ``"auto"`` (default):
        off for periodic bars (measured no better on the simulator, ``docs/method.md``) and for
        ``method="paper"``; for open shapes with ``method="ictus"``, until the reference changes by less than
        ``REFINE_TOL`` = 0.03 % (RMS, relative) or ``REFINE_ROUNDS`` = 20 rounds (on LASA it brings the held-out
        time-warped error to within 2 % of DBA's; ``docs/method.md``). ``refine_changes_`` records each round's
        change.
    refine_start : {"auto", "keypoint", "mean", "best"}
        Where the refinement starts (ignored without it): the key-point reference (the paper's), the plain
        mean of the cycles (where DBA starts), or both, keeping the refined reference with the lower summed
        DTW cost of the cycles to it (the objective both updates lower: they are local optimisers and stop in
        different minima where demonstrations start from several places). ``"auto"`` (default): ``"best"``
        for open shapes with ``method="ictus"``, ``"keypoint"`` otherwise (chosen on ``lasa_names()[0::2]``,
        ``docs/method.md``). ``refine_start_`` records the start kept, ``refine_costs_`` each start's cost.
    extra_knots : bool or None
        Add knots at the prominent extrema of the aligned mean's position channels and at the goal points
        (beats), to the state-transition knots: HMM state changes do not fall on the extrema the paper wants
        the non-uniform knots to keep (``docs/method.md``).
    smoothing : "auto", float or None
        The spline fit. ``None``: least squares on the knots (the paper). A number ``h``: a penalty on the
        integrated squared jerk that halves the ``h``-th harmonic of the bar and passes the lower ones
        (:func:`~ictus.learn.spline.fit_smoothing_spline`, :func:`~ictus.learn.spline.jerk_penalty`; the HMM,
        extrema and beat knots stay knots, ``knot_spacing`` adds more). ``"risk"``: the cut-off read from the
        cycles, ``SMOOTHING_RISK_FACTOR`` (1.25) times the one on ``SMOOTHING_RISK_GRID`` (3-24 harmonics) that
        minimises Stein's unbiased estimate of the position error against the cycles' population mean
        (:func:`~ictus.learn.spline.smoothing_risk`), for bars at most ``SMOOTHING_PER_BEAT`` (2.5) per beat;
        ``smoothing_cutoff_`` records it. ``"auto"`` (default)
        follows ``method``: ``"risk"`` for bars with ``"ictus"``, ``SMOOTHING_OPEN`` = 7 per movement for open shapes, ``None`` for
        ``"paper"``. A fixed cut-off per bar (10 per 4/4 bar, the previous default) cannot serve a legato circle
        (no content above the 6th harmonic) and a staccato box (which needs 12): on tuning takes (not the
        benchmark's) the risk's choice took the mean squared jerk's distance to the truth's from 11 % to 6 % on
        average, 31.5 → 8.2 % on the circle (``docs/method.md``).
    knot_spacing : int or None
        With smoothing: knots added evenly in every gap between the key-point knots wider than this many samples
        (default 2; the penalty, not the knot count, sets the smoothness). ``None``: the key-point knots only.
    random_state : None, int or numpy Generator
        Seeds the DPGMM (the only random step).

    Attributes
    ----------
    dpgmm_ : Mixture
        Effective DPGMM components.
    best_index_ : int
        m*, the best gesture by Eq. 3; ``best_scores_`` (n_cycles,) its criterion for every cycle.
    segments_ : Segments
        Segments of m* (after the flicker guard).
    n_states_ : int
    hmm_ : BaumWelchResult
        Trained Bakis HMM (``hmm_.params``) and its training history.
    states_ : array of int, shape (n_cycles, n_samples)
        Viterbi path of every cycle.
    keypoints_ : array of int, shape (n_cycles, n_states_ - 1)
        HMM key points: sample index where each state after the first begins, per cycle.
    time_vector_ : array, shape (n_states_ - 1,)
        Mean transition times in seconds inside the bar.
    reference_index_ : int
        Cycle with the highest HMM log-likelihood; ``reference_`` (n_samples, n_dims) its time-stretched copy
        (with refinement: the last refined reference, which every cycle is aligned to).
    warped_ : array, shape (n_cycles, n_samples, n_dims)
        Every cycle DTW-warped onto the reference; ``paths_`` the DTW paths.
    dtw_weights_ : array, shape (n_dims,) or None
        The channel weights of the DTW's local distance (``dtw_features="balanced"``), None when unweighted.
    mean_time_ : array, shape (n_samples,) or None
        With ``retime``: the population's mean time (samples) of every reference sample (with ``retime_bias``,
        corrected to the inverse of the mean warp).
    fit_values_ : array, shape (n_cycles, n_samples, n_dims)
        What the spline was fitted to: ``warped_``, or its retimed version.
    dtw_keypoints_ : array, shape (n_cycles, n_states_ - 1, n_dims)
        Values of ``fit_values_`` at the knots (the time vector, retimed with ``retime``).
    gesture_ : GeneralisedGesture
        The result (``method='keypoint'``, or ``'keypoint_retimed'`` with ``retime``).
    fit_seconds_ : float
        Wall-clock seconds of the whole :meth:`fit` (the timing attribute every generaliser has).
    stage_seconds_ : dict of str to float
        Wall-clock seconds spent in each stage and ``total``.
    refine_changes_ : array, shape (n_rounds,)
        Relative RMS change of the reference in each refinement round (empty without refinement; of the start
        kept).
    refine_start_ : str
        The refinement start kept (``"keypoint"`` or ``"mean"``; ``"keypoint"`` without refinement);
        ``refine_costs_`` (dict) the summed DTW cost of the cycles to each start's refined reference (empty
        without refinement).
    jerk_penalty_ : float
        The jerk-penalty weight of the spline fit (0 without smoothing).
    smoothing_cutoff_ : float or None
        The cut-off of that penalty, harmonics per bar (per movement for open shapes); None without smoothing.
    stage_cpu_seconds_ : dict of str to float
        The same in CPU seconds of this process (less sensitive to other jobs on a shared machine).
    """

    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "max_components": [Interval(Integral, 1, None, closed="left")],
        "n_states": [Interval(Integral, 2, None, closed="left"), None],
        "min_segment": [Interval(Integral, 1, None, closed="left")],
        "dtw_window": [Interval(Integral, 0, MAX_DTW_WINDOW, closed="both"), None],
        "dtw_slope": [Interval(Real, 0, None, closed="left"), None],
        "dtw_features": [StrOptions({"auto", *DTW_FEATURES})],
        "velocity_source": [StrOptions(set(VELOCITY_SOURCES))],
        "periodic": ["boolean"],
        "hmm_iter": [Interval(Integral, 1, None, closed="left")],
        "hmm_backend": [StrOptions({"numpy", "hmmlearn"})],
        "hmm_max_cycles": [Interval(Integral, 3, None, closed="left"), None],
        "method": [StrOptions({"ictus", "paper"})],
        "retime": ["boolean", None],
        "retime_bias": [StrOptions({"auto"}), Interval(Integral, 1, None, closed="left"), None],
        "duration_model": [StrOptions({"hmm", "hsmm"})],
        "refine": [Interval(Integral, 0, None, closed="left"), StrOptions({"auto"})],
        "refine_start": [StrOptions({"auto", "keypoint", "mean", "best"})],
        "extra_knots": ["boolean", None],
        "smoothing": [StrOptions({"auto", "risk"}), Interval(Real, 0, None, closed="neither"), None],
        "knot_spacing": [Interval(Integral, 2, None, closed="left"), None],
        "random_state": [Interval(Integral, 0, None, closed="left"), np.random.Generator, None],
    }

    def __init__(
        self,
        *,
        max_components: int = 10,
        n_states: int | None = None,
        min_segment: int = 3,
        dtw_window: int | None = None,
        dtw_slope: float | None = None,
        dtw_features: str = "auto",
        velocity_source: str = "fitted",
        periodic: bool = True,
        hmm_iter: int = 50,
        hmm_backend: str = "numpy",
        hmm_max_cycles: int | None = 500,
        method: str = "ictus",
        retime: bool | None = None,
        retime_bias: int | str | None = "auto",
        duration_model: str = "hmm",
        refine: int | str = "auto",
        refine_start: str = "auto",
        extra_knots: bool | None = None,
        smoothing: str | float | None = "auto",
        knot_spacing: int | None = 2,
        random_state: Any = None,
    ) -> None:
        self.max_components = max_components
        self.n_states = n_states
        self.min_segment = min_segment
        self.dtw_window = dtw_window
        self.dtw_slope = dtw_slope
        self.dtw_features = dtw_features
        self.velocity_source = velocity_source
        self.periodic = periodic
        self.hmm_iter = hmm_iter
        self.hmm_backend = hmm_backend
        self.hmm_max_cycles = hmm_max_cycles
        self.method = method
        self.retime = retime
        self.retime_bias = retime_bias
        self.duration_model = duration_model
        self.refine = refine
        self.refine_start = refine_start
        self.extra_knots = extra_knots
        self.smoothing = smoothing
        self.knot_spacing = knot_spacing
        self.random_state = random_state

    # -- fitting ------------------------------------------------------------------------------------------
    def _fit(self, g: Gestures, progress: Progress) -> None:
        """Fit (after :meth:`BaseGeneraliser.fit` validated the parameters and turned ``X`` into Gestures).

        Raises
        ------
        DataError
            Constant signal, or a best gesture with a single segment (give ``n_states``).
        ParameterError
            ``n_states`` too many for the samples per cycle.
        """
        from ictus.learn._threads import one_thread

        # every matrix here is tiny (4x4 covariances, 10x10 transitions): OpenBLAS's thread hand-off costs more
        # than the arithmetic, 8x more for the DPGMM on a busy 2-core machine (docs/method.md)
        with one_thread("blas"):
            self._fit_stages(g, progress)

    def _fit_stages(self, g: Gestures, progress: Progress) -> None:
        min_segment = int(self.min_segment)
        paper = self.method == "paper"
        auto = _method_defaults(paper, bool(self.periodic), int(g.meter))
        retime = auto["retime"] if self.retime is None else bool(self.retime)
        extra_knots = auto["extra_knots"] if self.extra_knots is None else bool(self.extra_knots)
        smoothing = auto["smoothing"] if self.smoothing == "auto" else self.smoothing
        refine = auto["refine"] if self.refine == "auto" else int(self.refine)
        refine_start = auto["refine_start"] if self.refine_start == "auto" else str(self.refine_start)
        retime_bias = auto["retime_bias"] if self.retime_bias == "auto" else self.retime_bias
        retime_bias = None if retime_bias is None else int(retime_bias)
        dtw_features = auto["dtw_features"] if self.dtw_features == "auto" else str(self.dtw_features)
        hmm_iter = int(self.hmm_iter)
        if self.n_states is not None:
            if self.n_states > g.n_samples // 2:
                raise ParameterError(
                    f"n_states={self.n_states} is too many for {g.n_samples} samples per cycle"
                )
        rng = check_random_state(self.random_state)
        x = np.array(g.data)  # (n_cycles, n, d), writable
        n_cycles, n_samples, n_dims = x.shape
        dt = g.bar_duration / n_samples  # [s/sample]
        times: dict[str, float] = {}
        cpu: dict[str, float] = {}
        done = 0
        cpu_start = cpu0 = time.process_time()

        def tick(stage: str, start: float) -> float:
            nonlocal done, cpu_start
            now = time.perf_counter()
            times[stage] = now - start
            cpu_now = time.process_time()
            cpu[stage] = cpu_now - cpu_start
            cpu_start = cpu_now
            done += 1
            if progress is not None:
                progress("learn", done, len(STAGES))
            return now

        t0 = start = time.perf_counter()
        # 1. DPGMM, best gesture (Eq. 3), segments → number of states
        mixture = fit_dpgmm(
            x.reshape(-1, n_dims), max_components=self.max_components, random_state=seed_int(rng)
        )
        best, scores = best_gesture(x, mixture)
        log_prob = mixture.log_prob(x[best])
        labels = merge_flicker(np.argmax(log_prob, axis=1), log_prob, min_length=min_segment)
        segments = segments_of(labels)
        if self.n_states is None:
            n_states = segments.n_segments
            if n_states < 2:
                raise DataError(
                    f"the best gesture has a single segment (DPGMM found {mixture.n_components} effective "
                    "component(s)); pass n_states (ictus learn --states N) or raise max_components"
                )
            lengths = segments.lengths
            means = mixture.means[segments.labels]
            covars = mixture.covariances[segments.labels]
        else:
            n_states = int(self.n_states)
            starts, lengths = _equal_segments(n_samples, n_states)
            means = np.empty((n_states, n_dims))
            covars = np.empty((n_states, n_dims, n_dims))
            for i, (s0, ln) in enumerate(zip(starts, lengths, strict=True)):
                pool = x[:, s0 : s0 + ln].reshape(-1, n_dims)
                means[i] = pool.mean(axis=0)
                covars[i] = np.cov(pool, rowvar=False) + 1e-6 * np.diag(x.reshape(-1, n_dims).var(axis=0))
        start = tick("dpgmm", start)

        # 2. Bakis HMM: pi fixed, Eq. 4 transitions, emissions from the DPGMM, Baum–Welch on all cycles
        init = HMMParams(
            startprob=np.eye(n_states)[0], transmat=bakis_transmat(lengths), means=means, covars=covars
        )
        limit = self.hmm_max_cycles
        if limit is None or n_cycles <= limit:
            train = x
        else:  # evenly spread over the take, so slow drifts are represented
            train = x[np.unique(np.round(np.linspace(0, n_cycles - 1, int(limit))).astype(np.int64))]
        hmm = baum_welch(train, init, n_iter=hmm_iter, backend=self.hmm_backend)
        if train is x:
            cycle_ll = hmm.cycle_log_likelihood
        else:
            cycle_ll = cycle_log_likelihood(x, hmm.params)
        start = tick("hmm", start)

        # 3. Viterbi key points and the time vector
        states, _ = viterbi(x, hmm.params)
        keypoints = state_boundaries(states, n_states)
        markers = time_vector(states, n_states, dt)  # [s]
        durations = None
        if self.duration_model == "hsmm":
            # explicit Gaussian durations (paper §5), first from the Viterbi paths, then from the HSMM's own
            # segmentations; its segment starts are the key points, the mean boundaries the time vector
            durations = fit_durations(state_durations(states, n_states))
            for _ in range(HSMM_ROUNDS):
                keypoints, cycle_ll = hsmm_keypoints(x, hmm.params, durations)
                durations = fit_durations(np.diff(keypoints, axis=1, prepend=0, append=n_samples))
            markers = keypoints.mean(axis=0) * dt
        start = tick("viterbi", start)

        # 4. Reference: the most likely cycle, stretched so its key points land on the time vector
        ref_index = int(np.argmax(cycle_ll))
        reference = stretch_reference(
            x[ref_index], keypoints[ref_index], markers / dt, periodic=self.periodic
        )
        start = tick("reference", start)

        # 5. DTW of every cycle onto the reference (refined: the aligned mean becomes the reference, as DBA
        # updates its average); then the population's mean timing (retime) and the DTW key points
        costs: dict[str, float] = {}
        weights = feature_weights(x, g.n_spatial) if dtw_features == "balanced" else None
        if refine == 0:
            warped, paths = warp_to_reference(
                x, reference, window=self.dtw_window, slope=self.dtw_slope, weights=weights
            )
            changes: list[float] = []
            start_kept = "keypoint"
        else:
            starts = {"keypoint": reference, "mean": x.mean(axis=0)}
            names = ["keypoint", "mean"] if refine_start == "best" else [refine_start]
            results = {name: self._refine(x, starts[name], refine, weights) for name in names}
            costs = {name: results[name][4] for name in names}
            start_kept = min(names, key=lambda name: costs[name])  # ties keep the key-point reference
            reference, warped, paths, changes, _ = results[start_kept]
        if retime:
            mean_time = mean_path_time(paths, n_samples, bias_harmonics=retime_bias)  # [samples]
            fit_values = retime_cycles(warped, mean_time)
            grid = np.arange(n_samples, dtype=np.float64)
            knot_times = np.interp(markers / dt, grid, mean_time) * dt  # [s]
        else:
            mean_time = None
            fit_values = warped
            knot_times = markers
        spline_knots = knot_times
        if extra_knots:  # spline knots only: the key points (time vector) stay the state transitions
            spline_knots = np.union1d(
                knot_times, _extrema_and_goal_times(fit_values.mean(axis=0), g, periodic=self.periodic)
            )
        dtw_kp = dtw_keypoints(fit_values, knot_times / dt)
        start = tick("dtw", start)

        # 6. Periodic cubic spline with knots at the time vector, fitted to the warped cycles
        period = g.bar_duration if self.periodic else float(g.t[-1] - g.t[0])
        params = self.get_params(deep=False)
        if not isinstance(params["random_state"], int | None):
            params["random_state"] = None  # a Generator is not JSON
        knot_span = g.bar_duration if self.periodic else None
        if smoothing is None:  # the paper's least-squares fit on the key-point knots
            lam = None
            knots, coefs = fit_periodic_spline(
                g.t, fit_values, spline_knots + g.t[0], knot_span, periodic=self.periodic
            )
        else:
            if self.knot_spacing is not None:
                spline_knots = _fill_knots(spline_knots, period, int(self.knot_spacing) * dt)
            # one Demmler-Reinsch basis serves the risk (when the cut-off is read from it) and the fit
            basis = SmoothingBasis(g.t, spline_knots + g.t[0], knot_span, periodic=self.periodic)
            if smoothing == "risk":  # the cut-off the cycles' spread supports, then a little more detail
                cutoff = _risk_cutoff(basis, fit_values, g.n_spatial, period, dt)
                if self.periodic:
                    cutoff = min(cutoff, SMOOTHING_PER_BEAT * int(g.meter))
            else:
                cutoff = float(smoothing)
            lam = jerk_penalty(cutoff / period, dt)
            knots, coefs = basis.fit(fit_values, lam)
        self.jerk_penalty_ = 0.0 if lam is None else lam
        self.smoothing_cutoff_ = None if lam is None else cutoff
        # variance along the gesture: the aligned cycles' spread around the trajectory, per sample and channel
        spread = spread_about(g.t, fit_values, knots, coefs, periodic=self.periodic)
        gesture = gesture_from_spline(
            knots,
            coefs,
            spread=spread,
            period=period,
            channels=g.channels,
            meter=g.meter,
            keypoint_times=knot_times,
            periodic=self.periodic,
            velocity_source=self.velocity_source,
            method=_gesture_method(
                paper,
                retime,
                extra_knots,
                self.duration_model,
                smoothing,
                periodic=bool(self.periodic),
                refine=refine,
                meter=int(g.meter),
                retime_bias=retime_bias,
                refine_start=refine_start,
                dtw_features=dtw_features,
            ),
            metadata={
                "n_cycles": n_cycles,
                "n_states": n_states,
                "dpgmm_components": mixture.n_components,
                "best_gesture": best,
                "reference_cycle": ref_index,
                **({"refine_start": start_kept} if refine != 0 else {}),
                "params": params,
                # provenance of the demonstrations (model, subject …) when the gestures carry it
                **{k: g.metadata[k] for k in ("model", "model_name", "subject", "seed") if k in g.metadata},
            },
        )
        tick("spline", start)
        times["total"] = time.perf_counter() - t0
        cpu["total"] = time.process_time() - cpu0

        self.gestures_shape_ = (n_cycles, n_samples, n_dims)
        self.t_ = np.array(g.t)
        self.bar_duration_ = g.bar_duration
        self.channels_ = g.channels
        self.dpgmm_ = mixture
        self.best_index_ = best
        self.best_scores_ = scores
        self.segments_ = segments
        self.n_states_ = n_states
        self.hmm_init_ = init
        self.hmm_ = hmm
        self.states_ = states
        self.keypoints_ = keypoints
        self.time_vector_ = markers
        self.reference_index_ = ref_index
        self.reference_ = reference
        self.warped_ = warped
        self.paths_ = paths
        self.dtw_weights_ = weights
        self.mean_time_ = mean_time
        self.fit_values_ = fit_values
        self.refine_changes_ = np.asarray(changes)
        self.refine_start_ = start_kept
        self.refine_costs_ = costs
        self.dtw_keypoints_ = dtw_kp
        self.gesture_ = gesture
        self.stage_seconds_ = times
        self.stage_cpu_seconds_ = cpu
        logger.info("learned %d states from %d cycles in %.3f s", n_states, n_cycles, times["total"])

    def _refine(
        self, x: np.ndarray, reference: np.ndarray, refine: int | str, w: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, list[np.ndarray], list[float], float]:
        """Refine ``reference``: the aligned mean becomes the reference and every cycle is aligned to it again
        (DBA's update), ``refine`` times or (``"auto"``) until it changes by less than ``REFINE_TOL``.

        Returns the last reference, the cycles warped onto it, their paths, each round's relative RMS change
        and the summed DTW cost of the cycles to the last reference (local distances along the paths, Eq. 5;
        with the channel weights ``w`` when given).
        """
        warped, paths = warp_to_reference(
            x, reference, window=self.dtw_window, slope=self.dtw_slope, weights=w
        )
        changes: list[float] = []
        for _ in range(REFINE_ROUNDS if refine == "auto" else int(refine)):
            new_reference = warped.mean(axis=0)
            scale = max(float(np.sqrt(np.mean(reference**2))), np.finfo(float).tiny)
            changes.append(float(np.sqrt(np.mean((new_reference - reference) ** 2))) / scale)
            reference = new_reference
            warped, paths = warp_to_reference(
                x, reference, window=self.dtw_window, slope=self.dtw_slope, weights=w
            )
            if refine == "auto" and changes[-1] < REFINE_TOL:
                break
        scale = 1.0 if w is None else w
        cost = sum(
            float(np.linalg.norm((c[p[:, 0]] - reference[p[:, 1]]) * scale, axis=1).sum())
            for c, p in zip(x, paths, strict=True)
        )
        return reference, warped, paths, changes, cost

    # -- after fitting ------------------------------------------------------------------------------------
    def log_likelihood(self, gestures: Gestures | np.ndarray, *, bar_duration: float | None = None) -> float:
        """Mean HMM log-likelihood per sample of ``gestures`` under the trained model (higher is better).

        (Before issue 14 this was ``score``; ``score`` is now the trajectory error of :class:`BaseGeneraliser`.)
        """
        self._check_fitted()
        from ictus.learn.hmm import emission_log_prob, forward_backward

        g = as_gestures(gestures, bar_duration=bar_duration)
        if g.data.shape[2] != self.gestures_shape_[2]:
            raise DataError(f"gestures have {g.data.shape[2]} channels, the model {self.gestures_shape_[2]}")
        p = self.hmm_.params
        ll, _, _ = forward_backward(emission_log_prob(np.array(g.data), p), p.startprob, p.transmat)
        return float(ll.sum() / (g.n_cycles * g.n_samples))

    def velocity_consistency(self) -> dict[str, float]:
        """How far the fitted velocity channels are from the derivative of the position spline.

        Returns RMS of each (m/s) over one bar sampled at the training rate, their RMS difference, and that
        difference relative to the RMS speed (the numbers behind ``velocity_source``; ``docs/method.md``).
        """
        self._check_fitted()
        g = self.gesture_
        t = self.t_
        fitted = g.fitted_velocity(t)
        deriv = g.derivative_velocity(t)
        diff = float(np.sqrt(np.mean(np.sum((fitted - deriv) ** 2, axis=-1))))
        speed = float(np.sqrt(np.mean(np.sum(deriv**2, axis=-1))))
        data_vel = self.warped_[..., g.n_spatial :].mean(axis=0)
        return {
            "rms_fitted": float(np.sqrt(np.mean(np.sum(fitted**2, axis=-1)))),
            "rms_derivative": speed,
            "rms_difference": diff,
            "relative_difference": diff / speed if speed > 0 else float("nan"),
            "rmse_fitted_vs_warped_mean": float(np.sqrt(np.mean(np.sum((fitted - data_vel) ** 2, axis=-1)))),
            "rmse_derivative_vs_warped_mean": float(
                np.sqrt(np.mean(np.sum((deriv - data_vel) ** 2, axis=-1)))
            ),
        }
