"""The tempo octave: which metrical level of the tracked pulse is the beat a conductor beats.

The Viterbi tempo path (:mod:`ictus.music.tempo`) settles most of the level; this module checks it on the
beats themselves (docs/beats.md, step 4): subdivisions as strong as the beats make the faster level the beat,
every other beat weak makes the slower level the beat, and a piece whose path jumps is decided section by
section with a hysteresis, so that a section leaves the whole piece's level only on clear evidence.
"""

from __future__ import annotations

import itertools
import logging
from dataclasses import dataclass, field

import numpy as np

from ictus.music.dp import dp_beats, period_frames, strength_at
from ictus.music.tempo import TempoPrior, TempoSalience, refine_path

logger = logging.getLogger(__name__)

#: Subdivisions whose onsets are at least this fraction of the beats' own make the faster level the beat (0.97:
#: tune part, octave errors 19 → 17 against 0.95, same at 0.99; halving at 0.56 instead of 0.6 would save two more
#: there but no longer halves the demo music at 55 BPM, parity 0.598, so it stays 0.6).
DOUBLE_THRESHOLD = 0.97
#: A path at least this fast (BPM) whose beats fall in groups of three, one strong and two weaker than this
#: fraction of it, is beaten at a third of the tempo (6/8 tracked at the eighth note: the dotted quarter).
THIRD_MIN_BPM = 120.0
THIRD_THRESHOLD = 0.7
#: Every other beat weaker than this fraction of the others makes the slower level the beat.
HALVE_THRESHOLD = 0.6
#: Weak beats this many times above the 90th percentile of the onsets between beats (accented metronome:
#: about 9; real music: 1–4; clean synthesised music: over 20) …
STANDOUT_THRESHOLD = 5.0
#: … whose per-band onset spectrum matches the strong beats' this closely (cosine; same click: 0.98, hi-hat
#: off-beats against kick/snare beats: 0.87) are beats in their own right, not subdivisions.
TIMBRE_THRESHOLD = 0.95
#: Beats whose onsets at 1/3 and 2/3 exceed those at 1/4, 1/2, 3/4 by this fraction of the beat's own
#: (:func:`compound_strength`) divide in three and are never halved. Tune part, beats along the tempo path:
#: every 6/8 version tracked at the dotted quarter 0.05–0.52, every other version at most 0.02.
COMPOUND_MIN = 0.04
#: Beats whose onsets halfway through exceed those at 1/3 and 2/3 by more than this fraction of the beat's own
#: (:func:`compound_strength` at most ``-DIVIDED_MIN``) divide in two: they have a subdivision of their own, so
#: they are beats, not the subdivisions of a slower beat (those have nothing inside them), and are not halved.
#: Tune part and the extra tuning material (``benchmarks/devset_extra.py``), beats along the tempo path: the
#: versions rightly halved −0.01 … +0.03, those wrongly halved (legato strings, glides) −0.04 … −0.09; 0.02 and
#: 0.03 give the same results there, 0.045 and 0.06 lose 1 and 8 of the 11 fixes (docs/beats.md).
DIVIDED_MIN = 0.03
#: The octave check needs at least this many beats (a short clip keeps the Viterbi path's level).
MIN_PARITY_BEATS = 8
#: Two adjacent sections whose tempi (at their chosen levels) are within this fraction of a 2:1 ratio are one
#: tempo at two metrical levels (the same tolerance as :func:`ictus.music.evaluate.is_octave_error`).
OCTAVE_TOLERANCE = 0.08
#: Sections between sudden tempo jumps get their own octave check when they hold at least this many beats …
MIN_SECTION_BEATS = 16
#: … or span at least this many seconds (a slow tempo held for 12 s after a change is 10–13 beats: 16 beats
#: would merge it into its neighbour, whose level it then takes). Tune part and the tuning-only material
#: (``benchmarks/devset_extra.py``, both batches), octave errors: without 7 / 26 / 24; 8 s 7 / 24 / 19 (and one tune
#: version at a wrong level in one 8-s window); 10 s 7 / 23 / 19; 12 s 7 / 25 / 22 (docs/beats.md).
MIN_SECTION_SECONDS = 10.0
#: … and leave the whole piece's octave level only when their parity ratio clears the threshold by this much.
SECTION_MARGIN = 0.1
#: … except that the hysteresis favours, instead of the piece's level, the level nearest in tempo to the previous
#: section's when that shrinks the tempo change at their boundary by at least this (octaves): 2·log2(3/2) − 1,
#: i.e. only where the section's tempo is more than 3:2 off its predecessor's (the development set's sudden
#: changes are ×0.7–1.4, 0.51 octave at most; a path that jumps further has most likely changed level).
NEARER_OCTAVES = 2.0 * np.log2(1.5) - 1.0
#: Bare beats (nothing inside them: :func:`compound_strength` between ``-DIVIDED_MIN`` and ``COMPOUND_MIN``)
#: along a path of at least :data:`THIRD_MIN_BPM` are halved when every other one is weaker than this fraction
#: of the others (not :data:`HALVE_THRESHOLD`): fast beats with no subdivision of their own are most likely the
#: subdivisions of a slower beat. Tune part and extra material: 0.75 / 0.8 / 0.85 → extra octave errors 26 / 26
#: / 26 (from 30), CMLt .859 / .864 / .864; 0.85 halves a tune-part 6/8 piece; from 100 BPM instead of 120, one
#: more fix and two breaks (docs/beats.md).
BARE_HALVE_THRESHOLD = 0.8


def parity_ratio(onset: np.ndarray, frames: np.ndarray) -> tuple[float, int, float]:
    """Alternate-beat statistics of a beat sequence.

    Returns ``(ratio, strong, standout)``: weaker / stronger median onset strength of the two parities (NaN
    if there are too few beats), the stronger parity (0 or 1), and the weaker parity's median strength over
    the 90th percentile of the onset envelope between beats (large when even the weak beats are isolated,
    clear events, as in an accented metronome; about 1–3 for subdivisions in real music).
    """
    s = strength_at(onset, frames)
    if s.size < MIN_PARITY_BEATS:
        return float("nan"), 0, float("nan")
    a, b = float(np.median(s[0::2])), float(np.median(s[1::2]))
    strong = 0 if a >= b else 1
    between = np.ones(onset.size, dtype=bool)
    for d in range(-2, 3):
        between[np.clip(frames + d, 0, onset.size - 1)] = False
    background = float(np.percentile(onset[between], 90)) if between.any() else 0.0
    standout = min(a, b) / background if background > 0 else float("inf")
    return (min(a, b) / max(a, b) if max(a, b) > 0 else 1.0), strong, standout


def triple_ratio(onset: np.ndarray, frames: np.ndarray) -> tuple[float, int]:
    """Beats in threes: the stronger of the two weaker phases' median onset strength over the strongest's
    (NaN with too few beats), and the strongest phase (0, 1 or 2)."""
    s = strength_at(onset, frames)
    if s.size < 2 * MIN_PARITY_BEATS:
        return float("nan"), 0
    med = np.array([np.median(s[k::3]) for k in range(3)])
    strong = int(np.argmax(med))
    rest = np.delete(med, strong)
    return (float(rest.max() / med[strong]) if med[strong] > 0 else 1.0), strong


def compound_strength(onset: np.ndarray, frames: np.ndarray) -> float:
    """How much the beats divide in three: the beat-synchronous onset profile's mean at 1/3 and 2/3 of the beat
    minus its mean at 1/4, 1/2 and 3/4, as a fraction of its value on the beat (0 with fewer than 4 beats).

    Unlike :func:`ictus.music.barlines.subdivision_score` (normalised by the spread inside the beat, for telling
    6/8 from 2/4 on beats known to be beats) this is relative to the beat itself, so beats with nothing inside
    them score 0 instead of amplifying their noise.

    Examples
    --------
    >>> onset = np.zeros(400)
    >>> onset[::12] = 1.0
    >>> onset[4::12] = onset[8::12] = 0.4   # every beat divided in three
    >>> round(compound_strength(onset, np.arange(0, 390, 12)), 2)
    0.4
    >>> onset[4::12] = onset[8::12] = 0.0
    >>> onset[6::12] = 0.4                  # … or in two
    >>> bool(compound_strength(onset, np.arange(0, 390, 12)) < 0)
    True
    """
    frames = np.asarray(frames, dtype=float)
    if frames.size < 4:
        return 0.0
    grid = frames[:-1, None] + np.diff(frames)[:, None] * (np.arange(12) / 12.0)[None, :]
    profile = np.interp(grid, np.arange(onset.size), onset).mean(axis=0)
    if profile[0] <= 0:
        return 0.0
    return float(
        (0.5 * (profile[4] + profile[8]) - (profile[3] + profile[6] + profile[9]) / 3.0) / profile[0]
    )


def parity_timbre(band_flux: np.ndarray | None, onset: np.ndarray, frames: np.ndarray) -> float:
    """Cosine similarity of the mean per-band onset spectra of the two beat parities (1 = same sound).

    1.0 when no band flux is available (an onset envelope was given instead of audio).
    """
    if band_flux is None or frames.size < 2:
        return 1.0
    n = min(onset.size, band_flux.shape[1])
    lo = np.clip(frames - 1, 0, n - 1)
    window = np.stack([onset[np.clip(lo + d, 0, n - 1)] for d in range(3)])
    peak = np.clip(lo + np.argmax(window, axis=0), 0, n - 1)  # the strongest frame within ±1 of each beat
    a = band_flux[:, peak[0::2]].mean(axis=1)
    b = band_flux[:, peak[1::2]].mean(axis=1)
    denom = float(np.linalg.norm(a) * np.linalg.norm(b))
    return float(a @ b) / denom if denom > 0 else 1.0


def bins_per_octave(sal: TempoSalience) -> float:
    return 1.0 / np.log2(sal.bpm[1] / sal.bpm[0]) if sal.bpm.size > 1 else 36.0


def tempo_sections(
    path: np.ndarray,
    times: np.ndarray,
    beat_times: np.ndarray,
    *,
    bins_per_octave: float,
    jump_octaves: float = 0.15,
    glide_octaves: float = 0.18,
    min_beats: int = MIN_SECTION_BEATS,
    min_seconds: float = MIN_SECTION_SECONDS,
) -> list[tuple[float, float]]:
    """Split a piece at the tempo path's sudden jumps into sections of at least ``min_beats`` beats (or
    ``min_seconds`` from their first beat to their last).

    Parameters
    ----------
    path : array of int, shape (n_windows,)
        Viterbi tempo path (indices into a log-tempo grid of ``bins_per_octave``).
    times : array, shape (n_windows,)
        Window times in seconds.
    beat_times : array, shape (n_beats,)
        Beats tracked along the path (s), to count each section's beats.
    bins_per_octave : float
        Resolution of the tempo grid.
    jump_octaves : float
        A step of the path by at least this much between two windows (0.5 s apart) is a jump (gradual
        changes such as the 90↔140 BPM glide move by under 0.03 octave per window).
    min_beats : int
        A section with fewer beats is merged into the previous one (or, for the first, into the next) …
    min_seconds : float
        … unless its beats span at least this long (a slow tempo has few beats in a long section).

    Returns
    -------
    list of (start_s, end_s)
        Consecutive sections covering ``[-inf, inf)``; a single section when the path does not jump.
    """
    jumps = np.flatnonzero(np.abs(np.diff(path)) >= jump_octaves * bins_per_octave) + 1
    cuts = [float(times[j]) - 0.25 for j in jumps]  # halfway between the two windows
    # a fast glide between two tempi (the path often glides through a subito change over a few windows)
    lag = 8
    if path.size > lag:
        steep = np.abs(path[lag:] - path[:-lag]) >= glide_octaves * bins_per_octave
        runs = np.flatnonzero(np.diff(np.concatenate([[0], steep.astype(int), [0]])))
        for a, b in zip(runs[0::2], runs[1::2], strict=True):
            mid = (a + b - 1) // 2 + lag // 2  # centre of the steep stretch
            cut = float(times[min(mid, times.size - 1)])
            if not any(abs(cut - c) < 2.0 for c in cuts):  # a jump nearby already cuts there
                cuts.append(cut)
        cuts = sorted(cuts)
    edges = [-np.inf, *cuts, np.inf]

    def long_enough(a: float, b: float) -> bool:
        inside = beat_times[(beat_times >= a) & (beat_times < b)]
        return inside.size >= min_beats or (inside.size >= 2 and inside[-1] - inside[0] >= min_seconds)

    merged = [edges[0]]
    for k in range(1, len(edges) - 1):
        if long_enough(merged[-1], edges[k]):
            merged.append(edges[k])
    if len(merged) > 1 and not long_enough(merged[-1], np.inf):
        merged.pop()  # the last section is too short: join it to the one before
    merged.append(np.inf)
    return list(itertools.pairwise(merged))


def octave_choice(
    onset: np.ndarray,
    frames: np.ndarray,
    fast: np.ndarray | None,
    can_halve: bool,
    band_flux: np.ndarray | None,
    *,
    prefer: str | None = None,
    can_third: bool = False,
    compound: float | None = None,
    fast_path: bool = False,
    piece_level: str | None = None,
    standout_threshold: float = STANDOUT_THRESHOLD,
) -> tuple[str, int, dict[str, float]]:
    """The octave check of docs/beats.md on one stretch of beats: ``("path" | "doubled" | "halved", parity,
    evidence)``.

    Subdivisions (``fast``: beats tracked at twice the path) as strong as the beats make the faster level the
    beat; every other beat weak makes the slower level the beat (keeping ``parity``), unless the weak beats
    are clear events that sound like the strong ones (an accented metronome) or the beats divide in three
    (:data:`COMPOUND_MIN`) or in two (:data:`DIVIDED_MIN`; :func:`compound_strength`, or ``compound`` if given:
    the whole piece's, measured per section). With ``prefer`` (the whole
    piece's choice, for one section of it) the thresholds have a hysteresis of :data:`SECTION_MARGIN`:
    a section leaves the preferred level only on clear evidence. ``fast_path`` (the path at least
    :data:`THIRD_MIN_BPM`) halves bare beats, neither divided nor compound, below :data:`BARE_HALVE_THRESHOLD`
    instead of :data:`HALVE_THRESHOLD` (``halve_below`` in the evidence). ``evidence`` holds the measured ratios
    (``double_ratio``: weaker/stronger parity at twice the tempo; ``parity_ratio``, ``standout``, ``timbre``
    at the path's tempo; absent when not measured). ``piece_level`` (the whole piece's level, default
    ``prefer``) decides whether divided beats are kept: a section of a piece that was halved stays halved even
    when its beats divide in two, but a section only favoured towards halving (:func:`nearest_level`) is not.
    ``standout_threshold`` (default :data:`STANDOUT_THRESHOLD`; ``inf``: never) is where weak beats that sound
    like the strong ones count as a metronome's (the live tracker has no per-band flux to compare the sounds).
    """
    h = SECTION_MARGIN if prefer is not None else 0.0
    evidence: dict[str, float] = {}
    if fast is not None:
        ratio, _, _ = parity_ratio(onset, fast)
        evidence["double_ratio"] = ratio
        if ratio >= DOUBLE_THRESHOLD - (h if prefer == "doubled" else 0.0):
            return "doubled", 0, evidence
    if can_halve:
        ratio, strong, standout = parity_ratio(onset, frames)
        timbre = parity_timbre(band_flux, onset, frames)
        evidence.update(parity_ratio=ratio, standout=standout, timbre=timbre)
        metronome = standout >= standout_threshold and timbre >= TIMBRE_THRESHOLD
        # beats that divide in three are dotted quarters (6/8, beaten in 2): their weak every-other beat is
        # the bar's second beat, not a subdivision, and halving would beat whole bars; beats that divide in two
        # have their own subdivision, so they are the beat. Neither is moved to the slower level (a section of
        # a piece that was halved stays halved: the rule keeps a level, it does not move one)
        evidence["compound"] = c = compound_strength(onset, frames) if compound is None else compound
        kept = c >= COMPOUND_MIN or (c <= -DIVIDED_MIN and (piece_level or prefer) != "halved")
        threshold = HALVE_THRESHOLD
        if fast_path and -DIVIDED_MIN < c < COMPOUND_MIN:
            # fast bare beats: nothing inside them, so most likely the subdivisions of a slower beat
            threshold = evidence["halve_below"] = BARE_HALVE_THRESHOLD
        if ratio < threshold + (h if prefer == "halved" else -h) and not metronome and not kept:
            return "halved", strong, evidence
    if can_third:
        ratio3, strong3 = triple_ratio(onset, frames)
        evidence["triple_ratio"] = ratio3
        if ratio3 < THIRD_THRESHOLD + (h if prefer == "thirded" else -h):
            return "thirded", strong3, evidence
    return "path", 0, evidence


_FACTOR = {"doubled": 2.0, "halved": 0.5, "thirded": 1 / 3, "path": 1.0}


def unify_octaves(
    bpm_path: np.ndarray,
    times: np.ndarray,
    sections: list[tuple[float, float]],
    choices: list[str],
    factor: np.ndarray,
    *,
    prior: TempoPrior | None = None,
    evidence: list[dict[str, float]] | None = None,
) -> list[str]:
    """Put adjacent sections that are an octave apart on one metrical level.

    A tempo path that moves by an octave (a glide from 166 to 83 BPM in a steady piece) has changed metrical
    level, not tempo: music doubles its tempo at a section boundary too rarely to believe it from the tempo
    path alone (the Viterbi path already prices a sudden octave jump at 40 nats). Where the tempi of two
    adjacent sections, at their chosen levels, are within :data:`OCTAVE_TOLERANCE` of 2:1, the section whose
    tempo is less likely under the conducting-range ``prior`` (or, without one, the shorter) is moved to the
    other's level.

    Parameters
    ----------
    bpm_path : array, shape (n_windows,)
        Tempo path (BPM) at the path's level.
    times : array, shape (n_windows,)
        Window times (s).
    sections : list of (start_s, end_s)
    choices : list of str
        Each section's level relative to the path (``path``, ``doubled``, ``halved``, ``thirded``).
    factor : array, shape (n_windows,)
        Each window's tempo factor; updated in place for moved sections.
    prior : TempoPrior, optional
    evidence : list of dict, optional
        Per-piece then per-section evidence; a moved section's gets ``octave_unified`` (its new factor).

    Returns
    -------
    list of str
        The choices after unification.

    Examples
    --------
    >>> times = np.arange(0.0, 30.0, 0.5)
    >>> bpm = np.where(times < 15, 166.0, 83.0)
    >>> factor = np.ones(times.size)
    >>> unify_octaves(bpm, times, [(-np.inf, 15.0), (15.0, np.inf)], ["path", "path"], factor,
    ...               prior=TempoPrior())
    ['halved', 'path']
    """
    choices = list(choices)
    wins = [(times >= a) & (times < b) for a, b in sections]
    for k in range(len(sections) - 1):
        w0, w1 = wins[k], wins[k + 1]
        if not (w0.any() and w1.any()):
            continue
        t0 = float(np.median(bpm_path[w0])) * _FACTOR[choices[k]]
        t1 = float(np.median(bpm_path[w1])) * _FACTOR[choices[k + 1]]
        ratio = t0 / t1
        for octave in (2.0, 0.5):
            if abs(ratio / octave - 1.0) > OCTAVE_TOLERANCE:
                continue
            if prior is not None:
                move_first = float(prior.log_pdf(np.array(t0))) < float(prior.log_pdf(np.array(t1)))
            else:
                move_first = w0.sum() < w1.sum()
            j, scale = (k, 1.0 / octave) if move_first else (k + 1, octave)
            new = _FACTOR[choices[j]] * scale
            name = {v: c for c, v in _FACTOR.items()}.get(new)
            if name is None:  # e.g. a third halved: not a level this module beats
                continue
            choices[j] = name
            factor[wins[j]] = new
            if evidence is not None and len(evidence) > j + 1:
                evidence[j + 1]["octave_unified"] = new
    return choices


def _slower_fits(bpm: float, factor: float, min_bpm: float) -> bool:
    """Whether ``bpm`` slowed by ``factor`` (2: halved, 3: thirded) is still in the tracked range (2 % slack)."""
    return bool(bpm / factor >= min_bpm * 0.98)


def nearest_level(bpm: float, previous: float | None, levels: list[str], *, prefer: str) -> str:
    """The level a section's hysteresis favours: ``prefer`` (the whole piece's level), unless moving the section
    to another of ``levels`` brings its tempo nearer the previous section's by at least :data:`NEARER_OCTAVES`.

    A sudden tempo change makes the path take whichever level of the new tempo is most salient; one that lands
    more than 3:2 away from the tempo before it has more likely changed metrical level than tempo, so the
    section then leaves the piece's level on the evidence that would keep it there (docs/beats.md, step 4).

    Parameters
    ----------
    bpm : float
        The section's median tempo along the path (BPM).
    previous : float or None
        The previous section's tempo at its chosen level (BPM); ``None`` for the first section.
    levels : list of str
        The levels this section may take (``path``, ``halved``, ``doubled``).
    prefer : str
        The whole piece's level.

    Returns
    -------
    str

    Examples
    --------
    >>> nearest_level(142.0, 88.0, ["path", "halved"], prefer="path")  # ×1.61: halved is ×0.81
    'halved'
    >>> nearest_level(123.0, 88.0, ["path", "halved"], prefer="path")  # ×1.4 is a tempo change
    'path'
    """
    if previous is None or prefer not in _FACTOR:
        return prefer
    candidates = list(dict.fromkeys([prefer, *levels]))  # prefer first: it wins ties
    change = [abs(float(np.log2(bpm * _FACTOR[lev] / previous))) for lev in candidates]
    best = int(np.argmin(change))
    return candidates[best] if change[0] - change[best] >= NEARER_OCTAVES else prefer


def _frame_range(t0: float, t1: float, fps: float, n: int) -> tuple[int, int]:
    """Frames ``[f0, f1)`` of the section ``[t0, t1)`` (s; infinite ends are the piece's)."""
    f0 = max(0, int(np.floor(t0 * fps))) if np.isfinite(t0) else 0
    f1 = min(n, int(np.ceil(t1 * fps))) if np.isfinite(t1) else n
    return f0, f1


def sectionwise_compound(onset: np.ndarray, frames: np.ndarray, bounds: list[tuple[int, int]]) -> float:
    """The piece's :func:`compound_strength` for the rule that keeps divided beats: the largest of its sections'.

    The piece's beats divide in two only if they do in every section: a sudden tempo change can leave one section
    tracked at the subdivision level (nothing inside its beats) and another at the beat (eighths inside), and the
    divided section alone must not keep the whole piece from halving.

    Parameters
    ----------
    onset : array, shape (n_frames,)
    frames : array of int, shape (n_beats,)
        Beat frames of the whole piece.
    bounds : list of (f0, f1)
        Each section's frames ``[f0, f1)``.

    Examples
    --------
    >>> onset = np.zeros(600)
    >>> onset[::12] = 1.0
    >>> onset[306::12] = 0.5        # the second half's beats divide in two, the first half's are bare
    >>> frames = np.arange(0, 590, 12)
    >>> round(compound_strength(onset[:300], frames[:25]), 2), round(compound_strength(onset[300:], frames[25:] - 300), 2)
    (0.0, -0.17)
    >>> sectionwise_compound(onset, frames, [(0, 300), (300, 600)])
    0.0
    """
    return max(
        compound_strength(onset[f0:f1], frames[(frames >= f0) & (frames < f1)] - f0) for f0, f1 in bounds
    )


def halvable_bounds(
    sections: list[tuple[float, float]],
    bounds: list[tuple[int, int]],
    bpm_path: np.ndarray,
    times: np.ndarray,
    min_bpm: float,
) -> list[tuple[int, int]]:
    """The frame bounds of the sections whose median tempo, halved, is still at least ``min_bpm`` (2 % slack).

    The piece's beats count as divided (:func:`sectionwise_compound`) only if every section that could be halved
    is divided: a section too slow to be halved has no say in whether the others are.

    Examples
    --------
    >>> times = np.arange(0.0, 24.0, 0.5)
    >>> bpm = np.where(times < 12, 90.0, 63.0)  # 63 BPM halved is below 40
    >>> halvable_bounds([(-np.inf, 12.0), (12.0, np.inf)], [(0, 516), (516, 1033)], bpm, times, 40.0)
    [(0, 516)]
    """
    return [
        b
        for (t0, t1), b in zip(sections, bounds, strict=True)
        if ((times >= t0) & (times < t1)).any()
        and _slower_fits(float(np.median(bpm_path[(times >= t0) & (times < t1)])), 2, min_bpm)
    ]


@dataclass(frozen=True, eq=False)
class OctaveDecision:
    """The beat level chosen for a piece, with what it was decided on.

    Parameters
    ----------
    frames : array of int, shape (n_beats,)
        Beat frames at the chosen level.
    bpm_path : array, shape (n_windows,)
        Tempo path (BPM) at the chosen level.
    label : str
        ``path``, ``doubled``, ``halved``, ``thirded``, or one per section joined by ``+`` (``path+halved``) when they differ.
    sections : list of (start_s, end_s)
        Sections decided on their own (:func:`tempo_sections`); one section ``(-inf, inf)`` when the path does
        not jump.
    choices : list of str
        The choice of each section.
    evidence : list of dict
        The whole piece's measurements first, then each section's (see :func:`octave_choice`).
    double_frames : array of int, optional
        Beats tracked at twice ``bpm_path``, when the decision tracked them anyway (else ``None``).
    """

    frames: np.ndarray
    bpm_path: np.ndarray
    label: str
    sections: list[tuple[float, float]]
    choices: list[str]
    evidence: list[dict[str, float]] = field(default_factory=list)
    double_frames: np.ndarray | None = None


def decide_octave(
    onset: np.ndarray,
    sal: TempoSalience,
    path: np.ndarray,
    *,
    band_flux: np.ndarray | None,
    fps: float,
    min_bpm: float,
    max_bpm: float,
    tightness: float,
    prior: TempoPrior | None = None,
) -> OctaveDecision:
    """Track beats along the tempo path and choose their octave, section by section where the path jumps.

    Parameters
    ----------
    onset : array, shape (n_frames,)
        Normalised onset envelope.
    sal : TempoSalience
        Tempo salience of ``onset``.
    path : array of int, shape (n_windows,)
        Viterbi tempo path (indices into ``sal.bpm``).
    band_flux : array, shape (n_mels, n_frames), optional
        Per-band flux for the timbre test (``None``: the weak beats are never taken for a metronome's).
    fps : float
        Frames per second.
    min_bpm, max_bpm : float
        Beat tempo range (BPM): a level outside it is not considered.
    tightness : float
        Tempo-consistency weight of the dynamic programme.
    prior : TempoPrior, optional
        The conducting-range prior: where two adjacent sections are an octave apart (:func:`unify_octaves`),
        it chooses their common level (``None``: the longer section's level).

    Returns
    -------
    OctaveDecision
    """
    n = onset.size
    bpm_path = refine_path(sal, path)
    frames = dp_beats(onset, period_frames(bpm_path, sal.times, n, fps), tightness=tightness)
    sections = tempo_sections(path, sal.times, frames / fps, bins_per_octave=bins_per_octave(sal))
    may_double = bool(np.all(2 * bpm_path <= max_bpm * 1.02))
    fast = None
    if may_double or len(sections) > 1:
        fast_bpm = np.minimum(2 * bpm_path, max_bpm)
        fast = dp_beats(onset, period_frames(fast_bpm, sal.times, n, fps), tightness=tightness)
    bounds = [_frame_range(t0, t1, fps, n) for t0, t1 in sections]
    piece_compound = None
    if len(sections) > 1:
        halvable = halvable_bounds(sections, bounds, bpm_path, sal.times, min_bpm)
        piece_compound = sectionwise_compound(onset, frames, halvable or bounds)
    piece_bpm = float(np.median(bpm_path))
    choice, strong, evidence = octave_choice(
        onset, frames, fast if may_double else None, _slower_fits(piece_bpm, 2, min_bpm), band_flux,
        can_third=piece_bpm >= THIRD_MIN_BPM and _slower_fits(piece_bpm, 3, min_bpm),
        compound=piece_compound, fast_path=piece_bpm >= THIRD_MIN_BPM,
    )  # fmt: skip
    choices, evidences = [choice], [evidence]
    if len(sections) > 1:
        # a subito tempo change can leave one section at the wrong octave (the path takes the nearer octave
        # of the new tempo): each section between the path's jumps checks its own beats, and keeps the whole
        # piece's level unless its evidence is clear (hysteresis)
        factor = np.ones(sal.times.size)
        choices = []
        previous = None  # the previous section's tempo (BPM) at its chosen level
        for (t0, t1), (f0, f1) in zip(sections, bounds, strict=True):
            win = (sal.times >= t0) & (sal.times < t1)
            sec = frames[(frames >= f0) & (frames < f1)] - f0
            sec_fast = None
            if fast is not None and np.all(2 * bpm_path[win] <= max_bpm * 1.02):
                sec_fast = fast[(fast >= f0) & (fast < f1)] - f0
            sec_band = band_flux[:, f0:f1] if band_flux is not None else None
            can_halve = _slower_fits(float(np.median(bpm_path[win])), 2, min_bpm)
            sec_bpm = float(np.median(bpm_path[win])) if win.any() else piece_bpm
            levels = [
                "path",
                *(["halved"] if can_halve else []),
                *(["doubled"] if sec_fast is not None else []),
            ]
            favoured = nearest_level(sec_bpm, previous, levels, prefer=choice)
            sec_choice, _, sec_evidence = octave_choice(
                onset[f0:f1],
                sec,
                sec_fast,
                can_halve,
                sec_band,
                prefer=favoured,
                fast_path=sec_bpm >= THIRD_MIN_BPM,
                piece_level=choice,
            )
            if favoured != choice:
                sec_evidence["nearer_factor"] = _FACTOR[favoured]
            previous = sec_bpm * _FACTOR[sec_choice]
            factor[win] = _FACTOR[sec_choice]
            choices.append(sec_choice)
            evidences.append(sec_evidence)
        choices = unify_octaves(
            bpm_path, sal.times, sections, choices, factor, prior=prior, evidence=evidences
        )
        logger.debug("octave by section %s: %s", [(round(a, 1), round(b, 1)) for a, b in sections], choices)
    label = "path"
    double = (
        fast if np.all(2 * bpm_path <= max_bpm * 1.0001) else None
    )  # (the fast track is capped at max_bpm)
    if len(set(choices)) > 1:
        bpm_path = refine_path(sal, path, scale=factor)  # scaled before smoothing: a clean step at the cut
        frames = dp_beats(onset, period_frames(bpm_path, sal.times, n, fps), tightness=tightness)
        label, double = "+".join(choices), None
    elif choices[0] == "doubled":
        frames, bpm_path, label, double = fast, 2 * bpm_path, "doubled", None
    elif choices[0] == "halved":
        double = frames
        frames, bpm_path, label = frames[strong::2], bpm_path / 2, "halved"
    elif choices[0] == "thirded":
        frames, bpm_path, label, double = frames[strong::3], bpm_path / 3, "thirded", None
    return OctaveDecision(
        frames=frames, bpm_path=bpm_path, label=label, sections=sections, choices=choices, evidence=evidences,
        double_frames=double,
    )  # fmt: skip
