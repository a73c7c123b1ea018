"""Causal beat, tempo and bar tracking for live conducting: onset frames in, *predicted* beats out.

Nothing looks beyond the current frame. By default (``method="pointer"``) tempo and phase come together from
a forward beat-pointer filter (:mod:`ictus.music.beat_pointer`), whose level the off-line octave check
(:func:`ictus.music.octave.octave_choice`) on its recent beats may halve. With ``method="score"`` the tempo comes from
the recent onset strength (autocorrelation × Fourier salience as off-line, a conducting-range log-normal prior,
and a forward tempo filter that allows sudden changes, with a competing tempo from the last 1.5 s alone that
takes over when it keeps winning: the re-acquisition after a sudden change) and the phase from a cumulative beat
score (Ellis's recursion run forward only, as in Stark et al.'s real-time BTrack) that predicts each next beat
half a beat ahead; ``method="pll"`` uses a phase-locked loop instead. The predictions are what a conductor
needs: the hand must reach a beat before it sounds. docs/live.md compares the three.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np

from ictus._validate import positive_int
from ictus.errors import ParameterError
from ictus.music.beat_pointer import BeatPointerFilter
from ictus.music.octave import MIN_PARITY_BEATS, octave_choice
from ictus.music.onset_stream import OnsetFrames
from ictus.music.tempo import TempoPrior

logger = logging.getLogger(__name__)

METHODS = ("score", "pll", "pointer")
#: The phase tracker used unless another is asked for: the beat pointer (better than the cumulative score on
#: the tuning material and meeting the real-clip bars; docs/live.md, "The choice of the default").
DEFAULT_METHOD = "pointer"
#: Onset history kept for tempo and phase (s): bounded memory whatever the length of the piece.
HISTORY_S = 8.0
#: Recent-weighted tempo window: weights fall as exp(-age / TEMPO_DECAY_S) over the history.
TEMPO_DECAY_S = 2.5
#: Tempo re-estimated every this many seconds.
TEMPO_EVERY_S = 0.25
#: First tempo estimate (and first beats) after this much audio (s).
START_S = 1.5
#: Tempo filter: Gaussian step in octaves per second, plus a small chance of a sudden jump anywhere.
TEMPO_STEP_OCT_PER_S = 0.15
TEMPO_JUMP_PROB = 0.1
#: Cumulative score: weight of the past (BTrack's alpha) and tightness of the beat-interval window.
SCORE_ALPHA = 0.9
SCORE_TIGHTNESS = 5.0
#: PLL gains: fraction of the phase error corrected per beat, and of the period error.
PLL_PHASE_GAIN = 0.3
PLL_PERIOD_GAIN = 0.1
#: Delay of the flux peak behind the sound's start (s), subtracted from predicted beat times.
ONSET_LATENCY_S = -0.012
#: The music counts as stopped after this many beat periods below the silence level …
STOP_BEATS = 1.5
#: … which is this far (dB) below the loudest frame so far.
SILENCE_DB = 35.0
#: Tempo observation: salience ** SAL_POWER × prior (0.5: the prior weighs twice as much as off-line, which
#: keeps the causal estimate, seeing only the last seconds, off the eighth-note level; measured in docs/live.md).
SAL_POWER = 0.5
#: Weight of the autocorrelation at twice the period (a beat is also felt in pairs) in the salience.
ACF2_WEIGHT = 0.5
#: The metrical check looks at the low band of this many beats …
METRIC_BEATS = 4
#: … if it has at least this much (median flux at beats or midpoints; clicks without bass have ~0) …
METRIC_MIN_LOW = 1.0
#: … shifts half a beat when the low band's median between the beats exceeds this multiple of that on them …
METRIC_OFFBEAT_RATIO = 2.0
#: … and halves the tempo when one parity's median is below this fraction of the other's (double-time
#: tracking of bass-on-every-beat music: ~0.02; the right level: 0.3–1; "boom-chick" country at the
#: right level: 0.05–0.4, protected by MIN_HALVED_BPM) …
METRIC_HALVE_RATIO = 0.1
#: … unless the halved tempo would be slower than this (BPM).
MIN_HALVED_BPM = 50.0
#: Re-acquisition after a sudden change: a competing tempo from the last CHALLENGE_S seconds alone …
CHALLENGE_S = 1.5
#: … counts when it is no metrical relative (½, 1, 2 ×, within this many octaves) of the tracked beat …
CHALLENGE_SAME_OCT = 0.2
#: … and its salience beats the tracked beat's family by this ratio …
CHALLENGE_RATIO = 1.0
#: … on this many tempo updates in a row (TEMPO_EVERY_S apart).
CHALLENGE_UPDATES = 3
#: Timing feedback: after each beat, the distance from its predicted frame to the strongest onset within
#: PHASE_RADIUS periods of it (what was heard) corrects the next predictions by PHASE_GAIN of it, integrated
#: (a lagging tempo estimate in a glide makes every prediction early or late by the same amount) …
PHASE_GAIN = 0.15
PHASE_RADIUS = 0.125
#: … up to this fraction of a period; an onset weaker than PHASE_MIN_REL of the strongest of the last two
#: periods is no evidence.
PHASE_MAX = 0.25
PHASE_MIN_REL = 0.6
#: Beat-pointer tracker (``method="pointer"``, :mod:`ictus.music.beat_pointer`): the next beat is fixed when the
#: filter puts it within this fraction of a period (as the score tracker's half-beat refinement) …
POINTER_FREEZE = 0.5
#: … and at least this fraction of a period after the previous beat; its delay of the beat behind the frame
#: whose onset it expects (s; chosen on tune material only, docs/live.md).
POINTER_REFRACTORY = 0.6
POINTER_LATENCY_S = -0.03
#: The filter's observation (onsets expected in the first 1/32 of a beat, onset ratio cubed) and its tempo
#: change per beat (``exp(-λ |P'/P - 1|)``, and a jump anywhere, drawn from the prior, with this probability).
POINTER_OBS_LAMBDA = 32.0
POINTER_OBS_POWER = 3.0
POINTER_TEMPO_LAMBDA = 60.0
POINTER_JUMP = 1e-3
POINTER_FLOOR = 0.01
#: The beat pointer's level: every this many seconds the off-line octave check (:func:`ictus.music.octave.
#: octave_choice`: every other beat weak makes the slower level the beat, unless the beats divide in two or three;
#: with its hysteresis, and without the metronome exception, which needs per-band flux) runs on the pointer's beats
#: kept in the history; when it says the same on :data:`CHALLENGE_UPDATES` checks in a row, only every second
#: pointer beat (the stronger parity) is declared, or every beat again (never below :data:`MIN_HALVED_BPM`).
LEVEL_EVERY_S = 1.0
#: Bar phase is decided once after this many beats (then kept, so the hand never skips a bar later).
BAR_DECISION_BEATS = 12
#: … from the beats after the first few (which come before the tracker has locked).
BAR_SKIP_BEATS = 4


@dataclass(frozen=True)
class BeatEvent:
    """A beat the tracker has declared (at its predicted time, which may be just ahead of the audio)."""

    index: int  # 0, 1, 2 … in order
    time: float  # s
    beat_in_bar: int  # 1 = downbeat
    bpm: float  # tempo at that beat


@dataclass
class TrackerState:
    """What the tracker believes after the latest frame (read by the gesture)."""

    time: float = 0.0  # s of audio processed
    bpm: float = float("nan")
    period_s: float = float("nan")
    next_beat: float = float("nan")  # predicted time of the next beat (s)
    next_beat_in_bar: int = 1
    active: bool = False  # music is playing and a tempo is known
    stopped: bool = False  # the music went silent after having played
    beats: list[BeatEvent] = field(default_factory=list)


class _History:
    """The last ``n`` values of a stream, oldest first, in O(1) per push (a buffer twice as long, folded)."""

    def __init__(self, n: int) -> None:
        self.n = n
        self._buf = np.zeros(2 * n)
        self._w = n

    def push(self, value: float) -> None:
        if self._w == self._buf.size:
            self._buf[: self.n] = self._buf[self.n :]
            self._w = self.n
        self._buf[self._w] = value
        self._w += 1

    @property
    def view(self) -> np.ndarray:
        """The last ``n`` values (newest last); a view, valid until the next push."""
        return self._buf[self._w - self.n : self._w]


class LiveBeatTracker:
    """Causal beat tracker fed with :class:`~ictus.music.onset_stream.OnsetFrames`.

    Parameters
    ----------
    fps : float
        Onset frames per second.
    meter : int
        Beats per bar.
    first_downbeat : float, optional
        Time (s) of a downbeat; otherwise the bar phase is estimated from the low band after
        :data:`BAR_DECISION_BEATS` beats and then kept.
    min_bpm, max_bpm : float
        Tempo range (BPM), the conducting range by default.
    prior : TempoPrior
        Log-normal tempo prior (centred at 90 BPM).
    method : {"pointer", "score", "pll"}
        Phase tracker: the beat-pointer filter (:data:`DEFAULT_METHOD`;
        :class:`~ictus.music.beat_pointer.BeatPointerFilter`, tempo and phase jointly; no tempo filter), the
        forward cumulative beat score (tempo filter, competing tempo, timing feedback, bass check), or a
        phase-locked loop.

    Examples
    --------
    >>> from ictus.music.onset_stream import OnsetStream
    >>> stream = OnsetStream(sr=22050)
    >>> tracker = LiveBeatTracker(fps=stream.fps)
    >>> new_beats = tracker.process(stream.process(np.zeros(512, dtype=np.float32)))
    """

    def __init__(
        self,
        *,
        fps: float,
        meter: int = 4,
        first_downbeat: float | None = None,
        min_bpm: float = 40.0,
        max_bpm: float = 200.0,
        prior: TempoPrior | None = None,
        method: str = DEFAULT_METHOD,
    ) -> None:
        if not isinstance(method, str) or method not in METHODS:
            raise ParameterError(f"method must be one of {METHODS}, got {method!r}")
        if not (0 < min_bpm < max_bpm):
            raise ParameterError(f"need 0 < min_bpm < max_bpm, got {min_bpm!r}, {max_bpm!r}")
        self.fps = float(fps)
        self.meter = positive_int(meter, "meter")
        self.first_downbeat = first_downbeat
        self.method = method
        self.prior = TempoPrior() if prior is None else prior
        n_oct = np.log2(max_bpm / min_bpm)
        self.bpm_grid = min_bpm * 2.0 ** (np.arange(int(np.ceil(n_oct * 36)) + 1) / 36)
        self.bpm_grid = self.bpm_grid[self.bpm_grid <= max_bpm * 1.0001]
        self._log_prior = self.prior.log_pdf(self.bpm_grid)
        dt = TEMPO_EVERY_S
        d_oct = np.log2(self.bpm_grid)[:, None] - np.log2(self.bpm_grid)[None, :]
        trans = np.exp(-0.5 * (d_oct / (TEMPO_STEP_OCT_PER_S * dt)) ** 2)
        trans /= trans.sum(axis=1, keepdims=True)
        self._trans = (1 - TEMPO_JUMP_PROB) * trans + TEMPO_JUMP_PROB / self.bpm_grid.size
        self._belief: np.ndarray | None = None
        self.n_hist = round(HISTORY_S * self.fps)
        self._onset = _History(self.n_hist)  # newest last
        self._low = _History(self.n_hist)
        self._db = _History(self.n_hist)  # frame level (dB), for accents
        self._score = _History(self.n_hist)
        self._n = 0  # frames seen
        self._frame_time0: float | None = None
        self._since_tempo = 0
        self._peak_db = -np.inf
        self._quiet_frames = 0
        self._period = float("nan")  # frames
        self._next = float("nan")  # predicted next beat (frame index, fractional)
        self._predicted = False  # refined prediction done for the current beat
        self._last_beat = float("nan")
        self._beat_low: list[tuple[float, float]] = []
        self._feature_due: list[tuple[int, int]] = []  # (beat, midpoint) frames whose features are still due
        self._metric: list[tuple[float, float]] = []  # low band at each beat and at the midpoint before it
        self._phase_corr = 0.0  # frames added to each prediction (the integrated timing errors)
        self._beat_exact: list[float] = []  # fractional frames of the beats whose onsets are still due
        self._bar_phase: int | None = None
        self._onset_norm = 1e-9
        self._pll_pending: float | None = None
        self._windows: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._level = 1.0  # beat tempo / the tempo filter's tempo (1/2 when the salience is on subdivisions)
        # first frame of the tempo window (moved to the challenger's window on a switch)
        self._window_start = 0
        self._challenger: tuple[float, int] | None = None  # competing tempo (BPM) and updates it has held
        self.n_switches = 0
        self._pointer: BeatPointerFilter | None = None
        if method == "pointer":
            self._pointer = BeatPointerFilter(
                fps=self.fps, min_bpm=min_bpm, max_bpm=max_bpm, prior=self.prior, obs_lambda=POINTER_OBS_LAMBDA,
                obs_power=POINTER_OBS_POWER, tempo_lambda=POINTER_TEMPO_LAMBDA, jump=POINTER_JUMP, floor=POINTER_FLOOR,
            )  # fmt: skip
        self._frozen: int | None = None  # pointer: the next beat's frame, once fixed
        self._pointer_beats: list[tuple[float, int]] = []  # pointer: (frame, index) of its recent beats
        self._pointer_count = 0  # pointer beats so far (declared or not)
        self._pointer_half: int | None = None  # at half the pointer's level: the parity of the beats declared
        self._level_run: tuple[bool, int] = (False, 0)  # the octave check's last verdict (halve?) and its run
        self._since_level = 0

        self.state = TrackerState()

    # -- helpers --------------------------------------------------------------------------------------
    def _t(self, frame: float) -> float:
        return float(self._frame_time0 + frame / self.fps)

    def _hist(self, arr: np.ndarray, k: int) -> np.ndarray:
        """The last ``k`` values (oldest first)."""
        return arr[-k:]

    # -- tempo ----------------------------------------------------------------------------------------
    def _salience(self, n: int, decay_s: float | None) -> np.ndarray | None:
        """Tempo salience over the grid from the last ``n`` onset frames (weights ``exp(-age / decay_s)``,
        uniform if None): autocorrelation (+ a little at twice the period) × Fourier magnitude, max 1."""
        o = self._onset.view[-n:]
        if decay_s is None:
            seg = o - o.mean()
        else:
            w = np.exp(-((n - 1 - np.arange(n)) / self.fps) / decay_s)
            seg = (o - np.average(o, weights=w)) * w
        n_fft = 1 << int(np.ceil(np.log2(2 * n)))
        spec = np.fft.rfft(seg, n=n_fft)
        mag_all = np.abs(spec)
        acf = np.fft.irfft(mag_all**2, n=n_fft)[:n]
        acf /= max(acf[0], 1e-12)
        period = 60.0 * self.fps / self.bpm_grid
        ok = period < n * 0.75
        acf_at = np.interp(period, np.arange(n), acf)
        # comb: a beat period also shows at twice the period (bars of two beats) — weight it a little
        acf2 = np.interp(np.minimum(2 * period, n - 1), np.arange(n), acf)
        # Fourier magnitude at each tempo's beat rate, read off the same zero-padded FFT
        mag = np.interp(self.bpm_grid / 60.0 / self.fps * n_fft, np.arange(spec.size), mag_all)
        mag /= max(mag.max(), 1e-12)
        sal = np.clip(acf_at + ACF2_WEIGHT * np.clip(acf2, 0, None), 0.0, None) * mag
        sal = np.where(ok, sal, 0.0)
        if sal.max() <= 0:
            return None
        return sal / sal.max()

    def _tempo_update(self) -> None:
        n = min(self._n, self.n_hist, self._n - self._window_start)
        sal = self._salience(n, TEMPO_DECAY_S)
        if sal is None:
            return
        obs = np.exp(np.log(np.maximum(sal, 1e-6)) * SAL_POWER + self._log_prior)
        if self._belief is None:
            belief = obs
        else:
            belief = (self._belief @ self._trans) * obs
        self._belief = belief / belief.sum()
        self._set_filter_bpm(self._belief_bpm())
        if self.method == "score" and np.isfinite(self._period):
            self._challenge()

    def _belief_bpm(self) -> float:
        i = int(np.argmax(self._belief))
        bpm = self.bpm_grid[i]
        if 0 < i < self.bpm_grid.size - 1:  # parabolic refinement on the log grid
            a, b, c = np.log(self._belief[i - 1 : i + 2] + 1e-300)
            den = a - 2 * b + c
            if den < 0:
                bpm *= 2.0 ** (0.5 * (a - c) / den / 36)
        return float(bpm)

    def _challenge(self) -> None:
        """Re-acquisition after a sudden tempo change: a competing tempo from the last :data:`CHALLENGE_S`
        seconds alone; when, on :data:`CHALLENGE_UPDATES` updates in a row, it is not a metrical relative
        (½, 1, 2 ×) of the tracked beat and its salience beats theirs by :data:`CHALLENGE_RATIO`, the tracker
        switches to it: tempo window restarted at the challenge's window, score rebuilt with the new period,
        next beat predicted afresh."""
        n = round(CHALLENGE_S * self.fps)
        if self._n - self._window_start < n or self._n < n:
            return
        sal = self._salience(n, None)
        if sal is None:
            return
        score = np.log(np.maximum(sal, 1e-6)) * SAL_POWER + self._log_prior
        i = int(np.argmax(score))
        h = float(self.bpm_grid[i])
        beat = 60.0 * self.fps / self._period
        rel = np.log2(h / beat)
        family = (-1.0, 0.0, 1.0)
        if min(abs(rel - k) for k in family) < CHALLENGE_SAME_OCT:
            self._challenger = None
            return
        # salience of the tracked beat's family in the same window
        logs = np.log2(self.bpm_grid)
        near = np.zeros(self.bpm_grid.size, dtype=bool)
        for k in family:
            near |= np.abs(logs - np.log2(beat) - k) < CHALLENGE_SAME_OCT
        cur = float(sal[near].max()) if near.any() else 0.0
        if sal[i] < CHALLENGE_RATIO * cur:
            self._challenger = None
            return
        prev = self._challenger
        same = prev is not None and abs(np.log2(h / prev[0])) < CHALLENGE_SAME_OCT
        self._challenger = (h, prev[1] + 1 if same else 1)
        if self._challenger[1] < CHALLENGE_UPDATES:
            return
        self._switch(h, sal, n)

    def _switch(self, h: float, sal: np.ndarray, n: int) -> None:
        # the beat level: the octave of the challenger the prior prefers
        octaves = [h * 2.0**k for k in (-1, 0, 1) if self.bpm_grid[0] <= h * 2.0**k <= self.bpm_grid[-1]]
        new_beat = max(octaves, key=lambda b: float(self.prior.log_pdf(np.array([b]))[0]))
        logger.debug(
            "tempo challenge: %.1f → %.1f BPM at frame %d", 60 * self.fps / self._period, new_beat, self._n
        )
        obs = np.exp(np.log(np.maximum(sal, 1e-6)) * SAL_POWER + self._log_prior)
        self._belief = obs / obs.sum()
        filt = self._belief_bpm()
        self._level = 2.0 ** round(float(np.log2(new_beat / filt)))
        self._period = 60.0 * self.fps / new_beat
        self._window_start = self._n - n
        self._challenger = None
        self._rebuild_score()
        self._metric.clear()
        self._phase_corr = 0.0
        self._next = self._predict_score(free=True)
        now = self._n - 1
        self._predicted = now >= self._next - self._period / 2
        self.n_switches += 1

    def _rebuild_score(self) -> None:
        """The cumulative score of the kept history recomputed with the current period (after a switch)."""
        p = self._period
        v, w = self._score_window(p)
        on = self._onset.view / max(self._onset_norm, 1e-9)
        sc = self._score.view
        m = min(self._n, self.n_hist)
        start = sc.size - m
        out = on.copy()
        out[start:] *= 1 - SCORE_ALPHA
        lo = int(v[0])
        first = start + int(v[-1])  # frames before this keep their old score (no full window behind them)
        out[:first] = sc[:first]
        for j0 in range(first, sc.size, lo):
            j = np.arange(j0, min(j0 + lo, sc.size))
            out[j] += SCORE_ALPHA * (w * out[j[:, None] - v[None, :]]).max(axis=1)
        sc[:] = out

    def _set_filter_bpm(self, filt: float) -> None:
        """Beat tempo = the filter's tempo × the metrical level; octave jumps of the filter keep the beat tempo."""
        if np.isfinite(self._period):
            prev = 60.0 * self.fps / self._period
            jump = np.log2(filt * self._level / prev)
            if abs(abs(jump) - 1.0) < 0.2:  # the salience moved to the other octave of the same beat
                self._level *= 2.0 ** -np.round(jump)
        bpm = filt * self._level
        lo, hi = self.bpm_grid[0], self.bpm_grid[-1]
        while bpm < lo:
            self._level *= 2
            bpm *= 2
        while bpm > hi:
            self._level /= 2
            bpm /= 2
        self._period = 60.0 * self.fps / bpm

    # -- phase ----------------------------------------------------------------------------------------
    def _score_update(self, onset_value: float) -> None:
        p = self._period
        if not np.isfinite(p):
            self._score.push(onset_value)
            return
        v, w = self._score_window(p)
        # score[t - v] for v = lo … hi is the contiguous stretch view[n - hi : n - lo + 1], reversed
        n = self.n_hist
        best = float((w[::-1] * self._score.view[n - v[-1] : n - v[0] + 1]).max())
        self._score.push((1 - SCORE_ALPHA) * onset_value + SCORE_ALPHA * best)

    def _score_window(self, p: float) -> tuple[np.ndarray, np.ndarray]:
        """Beat-interval lags ``v`` (frames, p/2 … 2p) and their log-Gaussian weights, cached per period."""
        key = round(4 * p)
        hit = self._windows.get(key)
        if hit is None:
            lo, hi = max(1, round(p / 2)), min(self.n_hist - 1, round(2 * p))
            v = np.arange(lo, hi + 1)
            hit = (v, np.exp(-0.5 * (SCORE_TIGHTNESS * np.log(v / p)) ** 2))
            self._windows[key] = hit
        return hit

    def _predict_score(self, free: bool = False) -> float:
        """Frame of the next beat: the best future cumulative score (no onsets assumed) near last + period
        (``free``: anywhere within the next period, as after a tempo switch)."""
        p = self._period
        now = self._n - 1
        horizon = max(2, round(1.5 * p))
        v, w = self._score_window(p)
        score = self._score.view
        ext = np.concatenate([score, np.zeros(horizon)])
        base = score.size
        # the recursion reaches back at least v[0] frames, so v[0] future frames at a time are independent
        # of each other: a few 2-D steps instead of one Python step per frame
        lo = int(v[0])
        for j0 in range(0, horizon, lo):
            j = np.arange(j0, min(j0 + lo, horizon))
            ext[base + j] = SCORE_ALPHA * (w * ext[base + j[:, None] - v[None, :]]).max(axis=1)
        future = ext[base:]
        k = np.arange(1, horizon + 1)
        if free:
            gauss = (k <= p).astype(float)
        else:
            centre = (self._last_beat + p) - now if np.isfinite(self._last_beat) else p
            gauss = np.exp(-0.5 * ((k - centre) / (p / 4)) ** 2)
        best = now + float(k[int(np.argmax(future * gauss))])
        return best if free else max(best + self._phase_corr, now + 1.0)

    def _timing_feedback(self, now: int, beat_frame: float) -> None:
        """After a beat: the strongest onset within :data:`PHASE_RADIUS` periods of where it was predicted is
        where it was heard; :data:`PHASE_GAIN` of the difference is added to the correction of the next
        predictions (bounded by :data:`PHASE_MAX` periods)."""
        p = self._period
        r = max(1, round(PHASE_RADIUS * p))
        c = round(beat_frame)
        if now - c < r or now - c + r >= self.n_hist:
            return
        seg = self._onset.view[c - r - now - 1 : c + r - now]  # frames c - r … c + r
        i = int(np.argmax(seg))
        if seg[i] <= 0 or i in (0, seg.size - 1):  # no onset, or still rising at the edge: no evidence
            return
        if seg[i] < PHASE_MIN_REL * float(self._onset.view[-min(self.n_hist, round(2 * p)) :].max()):
            return
        err = (c - r + i) - beat_frame
        lim = PHASE_MAX * p
        self._phase_corr = min(max(self._phase_corr + PHASE_GAIN * err, -lim), lim)

    def _pll_correct(self, beat_frame: float) -> float:
        """After a beat: phase error to the strongest onset within ±p/4 of it, partly corrected."""
        p = self._period
        now = self._n - 1
        r = max(1, round(p / 4))
        lo = round(beat_frame) - r
        if lo < now - self.n_hist + 1 or round(beat_frame) + r > now:
            return beat_frame + p
        idx = np.arange(lo, round(beat_frame) + r + 1)
        vals = self._onset.view[idx - now - 1]
        err = float(idx[int(np.argmax(vals))] - beat_frame) if vals.max() > 0 else 0.0
        self._period += PLL_PERIOD_GAIN * err
        return beat_frame + PLL_PHASE_GAIN * err + self._period

    def _window_max(self, hist: _History, now: int, frame: int) -> float:
        """Largest value of ``hist`` over frames ``frame - 2 … frame + 2`` (0 if they are no longer kept)."""
        k = now - frame
        lo, hi = -k - 3, -k + 2  # frame f is at index -(now - f) - 1
        if k < 2 or -lo > hist.n:
            return 0.0
        return float(hist.view[lo : hi or None].max())

    def _metrical_check(self) -> None:
        """Where the bass (low band) says so, move to the beat level and phase a conductor beats.

        Over the last :data:`METRIC_BEATS` beats: if the low band's onsets fall between the beats rather than
        on them, the tracker is on the off-beats (shift half a beat); if one parity of beats has them and the
        other has none, it is on the subdivisions (halve the tempo, keeping the parity with the bass), unless
        that would go below :data:`MIN_HALVED_BPM`. Music without a low band (clicks) is left alone.
        """
        m = np.asarray(self._metric[-METRIC_BEATS:])
        if m.shape[0] < METRIC_BEATS or len(self._metric) % 4:
            return
        on, mid = float(np.median(m[:, 0])), float(np.median(m[:, 1]))
        if max(on, mid) < METRIC_MIN_LOW:
            return
        p = self._period
        if mid > METRIC_OFFBEAT_RATIO * on:
            self._next += p / 2  # the bass sits between the beats: half a beat later
            self._predicted = True
            self._metric.clear()
            self._phase_corr = 0.0
            logger.debug("metrical check: off-beat (on %.2f, mid %.2f); shifted half a beat", on, mid)
            return
        a, b = float(np.median(m[0::2, 0])), float(np.median(m[1::2, 0]))
        bpm = 60.0 * self.fps / p
        if min(a, b) < METRIC_HALVE_RATIO * max(a, b) and bpm / 2 >= MIN_HALVED_BPM:
            self._level /= 2
            self._period = 2 * p
            # m[-1] is the newest beat's; keep the parity that has the bass
            newest_strong = (a >= b) == ((m.shape[0] - 1) % 2 == 0)
            self._next = self._last_beat + (2 * p if newest_strong else p)
            self._predicted = True
            self._metric.clear()
            self._phase_corr = 0.0
            logger.debug("metrical check: subdivisions (%.2f vs %.2f); halved to %.1f BPM", a, b, bpm / 2)

    # -- bars -----------------------------------------------------------------------------------------
    def _label(self, index: int) -> int:
        """beat_in_bar of beat ``index``: counted from the first beat until the bar phase is decided."""
        phase = 0 if self._bar_phase is None else self._bar_phase
        return ((index - phase) % self.meter) + 1

    def _decide_bar(self, index: int, time: float) -> None:
        if self._bar_phase is not None or self.meter == 1:
            return
        if self.first_downbeat is not None:
            if time >= self.first_downbeat - 0.5 * self.state.period_s:
                self._bar_phase = index
            return
        if len(self._beat_low) >= BAR_DECISION_BEATS:
            feats = np.asarray(self._beat_low)  # (n_beats, 2): low-band flux and level (dB) at each beat
            skip = BAR_SKIP_BEATS - BAR_SKIP_BEATS % self.meter  # the first beats come before the lock
            feats = feats[skip:]
            # both in dB: the bass's rise marks bar lines; an accent (level) helps where there is no bass. Not
            # z-scored, so a band with nothing in it (clicks have no bass) adds nothing instead of its noise.
            score = feats[:, 0] + 0.5 * feats[:, 1]
            scores = [score[p :: self.meter].mean() for p in range(self.meter)]  # phase p ≡ index p + skip
            # beats so far were labelled from index 0 = beat 1; keep the phase that puts beat 1 on the bass
            self._bar_phase = int(np.argmax(scores))

    # -- main entry -----------------------------------------------------------------------------------
    def process(self, frames: OnsetFrames) -> list[BeatEvent]:
        """Consume the frames of one block; return the beats declared meanwhile (at their predicted times)."""
        new: list[BeatEvent] = []
        cols = (frames.times.tolist(), frames.onset.tolist(), frames.low.tolist(), frames.power.tolist())
        for t, o, lo, pw in zip(*cols, strict=True):
            if self._frame_time0 is None:
                self._frame_time0 = float(t)
            db = 10 * math.log10(max(pw, 1e-12))
            self._onset.push(o)
            self._low.push(lo)
            self._db.push(db)
            self._n += 1
            self._peak_db = max(self._peak_db, db)
            self._quiet_frames = self._quiet_frames + 1 if db < self._peak_db - SILENCE_DB else 0
            self._onset_norm = max(0.999 * self._onset_norm, 1e-9) if o < self._onset_norm else o
            if self._pointer is not None:
                ev = self._pointer_frame(o)
                if ev is not None:
                    new.append(ev)
                continue
            self._since_tempo += 1
            if self._n >= START_S * self.fps and self._since_tempo >= TEMPO_EVERY_S * self.fps:
                self._since_tempo = 0
                self._tempo_update()
            self._score_update(o / max(self._onset_norm, 1e-9))
            now = self._n - 1
            p = self._period
            stopped = math.isfinite(p) and self._quiet_frames > STOP_BEATS * p
            if stopped:
                self.state.stopped = self.state.active or self.state.stopped
                self.state.active = False
                self._next = float("nan")
                self._last_beat = float("nan")
                continue
            if not math.isfinite(p):
                continue
            if not math.isfinite(self._next):
                self._next = self._predict_score() if self.method == "score" else now + p
                self._predicted = self.method == "pll"
            if self.method == "score" and not self._predicted and now >= self._next - p / 2:
                # half a beat before the predicted beat: refine it on the score so far
                if not math.isfinite(self._last_beat) or now >= self._last_beat + p / 2:
                    self._next = self._predict_score()
                    self._predicted = True
            if now >= self._next - 1e-9:
                beat_frame = self._next
                time = self._t(beat_frame) - ONSET_LATENCY_S
                if self.state.beats and time <= self.state.beats[-1].time + 0.2 * p / self.fps:
                    self._next = beat_frame + p
                    continue
                new.append(self._declare(beat_frame, ONSET_LATENCY_S))
                if self.method == "score":  # only the score tracker's timing feedback reads (and pops) them
                    self._beat_exact.append(beat_frame)
                if self.method == "pll":
                    self._next = beat_frame + p  # corrected when the onsets around the beat have arrived
                    self._pll_pending = beat_frame
                else:
                    self._next = beat_frame + p
                    self._predicted = False
            if (
                self._beat_exact
                and self.method == "score"
                and now >= self._beat_exact[0] + PHASE_RADIUS * p + 1
            ):
                self._timing_feedback(now, self._beat_exact.pop(0))
            due = self._collect_features(now)
            # and the low band around the midpoint before the beat, for the metrical check
            if due is not None:
                low_beat, mid_f = due
                self._metric.append((low_beat, self._window_max(self._low, now, mid_f)))
                if (
                    len(self._metric) > 8 * METRIC_BEATS
                ):  # bounded; drops a multiple of 4 (the check's cadence)
                    del self._metric[: 4 * METRIC_BEATS]
                self._metrical_check()
            if self.method == "pll" and self._pll_pending is not None:
                bf = self._pll_pending
                if now >= bf + p / 4:
                    self._pll_pending = None
                    self._next = self._pll_correct(bf)
            self.state.active = True
            self.state.stopped = False
        self._publish(frames)
        return new

    def _pointer_frame(self, onset: float) -> BeatEvent | None:
        """One frame of the beat-pointer tracker: predict (before this frame's onset), declare a beat whose
        fixed time has come, fix the next one when it is near, then weigh the filter by the onset."""
        assert self._pointer is not None
        now = self._n - 1
        period, to_beat = self._pointer.predict()
        self._period = float(period)
        self._pointer.update(onset, self._onset_norm)
        p = self._period
        if now < START_S * self.fps:  # as the score tracker: no beat (the hand waits) before START_S of audio
            return None
        if self._quiet_frames > STOP_BEATS * p:
            self.state.stopped = self.state.active or self.state.stopped
            self.state.active = False
            self._frozen = None
            self._next = float("nan")
            return None
        self.state.active = True
        self.state.stopped = False
        ev, hit = None, False
        if self._frozen is not None and now >= self._frozen:
            ev, hit = self._pointer_beat(self._frozen), True
            self._frozen = None
        if self._frozen is None:
            last = self._last_beat if math.isfinite(self._last_beat) else -math.inf
            if to_beat <= POINTER_FREEZE * p and now + to_beat - last > POINTER_REFRACTORY * p:
                if to_beat == 0 and not hit:
                    ev = self._pointer_beat(now)
                else:
                    self._frozen = now + to_beat
        if self._frozen is not None:
            self._next = float(self._frozen)
        elif math.isfinite(self._last_beat) and self._last_beat + p > now:
            # the first guess until the filter fixes it (as the score tracker)
            self._next = self._last_beat + p
        else:
            self._next = float(now + max(to_beat, 1))
        if self._pointer_half is not None and self._pointer_count % 2 != self._pointer_half:
            self._next += p  # the next pointer beat is not declared at half level: the one after it is
        self._since_level += 1
        if self._since_level >= LEVEL_EVERY_S * self.fps:
            self._since_level = 0
            self._pointer_level(now)
        self._collect_features(now)
        return ev

    def _pointer_beat(self, frame: int) -> BeatEvent | None:
        """A beat of the pointer at ``frame``: kept for the octave check, declared unless the tracker is at half
        the pointer's level and it is of the other parity."""
        index = self._pointer_count
        self._pointer_count += 1
        self._pointer_beats.append((float(frame), index))
        oldest = self._n - self.n_hist
        while self._pointer_beats[0][0] < oldest:
            self._pointer_beats.pop(0)
        self._last_beat = float(frame)
        if self._pointer_half is not None and index % 2 != self._pointer_half:
            return None
        return self._declare(frame, POINTER_LATENCY_S)

    def _pointer_level(self, now: int) -> None:
        """The off-line octave check on the pointer's beats of the history (:data:`LEVEL_EVERY_S`): halve when
        every other beat is weak, back when no longer, each after :data:`CHALLENGE_UPDATES` same verdicts."""
        n = min(self._n, self.n_hist)
        start = now - n + 1
        beats = [(f, i) for f, i in self._pointer_beats if start + 2 <= f < now - 2]  # their onsets are in
        if len(beats) < MIN_PARITY_BEATS:
            return
        half = self._pointer_half is not None
        strong = 0
        if 60.0 * self.fps / self._period / 2 < MIN_HALVED_BPM:
            halve = False
        else:
            frames = np.array([round(f) - start for f, _ in beats])
            level = "halved" if half else "path"
            choice, strong, _ = octave_choice(
                self._onset.view[-n:], frames, None, True, None, prefer=level, standout_threshold=math.inf
            )
            halve = choice == "halved"
        run = self._level_run[1] + 1 if self._level_run[0] == halve else 1
        self._level_run = (halve, run)
        if run >= CHALLENGE_UPDATES and halve != half:
            self._pointer_half = (beats[0][1] + strong) % 2 if halve else None
            logger.debug("pointer level: %s at %.1f s", "halved" if halve else "the pointer's", self._t(now))

    def _beat_period(self) -> float:
        """The declared beats' period (frames): the tracker's, or twice the pointer's at half level."""
        return self._period * (2 if self._pointer_half is not None else 1)

    def _declare(self, beat_frame: float, latency: float) -> BeatEvent:
        """Record a beat at ``beat_frame``, heard ``latency`` s after the sound: its bar label, its event and the
        frames whose features are due once its onset is in."""
        index = len(self.state.beats)
        time = self._t(beat_frame) - latency
        self._decide_bar(index, time)
        ev = BeatEvent(index, time, self._label(index), 60.0 * self.fps / self._beat_period())
        self.state.beats.append(ev)
        self._feature_due.append((round(beat_frame), round(beat_frame - self._beat_period() / 2)))
        self._last_beat = float(beat_frame)
        return ev

    def _collect_features(self, now: int) -> tuple[float, int] | None:
        """The low band and the level around the oldest declared beat once its onset is in (frames beat-2 …
        beat+3), kept for the bar decision while it is open; returns that low band and the frame of the midpoint
        before the beat (``None`` while no beat's features are due)."""
        if not (self._feature_due and now >= self._feature_due[0][0] + 3):
            return None
        beat_f, mid_f = self._feature_due.pop(0)
        low_beat = self._window_max(self._low, now, beat_f)
        if self._bar_phase is None:  # only the bar decision reads these
            self._beat_low.append((low_beat, self._window_max(self._db, now, beat_f)))
        return low_beat, mid_f

    def _publish(self, frames: OnsetFrames) -> None:
        st = self.state
        if frames.times.size:
            st.time = float(frames.times[-1])
        p = self._beat_period()
        if np.isfinite(p):
            st.bpm = 60.0 * self.fps / p
            st.period_s = p / self.fps
        if st.active and np.isfinite(self._next):
            latency = POINTER_LATENCY_S if self._pointer is not None else ONSET_LATENCY_S
            st.next_beat = self._t(self._next) - latency
            st.next_beat_in_bar = self._label(len(st.beats))
        else:
            st.next_beat = float("nan")
