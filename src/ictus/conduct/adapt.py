"""Goal-point adaptation: stretch a one-bar gesture so that its goal points land on the beats of a piece (§4).

The time map τ(t) from music time to gesture time is piecewise linear (paper Fig. 13) or a monotone C¹
cubic (``timing="smooth"``); position and velocity follow it, and the amplitude follows the loudness.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ictus._validate import as_float_array, positive_float
from ictus.errors import DataError, ParameterError
from ictus.learn.gesture import GeneralisedGesture
from ictus.music.types import Beats, Trajectory

logger = logging.getLogger(__name__)

TIMINGS = ("linear", "smooth")
EDGES = ("extrapolate", "hold")
#: Default floor and ceiling of the loudness gain (fraction of the learned amplitude).
GAIN_LIMITS = (0.25, 2.0)
_GAIN_STEP_S = 1e-4  # central-difference step for the derivative of a callable gain [s]


@dataclass(frozen=True, eq=False)
class TimeMap:
    """Monotone map from music time ``t`` (s) to gesture time ``τ`` (s), through one knot per beat.

    Parameters
    ----------
    beat_times : array, shape (n_beats,)
        Knot abscissae: the beat times of the music (s).
    gesture_times : array, shape (n_beats,)
        Knot ordinates: the unwrapped goal-point times of the gesture (s); ``τ mod period`` is the bar phase.
    timing : {"linear", "smooth"}
        Piecewise-linear (paper) or monotone cubic Hermite with PCHIP slopes (C¹: no velocity jumps).
    edges : {"extrapolate", "hold"}
        Before the first / after the last beat, keep moving at the edge tempo, or stand still on the goal point.
    """

    beat_times: np.ndarray
    gesture_times: np.ndarray
    timing: str = "linear"
    edges: str = "extrapolate"

    def __post_init__(self) -> None:
        if not isinstance(self.timing, str) or self.timing not in TIMINGS:
            raise ParameterError(f"timing must be one of {TIMINGS}, got {self.timing!r}")
        if not isinstance(self.edges, str) or self.edges not in EDGES:
            raise ParameterError(f"edges must be one of {EDGES}, got {self.edges!r}")
        bt = as_float_array(self.beat_times, "beat_times", ndim=1)
        gt = as_float_array(self.gesture_times, "gesture_times", shape=(bt.size,))
        if bt.size < 2:
            raise DataError(f"a time map needs at least 2 beats, got {bt.size}")
        if (np.diff(bt) <= 0).any() or (np.diff(gt) <= 0).any():
            raise DataError("beat_times and gesture_times must both be strictly increasing")
        for name, arr in (("beat_times", bt), ("gesture_times", gt)):
            arr = arr.copy()
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)

    # -- the map -------------------------------------------------------------------------------------------
    @property
    def slopes(self) -> np.ndarray:
        """dτ/dt on each beat interval, shape (n_beats - 1,): gesture seconds per music second."""
        return np.diff(self.gesture_times) / np.diff(self.beat_times)

    @property
    def _knot_slopes(self) -> np.ndarray:
        """dτ/dt at the knots for the smooth map: PCHIP (Fritsch–Carlson) inside, the end secants at the ends."""
        from scipy.interpolate import PchipInterpolator

        d = PchipInterpolator(self.beat_times, self.gesture_times)(self.beat_times, 1)
        m = self.slopes
        d[0], d[-1] = m[0], m[-1]  # edge tempo = first/last interval: C¹ with the linear extrapolation
        return d

    def evaluate(self, t: Any, *, nu: int = 0) -> np.ndarray:
        """τ(t) (``nu=0``), dτ/dt (``nu=1``) or d²τ/dt² (``nu=2``) at music times ``t`` (s), shape ``t.shape``."""
        if nu not in (0, 1, 2):
            raise ParameterError(f"nu must be 0, 1 or 2, got {nu!r}")
        t = as_float_array(t, "t", allow_empty=True)
        bt, gt = self.beat_times, self.gesture_times
        n = bt.size
        seg = np.clip(np.searchsorted(bt, t, side="right") - 1, 0, n - 2)
        inside = (t >= bt[0]) & (t <= bt[-1])
        if self.timing == "linear":
            m = self.slopes[seg]
            out = (gt[seg] + m * (t - bt[seg]), m, np.zeros_like(t))[nu]
        else:
            # cubic Hermite on each interval with knot slopes d (vectorised, no scipy object per call)
            d = self._knot_slopes
            h = bt[seg + 1] - bt[seg]
            s = (t - bt[seg]) / h
            y0, y1, d0, d1 = gt[seg], gt[seg + 1], d[seg] * h, d[seg + 1] * h
            if nu == 0:
                h00, h10, h01, h11 = (
                    2 * s**3 - 3 * s**2 + 1,
                    s**3 - 2 * s**2 + s,
                    -2 * s**3 + 3 * s**2,
                    s**3 - s**2,
                )
                cubic = h00 * y0 + h10 * d0 + h01 * y1 + h11 * d1
            elif nu == 1:
                h00, h10, h01, h11 = (
                    6 * s**2 - 6 * s,
                    3 * s**2 - 4 * s + 1,
                    -6 * s**2 + 6 * s,
                    3 * s**2 - 2 * s,
                )
                cubic = (h00 * y0 + h10 * d0 + h01 * y1 + h11 * d1) / h
            else:
                h00, h10, h01, h11 = 12 * s - 6, 6 * s - 4, -12 * s + 6, 6 * s - 2
                cubic = (h00 * y0 + h10 * d0 + h01 * y1 + h11 * d1) / h**2
            # outside the beats: straight line at the edge tempo (end slopes are the end secants)
            m_end = np.where(t < bt[0], self.slopes[0], self.slopes[-1])
            t_ref = np.where(t < bt[0], bt[0], bt[-1])
            g_ref = np.where(t < bt[0], gt[0], gt[-1])
            lin = (g_ref + m_end * (t - t_ref), m_end, np.zeros_like(t))[nu]
            out = np.where(inside, cubic, lin)
        if self.edges == "hold":
            outside = ~inside
            if nu == 0:
                out = np.where(t < bt[0], gt[0], np.where(t > bt[-1], gt[-1], out))
            else:
                out = np.where(outside, 0.0, out)
        return out

    def __call__(self, t: Any) -> np.ndarray:
        return self.evaluate(t)


def goal_times_for(gesture: GeneralisedGesture, beats: Beats) -> np.ndarray:
    """Unwrapped gesture time of each beat's goal point (s), shape (n_beats,).

    Beat ``k`` of the bar (``beat_in_bar``) is the gesture's goal point ``(k - 1) * period / meter``; a bar can
    start anywhere (pickups). Between consecutive beats the gesture advances by ``((Δb - 1) mod meter) + 1``
    goal intervals, so a skipped beat label makes the gesture pass through the skipped goal point(s) and
    a repeated label (``meter=1``, or a missing bar) advances one whole bar.
    """
    if beats.meter != gesture.meter:
        raise ParameterError(
            f"the gesture beats {gesture.meter} per bar but the music has meter {beats.meter}; "
            f"use a gesture learned in {beats.meter}/4 or pass meter={gesture.meter}"
        )
    meter = gesture.meter
    step = gesture.period / meter  # [s of gesture time per beat]
    b = beats.beat_in_bar.astype(np.int64) - 1
    advance = (np.diff(b) - 1) % meter + 1
    return (b[0] + np.concatenate([[0], np.cumsum(advance)])) * step


def time_map(
    gesture: GeneralisedGesture, beats: Beats, *, timing: str = "linear", edges: str = "extrapolate"
) -> TimeMap:
    """The map from music time to gesture time that puts every goal point on its beat (paper Fig. 13).

    Parameters
    ----------
    gesture : GeneralisedGesture
        The learned bar (its ``meter`` must equal ``beats.meter``).
    beats : Beats, with ``n_beats >= 2``
    timing : {"linear", "smooth"}
    edges : {"extrapolate", "hold"}

    Returns
    -------
    TimeMap

    Examples
    --------
    >>> import numpy as np
    >>> from ictus.music.types import Beats
    >>> beats = Beats(times=[0.5, 1.0, 2.0], beat_in_bar=np.array([1, 2, 3]), meter=3)
    >>> # tm = time_map(gesture, beats); tm(beats.times) == [0, period/3, 2 period/3]
    """
    if beats.n_beats < 2:
        raise DataError(f"need at least 2 beats to adapt a gesture, got {beats.n_beats}")
    return TimeMap(beats.times, goal_times_for(gesture, beats), timing=timing, edges=edges)


def pattern_centre(gesture: GeneralisedGesture, *, n_samples: int = 256) -> np.ndarray:
    """Mean position over one bar, shape (n_spatial,): the point the loudness gain scales about (m)."""
    t = np.arange(n_samples) * gesture.period / n_samples
    return gesture.position(t).mean(axis=0)


def _resolve_gain(
    gain: Callable[[np.ndarray], np.ndarray] | np.ndarray | None, t: np.ndarray, limits: tuple[float, float]
) -> tuple[np.ndarray, np.ndarray]:
    """Gain and its time derivative at ``t``, clipped to ``limits``."""
    lo, hi = (float(v) for v in limits)
    if not (0 <= lo <= hi) or not np.isfinite(hi):
        raise ParameterError(f"gain_limits must be 0 <= floor <= ceiling < inf, got {limits!r}")
    if gain is None:
        return np.ones_like(t), np.zeros_like(t)
    if callable(gain):

        def f(x: np.ndarray) -> np.ndarray:
            return np.clip(as_float_array(gain(x), "gain(t)", shape=x.shape), lo, hi)

        g = f(t)
        derivative = getattr(gain, "derivative", None)
        if callable(derivative):  # an analytic derivative (a C¹ gain such as Loudness.gain_function)
            dg = as_float_array(derivative(t), "gain.derivative(t)", shape=t.shape)
            return g, np.where((g > lo) & (g < hi), dg, 0.0)  # no slope where the limits hold the gain
        dg = (f(t + _GAIN_STEP_S) - f(t - _GAIN_STEP_S)) / (2 * _GAIN_STEP_S)
        return g, dg
    g = np.clip(as_float_array(gain, "gain", shape=t.shape), lo, hi)
    dg = np.gradient(g, t) if t.size > 1 else np.zeros_like(t)
    return g, dg


def adapted_state(
    gesture: GeneralisedGesture,
    tmap: TimeMap,
    t: np.ndarray,
    *,
    gain: np.ndarray | None = None,
    dgain: np.ndarray | None = None,
    centre: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Position (m) and velocity (m/s) of the adapted gesture at music times ``t``, each (n, n_spatial).

    ``x(t) = c + g(t) (X(τ(t)) − c)`` and ``ẋ(t) = g(t) V(τ(t)) τ'(t) + g'(t) (X(τ(t)) − c)``, where ``X``/``V`` are
    the gesture's position and velocity, ``c`` the pattern centre and ``g`` the gain.
    """
    t = as_float_array(t, "t", ndim=1, allow_empty=True)
    tau = tmap(t)
    rate = tmap.evaluate(t, nu=1)  # [gesture s / music s]
    phase_t = np.mod(tau, gesture.period)
    pos = gesture.position(phase_t)
    vel = gesture.velocity(phase_t) * rate[:, None]  # interval twice as long -> rate 1/2 -> velocity halved
    if gain is None:
        return pos, vel
    c = pattern_centre(gesture) if centre is None else np.asarray(centre, dtype=np.float64)
    dgain = np.zeros_like(gain) if dgain is None else dgain
    rel = pos - c
    return c + gain[:, None] * rel, gain[:, None] * vel + dgain[:, None] * rel


def adapt(
    gesture: GeneralisedGesture,
    beats: Beats,
    *,
    rate: float = 100.0,
    timing: str = "linear",
    gain: Callable[[np.ndarray], np.ndarray] | np.ndarray | None = None,
    gain_limits: tuple[float, float] = GAIN_LIMITS,
    t_end: float | None = None,
    edges: str = "extrapolate",
) -> Trajectory:
    """Make a beating-time trajectory for a piece: the gesture's goal points on the music's beats (§4, Fig. 13).

    Parameters
    ----------
    gesture : GeneralisedGesture
        One learned bar; its goal points are at ``k * period / meter``.
    beats : Beats
        Beat times and ``beat_in_bar`` (which goal point each beat is), at least 2 beats, same meter.
    rate : float
        Output sampling rate in Hz (100 for plots, 1000 for a robot).
    timing : {"linear", "smooth"}
        ``"linear"``: piecewise-linear time map (the paper); velocity jumps where the tempo changes.
        ``"smooth"``: monotone C¹ cubic (PCHIP slopes) through the same knots; velocity is continuous.
    gain : None, callable or array of shape (n_samples,)
        Amplitude factor: ``gain(t)`` for ``t`` in seconds (e.g. ``Loudness.gain``) or values on the output grid.
        Clipped to ``gain_limits``; positions scale about the pattern centre, and the velocity includes the
        ``g'(t) (X − c)`` term so it stays the exact derivative of the position.
    gain_limits : (float, float)
        Floor and ceiling of the gain.
    t_end : float, optional
        Last sample time (s); default: the first sample at or after the last beat. Samples start at 0 s (the start of the audio).
    edges : {"extrapolate", "hold"}
        Before the first and after the last beat: keep beating at the edge tempo (default: the hand moves
        into the first beat as a preparation) or hold still on the first/last goal point.

    Returns
    -------
    Trajectory
        ``t`` (n,), ``position``/``velocity`` (n, n_spatial), ``gain`` (n,); ``metadata`` has ``timing``,
        ``edges``, ``centre`` and ``gain_limits``.

    Raises
    ------
    ParameterError
        Unknown ``timing``/``edges``, meters that differ, bad ``rate`` or ``gain_limits``.
    DataError
        Fewer than 2 beats, or a gain array of the wrong shape.
    """
    rate = positive_float(rate, "rate")
    tmap = time_map(gesture, beats, timing=timing, edges=edges)
    if t_end is None:  # up to and including the last beat
        n = int(np.ceil(beats.times[-1] * rate - 1e-9)) + 1
    else:
        n = int(np.floor(positive_float(t_end, "t_end") * rate + 1e-9)) + 1
    t = np.arange(n) / rate
    g, dg = _resolve_gain(gain, t, gain_limits)
    centre = pattern_centre(gesture)
    pos, vel = adapted_state(gesture, tmap, t, gain=g, dgain=dg, centre=centre)
    logger.debug("adapted %d beats onto %d samples at %g Hz (%s timing)", beats.n_beats, n, rate, timing)
    return Trajectory(
        t=t,
        position=pos,
        velocity=vel,
        channels=gesture.channels,
        beats=beats,
        rate=rate,
        gain=g,
        metadata={
            "timing": timing,
            "edges": edges,
            "centre": centre.tolist(),
            "gain_limits": [float(v) for v in gain_limits],
            "velocity_source": gesture.velocity_source,
        },
    )


class AdaptedGesture:
    """The adapted gesture as a function of music time, for a controller that asks for one target at a time.

    ``evaluate(t)`` is vectorised; ``step(t)`` returns the target at one instant. Both give exactly what
    :func:`adapt` samples (same map, gain and centre).

    Parameters
    ----------
    gesture : GeneralisedGesture
    beats : Beats
    timing, edges : see :func:`adapt`
    gain : callable ``gain(t)`` or None
        Amplitude factor at music times (s), clipped to ``gain_limits``.
    gain_limits : (float, float)

    Examples
    --------
    >>> # live = AdaptedGesture(gesture, beats); x, v = live.step(12.345)
    """

    def __init__(
        self,
        gesture: GeneralisedGesture,
        beats: Beats,
        *,
        timing: str = "linear",
        edges: str = "extrapolate",
        gain: Callable[[np.ndarray], np.ndarray] | None = None,
        gain_limits: tuple[float, float] = GAIN_LIMITS,
    ) -> None:
        if gain is not None and not callable(gain):
            raise ParameterError("gain must be a callable gain(t) or None for AdaptedGesture")
        self.gesture = gesture
        self.time_map = time_map(gesture, beats, timing=timing, edges=edges)
        self.gain = gain
        self.gain_limits = gain_limits
        self.centre = pattern_centre(gesture)

    def evaluate(self, t: Any) -> tuple[np.ndarray, np.ndarray]:
        """Position (m) and velocity (m/s) at music times ``t`` (s), each shape (n, n_spatial)."""
        t = np.atleast_1d(as_float_array(t, "t", allow_empty=True)).ravel()
        g, dg = _resolve_gain(self.gain, t, self.gain_limits)
        return adapted_state(self.gesture, self.time_map, t, gain=g, dgain=dg, centre=self.centre)

    def step(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Target position (m) and velocity (m/s) at one music time ``t`` (s), each shape (n_spatial,)."""
        pos, vel = self.evaluate(np.array([float(t)]))
        return pos[0], vel[0]


def goal_errors(trajectory: Trajectory, gesture: GeneralisedGesture) -> np.ndarray:
    """Distance (m) between the sampled trajectory and the (gain-scaled) goal point at every beat, (n_beats,).

    The trajectory is interpolated at each beat time with cubic Hermite interpolation of its own position and
    velocity samples, so the number measures the written samples, not the continuous map (which is exact).
    Beats outside the sampled time range give NaN.
    """
    from scipy.interpolate import CubicHermiteSpline

    beats = trajectory.beats
    tm = time_map(gesture, beats)
    goal = gesture.position(np.mod(tm.gesture_times, gesture.period))
    centre = np.asarray(trajectory.metadata.get("centre", pattern_centre(gesture)), dtype=np.float64)
    g = np.interp(beats.times, trajectory.t, trajectory.gain)
    goal = centre + g[:, None] * (goal - centre)
    if trajectory.t.size < 2:
        return np.full(beats.n_beats, np.nan)
    spline = CubicHermiteSpline(trajectory.t, trajectory.position, trajectory.velocity, extrapolate=False)
    at = spline(beats.times)
    return np.linalg.norm(at - goal, axis=1)
