"""Meter and bar lines from the audio: beats per bar (2, 3, 4; 6/8 as compound duple) section by section,
with a confidence, and the downbeat of every bar.

A hidden Markov model walks the beats through the positions of a bar (state = meter m, position k); every
beat's accents (low-band flux, harmonic change, onset strength: :func:`ictus.music.downbeat.beat_accents`)
are scored against a template of what position k of an m-beat bar sounds like, and the meter may change only
at a bar line, at a cost. Viterbi gives the sections; each section's bar phase is then re-checked with the
bar-to-bar chord change (:func:`ictus.music.downbeat.downbeat_scores`), and its subdivision (beats of two or
three) tells 2/4 from 6/8.
"""

from __future__ import annotations

import itertools
import logging
from dataclasses import dataclass, field

import numpy as np

from ictus.errors import ParameterError
from ictus.meter import TimeSignature, meter_for_beats
from ictus.music.downbeat import assign_bars, beat_accents, downbeat_scores
from ictus.music.features import SpectralFeatures

logger = logging.getLogger(__name__)

#: Mean accents (low-band flux, chroma change, onset strength, two-beat chroma change; z-scores) at each position of a bar, per meter.
#: Fitted on the *tune* part of the development set's annotated beats (``python -m benchmarks.bench_beats
#: --fit-meter``, see docs/beats.md); position 1 is the downbeat.
TEMPLATES: dict[int, tuple[tuple[float, ...], ...]] = {
    2: ((0.82, 0.22, 0.05, 0.26), (-0.84, -0.22, -0.05, -0.27)),
    3: ((1.13, 0.27, 0.39, 0.37), (-0.70, -0.26, -0.35, -0.27), (-0.47, -0.02, -0.05, -0.11)),
    4: (
        (0.83, 0.22, 0.36, 0.31),
        (-0.66, -0.04, -0.28, 0.01),
        (0.14, -0.15, -0.41, -0.27),
        (-0.33, -0.04, 0.35, -0.07),
    ),
}
#: Cost (nats) of a meter change at a bar line: a piece changes meter rarely, and a section needs several
#: bars of evidence to beat this. Tune part (meter right / downbeat F): 4 → .874/.850, 6 and 8 → .874/.854,
#: 10–16 → .853/.845 (the 4/4 → 3/4 concatenation was then read as 4/4 throughout).
SWITCH_COST = 8.0
#: Log-prior of each meter (4/4 and 3/4 are the commonest in the music conductors meet).
METER_PRIOR = {2: -0.3, 3: 0.0, 4: 0.0}
#: A section whose subdivision score (:func:`subdivision_score`) is above this is in threes: 2 beats per bar
#: in threes is 6/8 (tune part: 2/4 and 4/4 pieces ≤ 0.21, 6/8 pieces ≥ 0.48 but for two).
COMPOUND_THRESHOLD = 0.3
#: Delay of the onset envelope behind the sound (s), as in the beat tracker.
ONSET_DELAY_S = 0.040
#: Fewer beats than this (three bars of four) have no per-beat template fit (:func:`template_fit`). (An earlier
#: rule *assumed* 4/4 below it; on clips of 3–6 s cut from the tune part's pieces estimating was right on
#: .41–.65 of them and assuming 4/4 on .29–.35, so the rule was removed.)
MIN_METER_BEATS = 12
#: Temperature of the meter posterior (:func:`meter_posterior`): the four accents are correlated and the unit
#: spread is not their real one, so the raw log-likelihoods overstate the evidence. Fitted on the tune part
#: (460 clips: every single-meter version whole and cut to 3, 4, 6, 8 s, tracked beats) so that the posterior
#: of the chosen meter is calibrated: expected calibration error 1.5 / 2 / 2.5 / 3 → .098 / .053 / .054 / .084
#: (the earlier 1 − exp(−margin/6) · min(1, beats/12): .318, far too low on short clips).
METER_TEMPERATURE = 2.0
#: Sections shorter than this many beats are merged into their neighbour.
MIN_SECTION_BEATS = 8


@dataclass(frozen=True)
class MeterSection:
    """A stretch of the piece in one meter.

    Parameters
    ----------
    start : int
        Index of its first beat: a downbeat of its meter (after the first section).
    start_s : float
        Its time (s); the first section starts at 0.
    time_signature : TimeSignature
    confidence : float
        In [0, 1]: the posterior probability of its beats per bar (:func:`meter_posterior`), calibrated on the
        tune part so that sections read at confidence c are right about a fraction c of the time.
    subdivision_score : float
        Evidence for beats in threes (> :data:`COMPOUND_THRESHOLD`) rather than twos.
    """

    start: int
    start_s: float
    time_signature: TimeSignature
    confidence: float
    subdivision_score: float


@dataclass(frozen=True, eq=False)
class BarLines:
    """Bar positions of every beat and the meter sections.

    Parameters
    ----------
    beat_in_bar : array of int, shape (n_beats,)
        1 at downbeats, up to the section's beats per bar.
    sections : list of MeterSection
    """

    beat_in_bar: np.ndarray
    sections: list[MeterSection] = field(default_factory=list)

    @property
    def main(self) -> MeterSection:
        """The section with the most beats."""
        ends = [s.start for s in self.sections[1:]] + [self.beat_in_bar.size]
        return max(zip(self.sections, ends, strict=True), key=lambda se: se[1] - se[0].start)[0]

    @property
    def confidence(self) -> float:
        """The lowest section confidence."""
        return min(s.confidence for s in self.sections)


def _emissions(acc: np.ndarray) -> tuple[list[tuple[int, int]], np.ndarray]:
    states = [(m, k) for m in sorted(TEMPLATES) for k in range(m)]
    mu = np.array([TEMPLATES[m][k] for m, k in states])  # (n_states, n_features)
    # unit spread for every feature and position (fitted spreads were measured and did worse on the tune part:
    # the narrow weak-beat positions of 2/4 then won too often)
    ll = -0.5 * ((acc[:, None, :] - mu[None, :, :]) ** 2).sum(axis=2)  # (n_beats, n_states)
    return states, ll


def _viterbi(
    ll: np.ndarray, states: list[tuple[int, int]], switch_cost: float, allowed: set[int]
) -> np.ndarray:
    n, s = ll.shape
    idx = {st: i for i, st in enumerate(states)}
    log_t = np.full((s, s), -np.inf)
    for (m, k), i in idx.items():
        if m not in allowed:
            continue
        if k + 1 < m:
            log_t[i, idx[(m, k + 1)]] = 0.0
        else:  # a bar line: the same meter again, or another at a cost
            for m2 in allowed:
                log_t[i, idx[(m2, 0)]] = 0.0 if m2 == m else -switch_cost
    prior = np.array([METER_PRIOR.get(m, 0.0) if m in allowed else -np.inf for m, _ in states])
    score = ll[0] + prior
    back = np.zeros((n, s), dtype=np.int64)
    for i in range(1, n):
        cand = score[:, None] + log_t
        back[i] = np.argmax(cand, axis=0)
        score = cand[back[i], np.arange(s)] + ll[i]
    path = np.empty(n, dtype=np.int64)
    path[-1] = int(np.argmax(score))
    for i in range(n - 1, 0, -1):
        path[i - 1] = back[i, path[i]]
    return path


def _best_single(ll: np.ndarray, states: list[tuple[int, int]], m: int) -> float:
    """Best log-likelihood of beats ``ll`` all in meter ``m`` (any phase)."""
    cols = [i for i, (mm, _) in enumerate(states) if mm == m]
    n = ll.shape[0]
    best = -np.inf
    for p in range(m):
        k = (np.arange(n) + p) % m
        best = max(best, float(ll[np.arange(n), np.array(cols)[k]].sum()))
    return best + METER_PRIOR.get(m, 0.0)


def meter_posterior(
    ll: np.ndarray, states: list[tuple[int, int]], *, temperature: float = METER_TEMPERATURE
) -> dict[int, float]:
    """Posterior probability of each beats-per-bar given beats' template log-likelihoods, any bar phase.

    ``P(m) ∝ exp(prior(m)) · (1/m) Σ_p exp(L(m, p) / T)``, where ``L(m, p) = Σ_i ll[i, (m, (i − p) mod m)]`` is
    the log-likelihood of the beats as bars of ``m`` with the first downbeat at beat ``p``, ``prior`` is
    :data:`METER_PRIOR` and ``T`` the temperature (:data:`METER_TEMPERATURE`). Few beats give little evidence and
    a posterior near the prior; no beats give the prior itself.

    Parameters
    ----------
    ll : array, shape (n_beats, n_states)
        Per-beat log-likelihood of every (meter, position) state (``_emissions``).
    states : list of (m, k)
        The state of each column.
    temperature : float
        Divides the log-likelihoods (> 0).

    Returns
    -------
    dict
        ``{m: probability}`` over the meters of :data:`TEMPLATES`, summing to 1.

    Examples
    --------
    >>> states = [(m, k) for m in (2, 3, 4) for k in range(m)]
    >>> p = meter_posterior(np.zeros((0, len(states))), states)
    >>> round(p[3], 3), round(sum(p.values()), 6)
    (0.365, 1.0)
    """
    if not temperature > 0:
        raise ParameterError(f"temperature must be > 0, got {temperature!r}")
    ll = np.asarray(ll, dtype=float)
    n = ll.shape[0]
    idx = np.arange(n)
    meters = sorted({m for m, _ in states})
    log_p = []
    for m in meters:
        cols = np.array([i for i, (mm, _) in enumerate(states) if mm == m])
        per_phase = np.array([ll[idx, cols[(idx - p) % m]].sum() for p in range(m)]) / temperature
        top = float(per_phase.max())
        log_p.append(METER_PRIOR.get(m, 0.0) + top + np.log(np.exp(per_phase - top).mean()))
    log_p_arr = np.array(log_p)
    w = np.exp(log_p_arr - log_p_arr.max())
    return dict(zip(meters, (w / w.sum()).tolist(), strict=True))


def template_fit(times: np.ndarray, features: SpectralFeatures) -> float:
    """Per-beat log-likelihood of ``times`` under the best-fitting meter template (any phase), or ``-inf`` for
    fewer than :data:`MIN_METER_BEATS` beats."""
    times = np.asarray(times, dtype=float)
    if times.size < MIN_METER_BEATS:
        return -np.inf
    states, ll = _emissions(beat_accents(times, features))
    return max(_best_single(ll, states, m) for m in TEMPLATES) / times.size


def template_phase(ll: np.ndarray, states: list[tuple[int, int]], m: int) -> int:
    """The bar phase (0-based index mod ``m`` of the first downbeat) under which beats ``ll`` fit the templates
    of meter ``m`` best (the position sequence k = (i - phase) mod m)."""
    cols = np.array([i for i, (mm, _) in enumerate(states) if mm == m])
    n = ll.shape[0]
    idx = np.arange(n)
    return int(np.argmax([ll[idx, cols[(idx - p) % m]].sum() for p in range(m)]))


def subdivision_score(times: np.ndarray, features: SpectralFeatures) -> float:
    """Evidence that the beats divide in three rather than two (z-units; > 0: threes).

    The onset envelope of every beat interval is resampled to 12 points and averaged (a beat-synchronous
    profile); the score is its mean at 1/3 and 2/3 of the beat minus its mean at 1/4, 1/2 and 3/4, over the
    profile's spread. 0 when there are fewer than 4 beats.
    """
    times = np.asarray(times, dtype=float)
    if times.size < 4:
        return 0.0
    # the onset envelope reports a rise ~40 ms after it (ictus.music.beats.ONSET_LATENCY_S)
    grid = times[:-1, None] + np.diff(times)[:, None] * (np.arange(12) / 12.0)[None, :] + ONSET_DELAY_S
    frame_t = np.arange(features.n_frames) / features.fps
    profile = np.interp(grid, frame_t, features.onset).mean(axis=0)
    spread = float(profile[1:].std()) or 1.0
    return float((0.5 * (profile[4] + profile[8]) - (profile[3] + profile[6] + profile[9]) / 3.0) / spread)


def estimate_bars(
    times: np.ndarray,
    *,
    features: SpectralFeatures,
    meter: TimeSignature | None = None,
    switch_cost: float = SWITCH_COST,
) -> BarLines:
    """Meter sections and ``beat_in_bar`` of tracked beats.

    Parameters
    ----------
    times : array, shape (n_beats,)
        Beat times in seconds.
    features : SpectralFeatures
        The piece's features (:func:`ictus.music.features.spectral_features`).
    meter : TimeSignature, optional
        A given meter: one section, only its bar phase is estimated (confidence 1).
    switch_cost : float
        Cost of a meter change (nats); ``inf`` keeps one meter for the whole piece.

    Returns
    -------
    BarLines
    """
    times = np.asarray(times, dtype=float)
    n = times.size
    if meter is not None or n < 2:
        # given (or a single beat): only the bar phase is estimated
        ts = meter if meter is not None else TimeSignature(4, 4)
        m = ts.beats
        if 1 < m <= n and m in TEMPLATES:
            states, ll = _emissions(beat_accents(times, features))
            phase = template_phase(ll, states, m)
        elif 1 < m <= n:
            phase = int(np.argmax(downbeat_scores(times, features=features, meter=m)))
        else:
            phase = 0
        section = MeterSection(
            0, 0.0, ts, 1.0 if meter is not None else 0.0, subdivision_score(times, features)
        )
        return BarLines(assign_bars(n, meter=m, phase=phase), [section])
    acc = beat_accents(times, features)
    states, ll = _emissions(acc)
    path = _viterbi(ll, states, switch_cost, set(TEMPLATES))
    meters = np.array([states[i][0] for i in path])
    # sections: runs of one meter, short ones merged into the previous
    starts = [0] + [i for i in range(1, n) if meters[i] != meters[i - 1]]
    merged: list[int] = []
    for s in starts:
        if merged and s - merged[-1] < MIN_SECTION_BEATS:
            continue
        merged.append(s)
    if len(merged) > 1 and n - merged[-1] < MIN_SECTION_BEATS:
        merged.pop()
    bounds = [*merged, n]
    bib = np.empty(n, dtype=np.int64)
    sections = []
    for a, b in itertools.pairwise(bounds):
        seg_ll = ll[a:b]
        scores = {m: _best_single(seg_ll, states, m) for m in TEMPLATES}
        m = max(scores, key=scores.get)
        # the chosen meter's posterior: calibrated, and low where few beats say little (a short clip)
        conf = meter_posterior(seg_ll, states)[m]
        seg_times = times[a:b]
        sub_score = subdivision_score(seg_times, features)
        compound = m in (2, 4) and sub_score > COMPOUND_THRESHOLD
        phase = template_phase(seg_ll, states, m) if b - a >= m else 0
        if compound and m == 4:
            # four dotted-quarter beats in threes: two bars of 6/8 (12/8 is not a meter ictus conducts)
            m, phase = 2, phase % 2
        bib[a:b] = assign_bars(b - a, meter=m, phase=phase)
        ts = meter_for_beats(m, compound=compound)
        start = a
        if sections and bib[a] != 1:
            # a meter changes at a bar line: the beats before this section's first downbeat end the last bar
            # of the previous section, counted on in its meter
            first = a + int(np.flatnonzero(bib[a:b] == 1)[0]) if np.any(bib[a:b] == 1) else a
            prev_m = sections[-1].time_signature.beats
            for i in range(a, first):
                bib[i] = bib[i - 1] % prev_m + 1
            start = first
        sections.append(MeterSection(start, 0.0 if start == 0 else float(times[start]), ts, conf, sub_score))
    logger.debug(
        "meter sections: %s",
        [(s.start_s, s.time_signature.label, round(s.confidence, 2)) for s in sections],
    )
    return BarLines(bib, sections)


def fit_templates(examples: list[tuple[np.ndarray, np.ndarray, int]]) -> dict[int, np.ndarray]:
    """Mean accents per bar position from annotated beats: ``examples`` of (accents (n, 4), beat_in_bar (n,), m).

    Returns ``{m: array (m, 4)}``, what :data:`TEMPLATES` holds (rounded).
    """
    out = {}
    for m in sorted({e[2] for e in examples}):
        rows = [np.concatenate([a[b == k + 1] for a, b, mm in examples if mm == m]) for k in range(m)]
        out[m] = np.array([r.mean(axis=0) if r.size else np.zeros(examples[0][0].shape[1]) for r in rows])
    return out
