"""Live conducting: the learned gesture follows music as it arrives, always heading for the *predicted* next beat.

:class:`LiveGesture` is the anticipating stepper (``step(t)`` / ``advance(dt)``): its time map τ(t) from music
time to gesture time is a chain of cubic Hermite pieces, each from the hand's current (τ, dτ/dt) to the next
goal point at the predicted beat, with the slope of the predicted tempo there. A new prediction starts a new
piece from where the hand is, so τ stays C¹; slopes are limited (Fritsch–Carlson) so τ never runs backwards.
:class:`LiveConductor` chains the causal onset stream, the live beat tracker, the causal loudness gain and the
stepper, and hands every control tick to a list of sinks (OSC, the live page, a robot …).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ictus._validate import positive_float
from ictus.conduct.adapt import pattern_centre
from ictus.errors import ParameterError
from ictus.learn.gesture import GeneralisedGesture
from ictus.music.live_beats import DEFAULT_METHOD, BeatEvent, LiveBeatTracker
from ictus.music.loudness_stream import CausalGain
from ictus.music.onset_stream import OnsetStream

logger = logging.getLogger(__name__)

#: Control rates accepted (Hz).
MIN_RATE, MAX_RATE = 1.0, 1000.0
#: The hand comes to rest over this many beat durations after the last goal of the bar.
_REST_STRETCH = 1.5
#: Samples per bar of the stepper's gesture table.
_TABLE_SAMPLES = 4096
#: Fritsch–Carlson bound on the end slopes of a piece, relative to its secant (3 is the limit).
_MONOTONE = 2.9
#: A correction of the time map may make the hand at most this many times as jerky as the gesture itself at the
#: predicted tempo (the hand's jerk is at most V·|τ‴| + 3A·τ′·|τ″| + J·τ′³ with the gesture's peak speed V,
#: acceleration A and jerk J); a prediction the hand could reach only with a faster stroke (a beat fixed much
#: earlier than first guessed, a skipped goal point) is reached later, and caught up with over the next beats.
#: 32: chosen on bench_live's tune cases (16 made goal points later, 64 left strokes twice as jerky; docs/live.md);
#: a 5 % correction a quarter beat ahead still lands on its beat (tests/conduct/test_live.py).
_JERK_RATIO = 32.0


# -- the anticipating stepper ------------------------------------------------------------------------------
@dataclass
class _Piece:
    """τ(t) on [t0, t1] as a polynomial in s = (t − t0)/h (degree ≤ 5), then a straight line at slope ``r1``."""

    t0: float
    t1: float
    coefs: tuple[float, ...]  # c0 … c5 of τ(s)
    tau1: float
    r1: float

    def at(self, t, nu: int = 1):
        """τ and dτ/dt (and d²τ/dt² if ``nu=2``) at music time(s) ``t``; scalars or arrays."""
        t = np.asarray(t, dtype=np.float64)
        h = self.t1 - self.t0
        after = t >= self.t1
        line = self.tau1 + self.r1 * (t - self.t1)
        if h <= 0:
            out = (line, np.full(t.shape, self.r1), np.zeros(t.shape))
            return out[: nu + 1]
        s = np.clip((t - self.t0) / h, 0.0, 1.0)
        c = self.coefs
        tau = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))))
        rate = (c[1] + s * (2 * c[2] + s * (3 * c[3] + s * (4 * c[4] + s * 5 * c[5])))) / h
        tau, rate = np.where(after, line, tau), np.where(after, self.r1, rate)
        if nu < 2:
            return tau, rate
        acc = (2 * c[2] + s * (6 * c[3] + s * (12 * c[4] + s * 20 * c[5]))) / h**2
        return tau, rate, np.where(after, 0.0, acc)

    def derivatives(self, n: int = 33) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """dτ/dt, d²τ/dt² and d³τ/dt³ at ``n`` evenly spaced points of the polynomial part."""
        h = self.t1 - self.t0
        if h <= 0:
            z = np.zeros(1)
            return np.full(1, self.r1), z, z
        _, c1, c2, c3, c4, c5 = self.coefs
        s = np.linspace(0.0, 1.0, n)
        rate = (c1 + s * (2 * c2 + s * (3 * c3 + s * (4 * c4 + s * 5 * c5)))) / h
        acc = (2 * c2 + s * (6 * c3 + s * (12 * c4 + s * 20 * c5))) / h**2
        jerk = (6 * c3 + s * (24 * c4 + s * 60 * c5)) / h**3
        return rate, acc, jerk

    def at1(self, t: float) -> tuple[float, float]:
        """:meth:`at` for one time, in plain floats (a control tick's cost: no array is made)."""
        h = self.t1 - self.t0
        if h <= 0 or t >= self.t1:
            return self.tau1 + self.r1 * (t - self.t1), self.r1
        s = min(max((t - self.t0) / h, 0.0), 1.0)
        c0, c1, c2, c3, c4, c5 = self.coefs
        tau = c0 + s * (c1 + s * (c2 + s * (c3 + s * (c4 + s * c5))))
        return tau, (c1 + s * (2 * c2 + s * (3 * c3 + s * (4 * c4 + s * 5 * c5)))) / h


def _quintic(t0: float, tau0: float, r0: float, a0: float, t1: float, tau1: float, r1: float) -> _Piece:
    """C² piece: value, slope and curvature at the start, value and slope and zero curvature at the end."""
    h = t1 - t0
    c0, c1, c2 = tau0, r0 * h, 0.5 * a0 * h * h
    d = tau1 - (c0 + c1 + c2)
    v = r1 * h - (c1 + 2 * c2)
    acc = -2 * c2
    c3, c4, c5 = 10 * d - 4 * v + acc / 2, -15 * d + 7 * v - acc, 6 * d - 3 * v + acc / 2
    return _Piece(t0, t1, (c0, c1, c2, c3, c4, c5), tau1, r1)


def _cubic(t0: float, tau0: float, r0: float, t1: float, tau1: float, r1: float) -> _Piece:
    h = t1 - t0
    d0, d1 = r0 * h, r1 * h
    return _Piece(
        t0, t1, (tau0, d0, 3 * (tau1 - tau0) - 2 * d0 - d1, 2 * (tau0 - tau1) + d0 + d1, 0.0, 0.0), tau1, r1
    )


def _rest_piece(t: float, tau: float) -> _Piece:
    return _Piece(t, t, (tau, 0.0, 0.0, 0.0, 0.0, 0.0), tau, 0.0)


def monotone_piece(
    t0: float, tau0: float, r0: float, t1: float, tau1: float, r1: float, a0: float | None = None
) -> _Piece:
    """A piece of the time map from (t0, τ0, r0[, a0]) to (t1, τ1, r1) that never runs backwards.

    With the start curvature ``a0`` it is a quintic (C²: not even the acceleration steps) when that stays
    monotone (checked on 33 points); otherwise a cubic Hermite (C¹) whose slopes obey the Fritsch–Carlson bound:
    the end slope is reduced if too steep for the secant, and if even the start slope is (the hand is far too
    fast for a goal this near in τ) the piece arrives earlier — the only way to stay monotone without a jump.
    """
    r0, r1 = max(r0, 0.0), max(r1, 0.0)
    h = t1 - t0
    dtau = tau1 - tau0
    if dtau <= 0 or h <= 0:
        return _Piece(t0, t0, (tau0, 0.0, 0.0, 0.0, 0.0, 0.0), tau0, r0)  # nothing ahead: keep going as now
    if a0 is not None:
        piece = _quintic(t0, tau0, r0, a0, t1, tau1, r1)
        s = np.linspace(0.0, 1.0, 33)
        _, rate = piece.at(t0 + s * h)
        if rate.min() >= 0.0:
            return piece
    delta = dtau / h
    a = r0 / delta
    if a > _MONOTONE:  # arrive earlier, with a flat end
        return _cubic(t0, tau0, r0, t0 + _MONOTONE * dtau / r0, tau1, 0.0)
    b = r1 / delta
    if a * a + b * b > _MONOTONE**2:
        r1 = float(np.sqrt(_MONOTONE**2 - a * a) * delta)
    return _cubic(t0, tau0, r0, t1, tau1, r1)


class LiveGesture:
    """The learned bar, stepped in music time towards predicted beats (paper §4, made causal).

    Parameters
    ----------
    gesture : GeneralisedGesture
        The learned bar; goal point ``k`` is at ``k · period / meter``.
    gain_limits : (float, float)
        Floor and ceiling of the amplitude gain.

    Examples
    --------
    >>> # g = LiveGesture(gesture); g.aim(0.0, beat_index=0, beat_time=0.6, beat_in_bar=1, period_s=0.6)
    >>> # x, v = g.step(0.01)
    """

    def __init__(self, gesture: GeneralisedGesture, *, gain_limits: tuple[float, float] = (0.0, 4.0)) -> None:
        self.gesture = gesture
        self.meter = gesture.meter
        self.step_tau = gesture.period / gesture.meter  # gesture seconds per beat
        self.centre = pattern_centre(gesture)
        self.gain_limits = gain_limits
        # one bar tabulated densely (linear interpolation error < 1 µm at 4096 samples per bar): a control
        # tick then costs a few np.interp calls instead of two B-spline evaluations
        n = _TABLE_SAMPLES
        self._phase = np.arange(n + 1) * gesture.period / n
        self._table = np.hstack([gesture.position(self._phase), gesture.velocity(self._phase)])
        self._dtable = np.diff(self._table, axis=0)  # row i → i + 1, for the linear interpolation
        self._per_sample = n / gesture.period
        # the gesture's own peak speed, acceleration and jerk (m/s^k at its learned tempo), from the table
        d = gesture.period / n
        vel = self._table[:, gesture.n_spatial :]
        acc = np.gradient(vel, d, axis=0)
        jrk = np.gradient(acc, d, axis=0)
        self._own_jerk = tuple(float(np.linalg.norm(x, axis=1).max()) for x in (vel, acc, jrk))
        # at rest on the last beat's goal point, so that the first beat (a downbeat) is one beat ahead: the
        # conductor's preparation
        self._piece = _rest_piece(0.0, -self.step_tau)
        self._goal_of: dict[int, tuple[int, int]] = {}  # beat index -> (goal index, beat_in_bar)
        self._t = 0.0
        self.resting = True
        self.crossings: list[tuple[int, float]] = []  # (goal index, music time the hand passed it)
        self._next_goal_check = 0  # first goal index not yet passed

    @property
    def time(self) -> float:
        return self._t

    def tau(self, t: float) -> tuple[float, float]:
        """Gesture time τ (s) and its rate dτ/dt at music time ``t``."""
        return self._piece.at(t)

    def _goal_index(self, beat_index: int, beat_in_bar: int, tau_now: float) -> int:
        if beat_index in self._goal_of:
            return self._goal_of[beat_index][0]
        prev = self._goal_of.get(beat_index - 1)
        if prev is not None:
            k = prev[0] + ((beat_in_bar - prev[1] - 1) % self.meter) + 1
        else:  # the first beat (or after a gap): the next goal point with that label ahead of the hand
            k = int(np.ceil(tau_now / self.step_tau - 1e-9))
            k += (beat_in_bar - 1 - k) % self.meter
        self._goal_of[beat_index] = (k, beat_in_bar)
        for old in [i for i in self._goal_of if i < beat_index - 4]:
            del self._goal_of[old]
        return k

    def aim(
        self, now: float, *, beat_index: int, beat_time: float, beat_in_bar: int, period_s: float
    ) -> None:
        """Head for beat ``beat_index`` (label ``beat_in_bar``) predicted at ``beat_time``, tempo ``period_s``."""
        tau0, r0, a0 = (float(v) for v in self._piece.at(now, nu=2))
        k = self._goal_index(beat_index, beat_in_bar, tau0)
        tau1 = k * self.step_tau
        r1 = self.step_tau / period_s
        if tau1 <= tau0 + 1e-9:  # already there (or past): keep moving, easing into the new tempo
            self._piece = monotone_piece(now, tau0, r0, now + 0.1, tau0 + 0.1 * 0.5 * (r0 + r1), r1, a0)
        else:
            if beat_time <= now + 1e-3:  # the prediction is late: get there soon, at most at the new tempo
                beat_time = now + max(0.02, (tau1 - tau0) / max(r1, r0, 1e-6))
            piece = monotone_piece(now, tau0, r0, beat_time, tau1, r1, a0)
            # a prediction moved far at the last moment would make a stroke far faster than the gesture:
            # arrive later instead (the next beats catch up)
            lim = _JERK_RATIO * self._own_jerk[2] * r1**3
            for _ in range(16):
                if self._jerk_of(piece) <= lim:
                    break
                beat_time = now + 1.25 * (beat_time - now)
                piece = monotone_piece(now, tau0, r0, beat_time, tau1, r1, a0)
            self._piece = piece
        self.resting = False

    def _jerk_of(self, piece: _Piece) -> float:
        """Upper bound of the hand's jerk along ``piece`` (gain 1): V·|τ‴| + 3A·τ′·|τ″| + J·τ′³."""
        rate, acc, jerk = piece.derivatives()
        v, a, j = self._own_jerk
        return float((v * np.abs(jerk) + 3 * a * np.abs(rate * acc) + j * np.abs(rate) ** 3).max())

    def settled(self, t: float) -> bool:
        """Whether the hand stands still from ``t`` on (at rest and past the end of its last piece)."""
        return self._piece.r1 <= 0 and t >= self._piece.t1

    def rest(self, now: float) -> None:
        """Finish the bar and come to rest on the next bar line (the downbeat's goal point), gently."""
        tau0, r0, a0 = (float(v) for v in self._piece.at(now, nu=2))
        if r0 <= 1e-6:
            self._piece = _rest_piece(now, tau0)
            self.resting = True
            return
        period = self.gesture.period
        tau_end = float(np.ceil((tau0 + 0.5 * self.step_tau) / period) * period)
        h = _REST_STRETCH * (tau_end - tau0) / r0
        self._piece = monotone_piece(now, tau0, r0, now + h, tau_end, 0.0, a0)
        self.resting = True

    def step(self, t: float, gain: float = 1.0, dgain: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Target position (m) and velocity (m/s) at music time ``t`` (non-decreasing between calls).

        ``x = c + g (X(τ) − c)``, ``ẋ = g V(τ) τ' + g' (X(τ) − c)`` with the gesture's position ``X`` and
        velocity ``V``, the pattern centre ``c`` and the (causal, C¹) loudness gain ``g``.
        """
        pos, vel = self.step_many(np.array([float(t)]), np.array([gain]), np.array([dgain]))
        return pos[0], vel[0]

    def step_many(
        self, t: np.ndarray, gain: np.ndarray | None = None, dgain: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`step` at increasing times ``t`` (n,) in one call: position and velocity, each (n, n_spatial)."""
        t = np.asarray(t, dtype=np.float64)
        if t.size == 0:
            return np.zeros((0, self.gesture.n_spatial)), np.zeros((0, self.gesture.n_spatial))
        if t[0] < self._t - 1e-12 or (t.size > 1 and (np.diff(t) < 0).any()):
            raise ParameterError(f"step times must not decrease: {t[0]} after {self._t}")
        self._t = float(t[-1])
        # τ per tick in plain floats (a block carries one or a few ticks: arrays of that size cost more in
        # numpy's call overhead than the arithmetic), then one table look-up for all of them
        tau = np.empty(t.size)
        rate = np.empty(t.size)
        at1 = self._piece.at1
        for i, ti in enumerate(t.tolist()):
            ta, ra = at1(ti)
            tau[i], rate[i] = ta, ra
            self._record_crossings(ta, ra, ti)
        g = np.ones_like(t) if gain is None else np.clip(gain, *self.gain_limits)
        dg = np.zeros_like(t) if dgain is None else np.asarray(dgain, dtype=np.float64)
        # linear interpolation in the bar table (as np.interp, one call for every column)
        x = np.mod(tau, self.gesture.period) * self._per_sample
        i = np.minimum(x.astype(np.intp), _TABLE_SAMPLES - 1)
        rows = self._table[i] + (x - i)[:, None] * self._dtable[i]
        n_sp = self.gesture.n_spatial
        rel = rows[:, :n_sp] - self.centre
        vel = rows[:, n_sp:] * rate[:, None]
        return self.centre + g[:, None] * rel, g[:, None] * vel + dg[:, None] * rel

    def advance(self, dt: float, gain: float = 1.0, dgain: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`step` at ``dt`` seconds after the previous call."""
        return self.step(self._t + float(dt), gain, dgain)

    def _record_crossings(self, tau: float, rate: float, t: float) -> None:
        if rate <= 1e-9:
            return  # standing still on a goal point is not reaching it
        k = math.floor(tau / self.step_tau + 1e-9)
        while self._next_goal_check <= k:
            goal_tau = self._next_goal_check * self.step_tau
            # interpolate the crossing time back from this tick at the current rate
            when = t - (tau - goal_tau) / rate if rate > 1e-9 else t
            self.crossings.append((self._next_goal_check, when))
            self._next_goal_check += 1
        del self.crossings[:-4096]


# -- sinks --------------------------------------------------------------------------------------------------
class Sink(Protocol):
    """Receives the live stream. Every method is called from the conducting loop and must return quickly."""

    def tick(self, t: float, position: np.ndarray, velocity: np.ndarray) -> None: ...

    def beat(self, event: BeatEvent) -> None: ...

    def tempo(self, bpm: float) -> None: ...

    def close(self) -> None: ...


class DurationLog:
    """Durations (s) of a stream of events in fixed memory, however long it runs: count, exact maximum, and
    a histogram of 1 %-wide logarithmic bins from 1 µs to 100 s for percentiles (read off within 0.5 %).

    Examples
    --------
    >>> log = DurationLog()
    >>> for ms in (1.0, 2.0, 3.0, 4.0, 100.0):
    ...     log.append(ms / 1000)
    >>> len(log), round(log.percentile(50) * 1000, 1), log.max * 1000
    (5, 3.0, 100.0)
    """

    _LO, _BINS_PER_DECADE, _DECADES = 1e-6, 230, 8

    def __init__(self) -> None:
        self._counts = np.zeros(self._BINS_PER_DECADE * self._DECADES + 2, dtype=np.int64)
        self._n = 0
        self.max = 0.0
        self._scale = self._BINS_PER_DECADE / math.log(10.0)

    def append(self, seconds: float) -> None:
        if seconds > self._LO:
            k = min(int(math.log(seconds / self._LO) * self._scale) + 1, self._counts.size - 1)
        else:
            k = 0
        self._counts[k] += 1
        self._n += 1
        self.max = max(self.max, seconds)

    def __len__(self) -> int:
        return self._n

    def percentile(self, q: float) -> float:
        """The ``q``-th percentile (s): the geometric centre of the bin holding it (nan when empty)."""
        if self._n == 0:
            return float("nan")
        rank = max(1, math.ceil(q / 100.0 * self._n))
        k = int(np.searchsorted(np.cumsum(self._counts), rank))
        if k == 0:
            return self._LO
        centre = self._LO * 10.0 ** ((k - 0.5) / self._BINS_PER_DECADE)
        return min(centre, self.max)

    def fraction_above(self, seconds: float) -> float:
        """Share of the events longer than ``seconds`` (to the bin; 0 when empty)."""
        if self._n == 0:
            return 0.0
        k = min(int(math.log(seconds / self._LO) * self._scale) + 1, self._counts.size - 1)
        return float(self._counts[k + 1 :].sum()) / self._n


@dataclass
class LiveStats:
    """What the loop measured (wall-clock costs in seconds), in memory that does not grow with the piece."""

    block_s: DurationLog = field(default_factory=DurationLog)
    block_cpu_s: DurationLog = field(
        default_factory=DurationLog
    )  # the conducting thread's CPU time per block
    latency_s: DurationLog = field(default_factory=DurationLog)
    n_ticks: int = 0
    jerk_peak: float = 0.0


class LiveConductor:
    """Causal conducting of an audio stream: blocks in, control ticks out to ``sinks``.

    Parameters
    ----------
    gesture : GeneralisedGesture
        The learned bar (its meter is the music's).
    sr : int
        Sampling rate of the blocks (Hz).
    rate : float
        Control rate (Hz), 1 … 1000.
    sinks : sequence of Sink
        Receivers of every tick, beat and tempo change (a robot bridge appends its own).
    loudness : bool
        Scale the amplitude by the causal loudness gain (0.6–1×).
    first_downbeat : float, optional
        Time (s) of a downbeat, else estimated.
    method : {"pointer", "score", "pll"}
        Phase tracker (default :data:`~ictus.music.live_beats.DEFAULT_METHOD`; docs/live.md).
    record : bool
        Keep every tick (for ``--out``; memory grows with the length), else only running statistics.
    """

    def __init__(
        self,
        gesture: GeneralisedGesture,
        *,
        sr: int,
        rate: float = 100.0,
        sinks: Sequence[Sink] = (),
        loudness: bool = True,
        first_downbeat: float | None = None,
        method: str = DEFAULT_METHOD,
        record: bool = False,
    ) -> None:
        rate = positive_float(rate, "rate")
        if not MIN_RATE <= rate <= MAX_RATE:
            raise ParameterError(f"rate must lie in {MIN_RATE:g}..{MAX_RATE:g} Hz, got {rate:g}")
        self.gesture = gesture
        self.rate = rate
        self.sinks = list(sinks)
        self.onsets = OnsetStream(sr=sr)
        self.tracker = LiveBeatTracker(
            fps=self.onsets.fps, meter=gesture.meter, first_downbeat=first_downbeat, method=method
        )
        from ictus.conduct.offline import MAX_GAIN, MIN_GAIN

        self.gain = CausalGain(min_gain=MIN_GAIN, max_gain=MAX_GAIN) if loudness else None
        self.hand = LiveGesture(gesture)
        self.sr = int(sr)
        self.samples = 0
        self.n_tick = 1  # tick 0 (t = 0) is the rest position before any audio
        self.record = record
        self.ticks: list[np.ndarray] = []  # rows t, x…, v…, gain (when recording)
        self.stats = LiveStats()
        self._aimed: tuple[int, float] | None = None
        self._last_bpm = float("nan")
        self._recent: list[np.ndarray] = []  # the last three positions, for the running jerk

    @property
    def time(self) -> float:
        """Music time (s) of the audio consumed so far."""
        return self.samples / self.sr

    def process(self, block: np.ndarray, *, arrival: float | None = None) -> int:
        """Consume one block of mono samples; emit the ticks up to its end. Returns the number of ticks."""
        t_in = time.perf_counter() if arrival is None else arrival
        start, cpu0 = time.perf_counter(), time.thread_time()
        block = np.asarray(block, dtype=np.float32).ravel()
        self.samples += block.size
        now = self.time
        frames = self.onsets.process(block)
        beats = self.tracker.process(frames)
        if self.gain is not None and frames.power.size:
            # from the last tick sent on (the block's ticks are all computed now, after it has arrived)
            self.gain.update(self.hand.time, power=float(frames.power.sum()) / frames.power.size)
        for ev in beats:
            for sink in self.sinks:
                sink.beat(ev)
        self._steer(self.hand.time)  # the new piece starts where the last tick left the hand
        n = self._ticks_until(now, t_in)
        self.stats.block_s.append(time.perf_counter() - start)
        self.stats.block_cpu_s.append(time.thread_time() - cpu0)
        return n

    def _steer(self, now: float) -> None:
        st = self.tracker.state
        if st.active and np.isfinite(st.next_beat):
            key = (len(st.beats), round(st.next_beat, 4))
            if key != self._aimed:
                self._aimed = key
                self.hand.aim(now, beat_index=len(st.beats), beat_time=st.next_beat,
                              beat_in_bar=st.next_beat_in_bar, period_s=st.period_s)  # fmt: skip
                self._notify("next_beat", st.next_beat, st.next_beat_in_bar)
                self._notify("state", "playing")
        elif not self.hand.resting and (st.stopped or not st.active) and st.beats:
            self.hand.rest(now)
            self._aimed = None
            self._notify("state", "resting")
        if np.isfinite(st.bpm) and not abs(st.bpm - self._last_bpm) < 0.5:
            self._last_bpm = st.bpm
            for sink in self.sinks:
                sink.tempo(st.bpm)

    def _notify(self, what: str, *args) -> None:
        """Optional sink methods (``next_beat``, ``state``): called on the sinks that have them."""
        for sink in self.sinks:
            fn = getattr(sink, what, None)
            if fn is not None:
                fn(*args)

    def _ticks_until(self, t_end: float, t_in: float | None) -> int:
        """Emit the ticks up to music time ``t_end``; the first one's send time gives the latency."""
        last = int(np.floor(t_end * self.rate + 1e-9))
        if last < self.n_tick:
            return 0
        t = np.arange(self.n_tick, last + 1) / self.rate
        self.n_tick = last + 1
        if self.gain is None:
            g, dg = np.ones_like(t), np.zeros_like(t)
        else:
            g, dg = self.gain.at_many(t)
        pos, vel = self.hand.step_many(t, g, dg)
        for i in range(t.size):
            for sink in self.sinks:
                sink.tick(float(t[i]), pos[i], vel[i])
            if i == 0 and t_in is not None:
                self.stats.latency_s.append(time.perf_counter() - t_in)
        self._track_jerk(pos)
        self.stats.n_ticks += t.size
        if self.record:
            self.ticks.append(np.column_stack([t, pos, vel, g]))
        return int(t.size)

    def _track_jerk(self, pos: np.ndarray) -> None:
        """Running peak of the third difference of the streamed positions (m/s³), in bounded memory."""
        recent = self._recent
        peak = self.stats.jerk_peak
        scale = self.rate**3
        for row in pos.tolist():
            if len(recent) == 3:
                a, b, c = recent
                d2 = sum((x - 3 * z + 3 * y - w) ** 2 for x, z, y, w in zip(row, c, b, a, strict=True))
                peak = max(peak, math.sqrt(d2) * scale)
                recent.pop(0)
            recent.append(row)
        self.stats.jerk_peak = peak

    def finish(self, *, settle_s: float = 4.0) -> None:
        """End of input: finish the bar and come to rest (ticks go on until the hand stands still)."""
        now = self.hand.time
        self.hand.rest(now)
        self._notify("state", "resting")
        end = now + settle_s
        while self.n_tick / self.rate <= end:
            t = self.n_tick / self.rate
            self._ticks_until(t, None)
            if self.hand.settled(t):
                break

    def close(self) -> None:
        for sink in self.sinks:
            try:
                sink.close()
            except Exception as exc:  # one failing sink must not lose the others' output
                logger.warning("closing %s failed: %s", type(sink).__name__, exc)

    # -- results ------------------------------------------------------------------------------------------
    def beat_times(self) -> np.ndarray:
        return np.array([b.time for b in self.tracker.state.beats])

    def goal_times(self) -> np.ndarray:
        """Music times (s) at which the hand passed its goal points, in order."""
        return np.array([t for _, t in self.hand.crossings])
