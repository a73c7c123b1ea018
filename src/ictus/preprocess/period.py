"""The beat and bar period of a repeated movement, from the motion itself (``--bpm auto``).

The hand's speed peaks once per beat, its path repeats once per bar: the beat period is read off the
autocorrelation of the speed, the bar (how many beats) off the autocorrelation of position and velocity, the
octave is decided explicitly (the fastest pulse that is about as regular as the best), the bar period is refined
by the consistency score (:mod:`ictus.preprocess.consistency`), and the downbeat is put at a kinematic landmark.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize_scalar

from ictus._validate import as_float_array, positive_float
from ictus.errors import DataError, ParameterError
from ictus.preprocess.consistency import score_period

#: beat periods considered, seconds (200 to 40 BPM)
MIN_BEAT, MAX_BEAT = 0.3, 1.5
#: a shorter beat candidate wins the octave decision if its speed autocorrelation is at least this share of the best
OCTAVE_SHARE = 0.7
#: a bar of more beats wins only if its pattern autocorrelation is higher by more than this
BAR_MARGIN = 0.05
BEATS_PER_BAR = (2, 3, 4)
#: relative search range of the bar period around the autocorrelation estimate
REFINE = 0.08
LANDMARK = "the lowest point of the hand in the mean cycle (the bottom of the main down-stroke)"


def autocorrelation(x: np.ndarray) -> np.ndarray:
    """Unbiased autocorrelation of ``x`` (n,) or (n, d), channels summed, normalised to 1 at lag 0; shape (n,)."""
    x = np.asarray(x, dtype=np.float64)
    if x.ndim == 1:
        x = x[:, None]
    x = x - x.mean(axis=0)
    n = x.shape[0]
    spec = np.fft.rfft(x, 2 * n, axis=0)
    acf = np.fft.irfft(np.abs(spec) ** 2, axis=0)[:n].sum(axis=1)
    if acf[0] <= 0:
        return np.zeros(n)
    return acf / acf[0] * n / (n - np.arange(n))


def _peaks(acf: np.ndarray, lo: int, hi: int) -> list[tuple[float, float]]:
    """Local maxima of ``acf`` in samples ``lo..hi`` as (lag in samples, refined by a parabola; value)."""
    out = []
    for k in range(max(lo, 1), min(hi, acf.size - 1)):
        if acf[k] > acf[k - 1] and acf[k] >= acf[k + 1]:
            a, b, c = acf[k - 1], acf[k], acf[k + 1]
            den = a - 2 * b + c
            shift = 0.5 * (a - c) / den if den != 0 else 0.0
            out.append((k + shift, float(b - 0.25 * (a - c) * shift)))
    return out


def _value(acf: np.ndarray, lag: float) -> float:
    return float(np.interp(lag, np.arange(acf.size), acf))


def _best_near(acf: np.ndarray, lag: float, rel: float = REFINE) -> tuple[float, float]:
    lo, hi = int(np.floor(lag * (1 - rel))), int(np.ceil(lag * (1 + rel)))
    if hi >= acf.size:
        return lag, float("nan")
    k = lo + int(np.argmax(acf[lo : hi + 1]))
    return float(k), float(acf[k])


@dataclass(frozen=True)
class PeriodEstimate:
    """Beat period, beats per bar and bar phase estimated from the motion.

    Attributes
    ----------
    beat_period, bar_period : float
        Seconds.
    bpm : float
        ``60 / beat_period``.
    beats_per_bar : int
        Given (``meter``) or estimated.
    first_downbeat : float
        Seconds from the first frame: the first occurrence of :data:`LANDMARK` (or the given ``first_beat``).
    confidence : float
        How well the motion repeats after one bar: its pattern autocorrelation at the bar lag, 0–1.
    consistency : float
        The consistency score (position channels) of bars of ``bar_period`` s.
    evidence : dict
        The numbers behind each decision (candidates and their autocorrelations).
    """

    beat_period: float
    bar_period: float
    bpm: float
    beats_per_bar: int
    first_downbeat: float
    confidence: float
    consistency: float
    meter_given: bool
    downbeat_given: bool
    evidence: dict = field(default_factory=dict)

    def notes(self) -> list[str]:
        """Lines for the user: the estimate and the evidence of each decision."""
        ev = self.evidence
        cand = ", ".join(f"{lag:.2f} s (r={r:.2f})" for lag, r in ev["beat_candidates"])
        lines = [
            f"tempo from the motion: {self.bpm:.1f} BPM, {self.beats_per_bar} beats per bar, bar period "
            f"{self.bar_period:.3f} s, first downbeat at {self.first_downbeat:.3f} s; confidence {self.confidence:.2f}"
            f" (autocorrelation after one bar), consistency {self.consistency:.2f}",
            f"  beat: the hand's speed repeats at {cand}; {ev['octave']}",
            f"  bar: {ev['bar']}",
            f"  downbeat: {ev['downbeat']}",
        ]
        return lines

    def metadata(self) -> dict:
        """JSON-ready provenance for ``Recording.metadata["tempo_estimate"]``."""
        return {
            "bpm": self.bpm,
            "beat_period": self.beat_period,
            "bar_period": self.bar_period,
            "beats_per_bar": self.beats_per_bar,
            "first_downbeat": self.first_downbeat,
            "confidence": self.confidence,
            "consistency": self.consistency,
            "meter_given": self.meter_given,
            "downbeat_given": self.downbeat_given,
            "evidence": {k: v for k, v in self.evidence.items() if k != "beat_candidates"}
            | {"beat_candidates": [[float(a), float(b)] for a, b in self.evidence["beat_candidates"]]},
        }


def estimate_period(
    signal: np.ndarray,
    *,
    sample_rate: float,
    meter: int | None = None,
    first_beat: float | None = None,
    channels: tuple[int, ...] | None = None,
    n_samples: int = 100,
    drop_first: int = 0,
    drop_last: int = 0,
    n_grid: int = 41,
    polish: bool = True,
) -> PeriodEstimate:
    """Estimate the beat period, beats per bar and downbeat of a repeated hand movement.

    1. **Beat.** Autocorrelation of the hand's speed (``|velocity|``) at lags 0.3–1.5 s; among its peaks the
       *shortest* whose height is at least :data:`OCTAVE_SHARE` of the highest is the beat (half a beat does not
       repeat, two beats repeat as well as one: the octave decision takes the fastest regular pulse).
    2. **Bar.** ``meter`` if given; else the smallest of 2, 3, 4 beats at which the autocorrelation of position and
       velocity is within :data:`BAR_MARGIN` of the best of them.
    3. **Refinement.** The bar period maximising the consistency score of the position channels of ``channels``
       within ±8 % of the autocorrelation peak of position and velocity near ``beats_per_bar × beat``.
    4. **Downbeat.** ``first_beat`` if given, else the first :data:`LANDMARK` (minimum of the vertical position of
       the mean cycle).

    Parameters
    ----------
    signal : array, shape (n_frames, 2 d)
        Hand positions (d = 2 or 3: x lateral, y vertical[, z depth], m) then velocities (m/s) in the chest frame
        (:func:`ictus.preprocess.frame.project_hand`).
    sample_rate : float
        Hz.
    meter : int, optional
        Beats per bar, if known.
    first_beat : float, optional
        The time of a downbeat (s), if known.
    channels : tuple of int, optional
        Columns scored in the refinement (default all): what the gestures will hold, e.g. ``(0, 1, 3, 4)`` for
        2-D gestures from a 3-D signal. The first half are positions.
    n_samples : int
        Samples per cycle in the scoring.
    drop_first, drop_last : int
        Bars left out of the scoring at the start and the end (as preprocessing will drop them).
    n_grid, polish : int, bool
        Bar periods tried in the refinement, and whether the best is then polished by a bounded search (a quick
        check, as in every ``preprocess``, uses a coarse grid without polishing).

    Returns
    -------
    PeriodEstimate

    Raises
    ------
    DataError
        A take too short for three cycles of the slowest beat considered, or a speed that does not repeat.
    """
    x = as_float_array(signal, "signal", ndim=2)
    fs = positive_float(sample_rate, "sample_rate")
    if x.shape[1] % 2 or x.shape[1] < 2:
        raise ParameterError(f"signal must hold positions then velocities, got {x.shape[1]} columns")
    d = x.shape[1] // 2
    pos, vel = x[:, :d], x[:, d:]
    n = x.shape[0]
    duration = n / fs
    if meter is not None and not 1 <= int(meter) <= 16:
        raise ParameterError(f"meter must be 1..16 beats per bar, got {meter}")
    speed = autocorrelation(np.linalg.norm(vel, axis=1))
    pattern = 0.5 * (autocorrelation(pos) + autocorrelation(vel))
    max_lag = duration / 3  # at least three repetitions of anything we accept
    hi = min(MAX_BEAT, max_lag)
    if hi <= MIN_BEAT:
        raise DataError(
            f"the take lasts {duration:.2f} s: too short to find a beat of at least {MIN_BEAT:g} s three times"
        )
    peaks = _peaks(speed, int(MIN_BEAT * fs), int(np.ceil(hi * fs)))
    peaks = [(lag / fs, r) for lag, r in peaks if r > 0]
    if not peaks:
        raise DataError(
            "the hand's speed does not repeat at any beat period between 0.3 and 1.5 s (40–200 BPM); "
            "give --bpm, or check --hand"
        )
    best_r = max(r for _, r in peaks)
    beat, beat_r = next((lag, r) for lag, r in peaks if r >= OCTAVE_SHARE * best_r)
    half, double = (
        _value(speed, beat * fs / 2),
        _value(speed, beat * fs * 2) if 2 * beat * fs < n else float("nan"),
    )
    octave = (
        f"the shortest of them with r >= {OCTAVE_SHARE:g} x the best ({best_r:.2f}) is the beat, {beat:.3f} s "
        f"(r={beat_r:.2f}); half of it does not repeat (r={half:.2f}), twice it does "
        f"(r={double:.2f}): {60 / beat:.1f} BPM, not {120 / beat:.1f} or {30 / beat:.1f}"
    )
    # beats per bar
    options = {}
    for m in BEATS_PER_BAR:
        if m * beat * (1 + REFINE) <= max_lag:
            options[m] = _best_near(pattern, m * beat * fs)[1]
    if meter is not None:
        m = int(meter)
        if m * beat * (1 - REFINE) > max_lag:
            raise DataError(
                f"the take lasts {duration:.2f} s: too short for three bars of {m} beats of {beat:.2f} s; "
                "give --bpm and --first-beat"
            )
        r = _best_near(pattern, m * beat * fs)[1]
        bar_text = f"{m} beats per bar (given); position/velocity autocorrelation after {m} beats r={r:.2f}"
    else:
        if not options:
            raise DataError(
                f"the take lasts {duration:.2f} s: too short for three bars of two {beat:.2f} s beats"
            )
        top = max(options.values())
        m = next(k for k in sorted(options) if options[k] >= top - BAR_MARGIN)
        listed = ", ".join(f"{k} beats r={v:.2f}" for k, v in options.items())
        bar_text = (
            f"{m} beats per bar (estimated): the path repeats after {listed}; the fewest beats within "
            f"{BAR_MARGIN:g} of the best"
        )
    # refine the bar period by the consistency score of the bars preprocessing will cut: from the downbeat,
    # without the first and last bar
    cols = list(channels) if channels is not None else list(range(x.shape[1]))
    scored = x[:, cols]
    n_pos = max(len(cols) // 2, 1)
    from ictus.preprocess.consistency import cycles_at

    if first_beat is not None:
        first_given = float(first_beat)
        if not np.isfinite(first_given) or first_given < 0 or first_given > duration:
            raise ParameterError(
                f"--first-beat must be a time within the take (0..{duration:.2f} s), got {first_beat}"
            )

    def downbeat(period: float) -> float:
        if first_beat is not None:
            return first_given
        cyc = cycles_at(pos[:, 1:2], fs, period, n_samples=200)
        return int(np.argmin(cyc.mean(axis=0)[:, 0])) / 200 * period

    def score(period: float) -> float:
        s = score_period(
            scored,
            fs,
            period,
            start=downbeat(period),
            n_samples=n_samples,
            drop_first=drop_first,
            drop_last=drop_last,
        )[:n_pos]
        return float(np.nanmean(s)) if np.isfinite(s).any() else -np.inf

    lag, r_lag = _best_near(pattern, m * beat * fs)
    guess = lag / fs if np.isfinite(r_lag) else m * beat  # the path's own repetition near m beats
    lo, hi_p = guess * (1 - REFINE), min(guess * (1 + REFINE), (n - 1) / fs / 3)
    if hi_p <= lo:
        hi_p = guess
        lo = min(lo, guess)
    grid = np.linspace(lo, hi_p, max(int(n_grid), 3))
    values = np.array([score(p) for p in grid])
    k = int(np.argmax(values))
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
    bar, best = float(grid[k]), float(values[k])
    if polish and b > a:
        res = minimize_scalar(lambda p: -score(p), bounds=(a, b), method="bounded", options={"xatol": 1e-4})
        if -res.fun > best:
            bar, best = float(res.x), float(-res.fun)
    if not np.isfinite(best):
        raise DataError(f"the take lasts {duration:.2f} s: too short for three whole bars of {guess:.2f} s")
    bar_text += (
        f"; bar period refined to {bar:.3f} s (consistency {best:.2f}; the path repeats after {guess:.3f} s, "
        f"{m} x the beat is {m * beat:.3f} s)"
    )
    first = float(downbeat(bar))
    if first_beat is not None:
        down_text = f"given with --first-beat: {first:.3f} s"
    else:
        down_text = f"at {LANDMARK}, {first:.3f} s into each bar: first at {first:.3f} s"
    confidence = float(np.clip(_best_near(pattern, bar * fs, 0.02)[1], 0.0, 1.0))
    evidence = {
        "beat_candidates": [(round(lag, 4), round(r, 4)) for lag, r in peaks],
        "octave": octave,
        "bar": bar_text,
        "downbeat": down_text,
        "bar_options": {str(k): float(v) for k, v in options.items()},
        "landmark": LANDMARK if first_beat is None else "given",
    }
    return PeriodEstimate(
        beat_period=bar / m,
        bar_period=bar,
        bpm=60.0 * m / bar,
        beats_per_bar=m,
        first_downbeat=first,
        confidence=confidence,
        consistency=best,
        meter_given=meter is not None,
        downbeat_given=first_beat is not None,
        evidence=evidence,
    )
