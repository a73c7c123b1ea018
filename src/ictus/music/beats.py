"""Beat tracking for conducting: a tempo-varying dynamic programme over the onset envelope at the beat level
a conductor beats, with octave resolution and sub-frame refinement of each beat to its onset.

Pipeline (see docs/beats.md): mel-flux onset envelope (:mod:`ictus.music.features`) → tempo salience and
Viterbi tempo path with a log-normal prior (:mod:`ictus.music.tempo`) → dynamic programme with a per-frame
beat period (:mod:`ictus.music.dp`) → octave check on the path's subdivisions, per section where the path
jumps (:mod:`ictus.music.octave`) → snapping each beat to the sharpest energy onset within ±40 ms
(:mod:`ictus.music.onsets`) → bar phase (:mod:`ictus.music.downbeat`)."""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

import numpy as np

from ictus.errors import DataError, ParameterError, QualityWarning
from ictus.meter import TimeSignature, parse_meter
from ictus.music.barlines import BarLines, MeterSection, estimate_bars
from ictus.music.downbeat import assign_bars
from ictus.music.dp import strength_at
from ictus.music.features import FPS, spectral_features
from ictus.music.octave import decide_octave
from ictus.music.onsets import refine_to_onsets
from ictus.music.tempo import TempoPrior, hemiola_path, tempo_salience, viterbi_tempo
from ictus.music.types import Beats

logger = logging.getLogger(__name__)

Progress = Callable[[str, int, int], None] | None

#: Delay of librosa's onset envelope peaks behind the onsets, measured on clicks and synthesised music (s).
ONSET_LATENCY_S = 0.040
#: Below this confidence :func:`track_beats` warns (:class:`~ictus.errors.QualityWarning`); white noise: 0.1–0.2; GTZAN country: 0.55.
LOW_CONFIDENCE = 0.3
#: Length of the tempo window (s): a clip shorter than this gets its confidence scaled by its length over it.
TEMPO_WINDOW_S = 8.0


#: Where the onsets halfway between the beats are weaker than this fraction of the beats' own (no strong
#: off-beats to be caught by), the beats are placed again with :data:`LOOSE_TIGHTNESS`, free to follow rubato
#: (tune part of the development set: mean F .886 → .917, CMLt .794 → .809; 0.7 and 0.8 gave .903 and .913).
LOOSE_BELOW = 0.75
LOOSE_TIGHTNESS = 100.0


#: Beats at twice the path's tempo whose accents fit the bar templates better by this much per beat (nats) …
#: (0.15 was tried: on the tune part it fixed two versions of a 4/4 glide to 166 BPM, gain 0.21 and 0.28, but on
#: the check part it doubled three versions at the right level and fixed none, so it stays 0.5; docs/beats.md.)
BAR_FIT_DOUBLE = 0.5
#: … and whose off-beats are real onsets (alternate-beat ratio at least this, or the path's beats divide in two:
#: :data:`ictus.music.octave.DIVIDED_MIN`), are the beat: the path was following the bars.
BAR_FIT_MIN_RATIO = 0.3
#: … unless the faster level would be above this tempo (BPM), where conductors beat in two (the tested choice for
#: a 200 BPM metronome with a 12 dB accent every other click, whose accents fit a 2-beat bar by 0.55).
BAR_FIT_MAX_BPM = 180.0


def bar_fit_gain(frames: np.ndarray, double: np.ndarray, onset: np.ndarray, features) -> dict[str, float]:
    """How much better beats at twice the tempo fit a bar of 2, 3 or 4 beats than the beats themselves.

    Returns ``{"bar_fit_gain": per-beat log-likelihood gain (nats) of the best meter template at the faster
    level over the slower, "double_ratio": alternate-beat ratio at the faster level, "compound": the slower
    beats' :func:`~ictus.music.octave.compound_strength`}`` (gain ``-inf`` with too few beats). Bars are made of
    beats: a level whose accents fall into a bar pattern much better is the beat.
    """
    from ictus.music.barlines import template_fit
    from ictus.music.octave import compound_strength, parity_ratio

    t1 = np.maximum(frames / features.fps - ONSET_LATENCY_S, 0.0)
    t2 = np.maximum(double / features.fps - ONSET_LATENCY_S, 0.0)
    gain = template_fit(t2, features) - template_fit(t1, features)
    return {
        "bar_fit_gain": float(gain),
        "double_ratio": float(parity_ratio(onset, double)[0]),
        "compound": compound_strength(onset, frames),
    }


def doubles_by_bars(fit: dict[str, float], median_bpm: float) -> bool:
    """Whether the beats at twice the tempo are the beat, by the bars (:func:`bar_fit_gain`'s ``fit``).

    They must fit the bar templates better by :data:`BAR_FIT_DOUBLE` nats per beat, their off-beats must be real
    onsets — an alternate-beat ratio of at least :data:`BAR_FIT_MIN_RATIO`, or, where the off-beats are too sparse
    for a median (notes on some of them, rests on the others), the slower beats dividing in two
    (:data:`ictus.music.octave.DIVIDED_MIN`) — and the faster tempo at most :data:`BAR_FIT_MAX_BPM`.

    Examples
    --------
    >>> doubles_by_bars({"bar_fit_gain": 0.7, "double_ratio": 0.0, "compound": -0.08}, 60.0)
    True
    >>> doubles_by_bars({"bar_fit_gain": 0.7, "double_ratio": 0.0, "compound": 0.0}, 60.0)  # silent off-beats
    False
    """
    from ictus.music.octave import DIVIDED_MIN

    offbeats = fit["double_ratio"] >= BAR_FIT_MIN_RATIO or fit.get("compound", 0.0) <= -DIVIDED_MIN
    return bool(fit["bar_fit_gain"] >= BAR_FIT_DOUBLE and offbeats and 2 * median_bpm <= BAR_FIT_MAX_BPM)


def _place_beats(
    onset: np.ndarray,
    frames: np.ndarray,
    bpm_path: np.ndarray,
    path_times: np.ndarray,
    fps: float,
    tightness: float,
    *,
    double_frames: np.ndarray | None = None,
) -> tuple[np.ndarray, float, float]:
    """The beats at the chosen level, placed with a looser tempo constraint when nothing lies between them.

    Returns ``(frames, ratio, tightness used)``: ``ratio`` is the alternate-beat ratio of beats tracked at twice
    the chosen tempo (``double_frames`` if the octave decision tracked them, else tracked here;
    :func:`ictus.music.octave.parity_ratio`: the off-beats' onsets over the beats').
    """
    from ictus.music.dp import dp_beats, period_frames
    from ictus.music.octave import parity_ratio

    if tightness <= LOOSE_TIGHTNESS:
        return frames, float("nan"), tightness
    n = onset.size
    fast = double_frames
    if fast is None:
        fast = dp_beats(onset, period_frames(2 * bpm_path, path_times, n, fps), tightness=tightness)
    ratio = parity_ratio(onset, fast)[0]
    if not ratio < LOOSE_BELOW:  # NaN (too few beats) keeps the beats as they are
        return frames, ratio, tightness
    return (
        dp_beats(onset, period_frames(bpm_path, path_times, n, fps), tightness=LOOSE_TIGHTNESS),
        ratio,
        LOOSE_TIGHTNESS,
    )


def trim_weak_ends(onset: np.ndarray, frames: np.ndarray, *, fraction: float = 0.25) -> np.ndarray:
    """Drop leading and trailing beats whose onset strength is below ``fraction`` × the median beat's.

    The dynamic programme keeps beating through silence (what a conductor does inside a piece), but not
    before the music starts or after it ends. Returns the kept frames, shape (n_kept,).
    """
    if frames.size < 3:
        return frames
    strength = strength_at(onset, frames)
    strong = np.flatnonzero(strength >= fraction * float(np.median(strength)))
    if strong.size < 2:
        return frames
    return frames[strong[0] : strong[-1] + 1]


def beat_confidence(onset: np.ndarray, frames: np.ndarray, clarity: float) -> float:
    """Confidence in [0, 1] of a beat sequence: geometric mean of pulse clarity and onset contrast.

    ``clarity`` is the mean normalised autocorrelation of the onset envelope at the tracked period (0.17 for
    white noise, 0.3 for GTZAN country, 0.4–0.5 for clicks and synthesised music), mapped by
    ``(clarity - 0.1) / 0.4``; the contrast is the mean onset strength at the beats over the mean overall
    (1.3 for noise, 2.8 for GTZAN country, > 6 for clicks), mapped by ``(contrast - 1.2) / 2.5``; both are
    clipped to [0, 1].

    Parameters
    ----------
    onset : array, shape (n_frames,)
        Onset envelope.
    frames : array of int, shape (n_beats,)
        Beat frames.
    clarity : float
        Mean autocorrelation at the beat period.

    Returns
    -------
    float
    """
    mean = float(onset.mean())
    contrast = float(strength_at(onset, frames).mean()) / mean if mean > 0 else 0.0
    c_clarity = float(np.clip((clarity - 0.1) / 0.4, 0.0, 1.0))
    c_contrast = float(np.clip((contrast - 1.2) / 2.5, 0.0, 1.0))
    return float(np.sqrt(c_clarity * c_contrast))


def track_beats(
    *,
    y: np.ndarray | None = None,
    sr: int | None = None,
    onset_envelope: np.ndarray | None = None,
    meter: int | str | TimeSignature | None = None,
    first_downbeat: float | None = None,
    min_bpm: float = 40.0,
    max_bpm: float = 200.0,
    prior: TempoPrior | None = TempoPrior(),  # noqa: B008 - frozen, immutable default
    tightness: float = 400.0,
    refine: bool = True,
    random_state: Any = None,
    progress: Progress = None,
) -> Beats:
    """Track the beats a conductor would beat, following tempo changes.

    Parameters
    ----------
    y : array, shape (n_samples,), optional
        Mono audio (required unless ``onset_envelope`` is given; needed for onset refinement and downbeats).
    sr : int, optional
        Sampling rate of ``y`` in Hz.
    onset_envelope : array, shape (n_frames,), optional
        Precomputed onset strength at 22050/512 frames/s (see :func:`onset_envelope`).
    meter : str, int, TimeSignature or None
        The time signature (``"3/4"``, ``"6/8"``, an int N = N/4) if known; ``None`` (default) estimates it
        from the audio, section by section (:func:`ictus.music.barlines.estimate_bars`).
    first_downbeat : float, optional
        Time (s) of a downbeat; the beat nearest to it and every ``meter``-th beat from it become beat 1.
        Otherwise the bar phase is estimated (:func:`ictus.music.downbeat.estimate_downbeat_phase`).
    min_bpm, max_bpm : float
        Range of the beat tempo in BPM (conducting: 40–200).
    prior : TempoPrior or None
        Log-normal tempo prior (default centred at 90 BPM, σ 0.6 octave); ``None`` for a flat prior.
    tightness : float
        How strongly beats keep to the local tempo (Ellis's α; default 400, measured best on GTZAN country
        among 50–1600 while still following the 90↔140 BPM glide). Where the onsets halfway between the beats
        are weak (ratio below :data:`LOOSE_BELOW`), the beats are placed again with :data:`LOOSE_TIGHTNESS`
        (chosen on the development set's tune part: legato rubato follows better, nothing to lock onto).
    refine : bool
        Snap beats to the sharpest energy onset within ±40 ms (makes clicks and metronomes exact).
    random_state : ignored
        The tracker is deterministic; accepted for a uniform interface.
    progress : callable, optional
        ``progress(description, completed, total)``.

    Returns
    -------
    Beats
        ``source='tracked'``; ``tempo_times``/``tempo_bpm`` is the local tempo path; ``confidence`` in [0, 1]
        is from :func:`beat_confidence`; ``metadata``
        holds ``octave`` (the level decision: ``path``, ``doubled``, ``halved``, or one per tempo section
        joined by ``+`` such as ``path+halved`` when sections differ, see :func:`tempo_sections`),
        ``bar_phase``, ``snapped_fraction``, ``subdivision_ratio``, ``tightness`` (the one used) and
        ``tempo_moves`` (``[start_s, end_s, factor]`` of each stretch of the tempo path moved by 3:2 or 2:3:
        :func:`ictus.music.tempo.hemiola_path`).

    Raises
    ------
    ParameterError
        For a bad tempo range, meter, or neither ``y`` nor ``onset_envelope``.
    DataError
        If the audio is silent or too short (under 1 s), or no beat can be found.

    Warns
    -----
    QualityWarning
        If the confidence is below 0.3 (no clear pulse: noise, speech, free rubato).

    Examples
    --------
    >>> from ictus.music.synth import synthesise_glide
    >>> glide = synthesise_glide(duration=20.0)
    >>> beats = track_beats(y=glide.y, sr=glide.sr)
    >>> bool(abs(beats.n_beats - glide.beats.n_beats) <= 1)
    True
    """
    from ictus._validate import positive_float

    given = parse_meter(meter) if meter is not None else None
    min_bpm = positive_float(min_bpm, "min_bpm")
    max_bpm = positive_float(max_bpm, "max_bpm")
    if max_bpm < 1.5 * min_bpm:
        raise ParameterError(f"max_bpm ({max_bpm:g}) must be at least 1.5 × min_bpm ({min_bpm:g})")
    if y is None and onset_envelope is None:
        raise ParameterError("track_beats needs audio (y and sr) or an onset_envelope")
    if first_downbeat is not None:
        try:
            ok = bool(np.isfinite(float(first_downbeat)) and float(first_downbeat) >= 0)
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ParameterError(f"first_downbeat must be a time >= 0 s, got {first_downbeat!r}")
    if y is not None:
        from ictus.music.audio import check_signal

        if sr is None:
            raise ParameterError("sr (Hz) is required with y")
        y, sr = check_signal(y, sr)
    fps = FPS
    if progress:
        progress("tracking beats", 0, 4)
    features = None
    if onset_envelope is None:
        features = spectral_features(y, sr)
        onset = features.onset
    else:
        from ictus._validate import as_float_array

        onset = as_float_array(onset_envelope, "onset_envelope", ndim=1)
    if onset.size < 2 * fps * 60.0 / max_bpm:
        raise DataError(f"audio of {onset.size / fps:.2f} s is too short to track beats; use at least 1 s")
    std = float(onset.std())
    if std <= 0:
        raise DataError("the onset envelope is flat (no note onsets); beats cannot be tracked")
    onset_n = onset / std
    if progress:
        progress("tracking beats", 1, 4)

    sal = tempo_salience(onset_n, fps=fps, min_bpm=min_bpm, max_bpm=max_bpm)
    path = viterbi_tempo(sal, prior=prior)
    # a path stuck at 2:3 or 3:2 of a clearly stronger tempo (after a sudden change) is moved onto it
    path, hemiola = hemiola_path(sal, path)
    if progress:
        progress("tracking beats", 2, 4)
    decision = decide_octave(
        onset_n, sal, path, band_flux=features.band_flux if features is not None else None, fps=fps,
        min_bpm=min_bpm, max_bpm=max_bpm, tightness=tightness, prior=prior,
    )  # fmt: skip
    frames, bpm_path, octave = decision.frames, decision.bpm_path, decision.label
    double = decision.double_frames
    if features is not None and octave == "path" and double is not None:
        fit = bar_fit_gain(frames, double, onset_n, features)
        decision.evidence[0].update(fit)
        if doubles_by_bars(fit, float(np.median(bpm_path))):
            frames, bpm_path, octave, double = double, 2 * bpm_path, "doubled (bars)", None
    frames, subdivision_ratio, used_tightness = _place_beats(
        onset_n, frames, bpm_path, sal.times, fps, tightness, double_frames=double
    )
    if progress:
        progress("tracking beats", 3, 4)
    frames = trim_weak_ends(onset_n, frames)
    if frames.size < 2:
        raise DataError("fewer than two beats found; the audio may have no steady pulse")
    times = np.maximum(frames / fps - ONSET_LATENCY_S, 0.0)
    snapped_fraction = 0.0
    if refine and y is not None:
        times, snapped = refine_to_onsets(times, y, sr)
        snapped_fraction = float(snapped.mean()) if snapped.size else 0.0

    confidence = beat_confidence(onset_n, frames, float(np.mean(sal.acf[np.arange(path.size), path])))
    # a clip shorter than the tempo window holds too few beats to tell the tempo octave: say so
    coverage = min(1.0, onset.size / fps / TEMPO_WINDOW_S)
    confidence *= coverage
    if confidence < LOW_CONFIDENCE:
        import warnings

        why = (
            f"the clip ({onset.size / fps:.1f} s) is shorter than the {TEMPO_WINDOW_S:g}-s tempo window, so the tempo "
            "octave is a guess"
            if coverage < 1.0
            else "the audio has no clear pulse"
        )
        warnings.warn(
            f"beat tracking confidence is {confidence:.2f} (below {LOW_CONFIDENCE}): {why}; check the beats or "
            "pass a beat file",
            QualityWarning,
            stacklevel=2,
        )

    if y is not None and features is None:
        features = spectral_features(y, sr)
    if features is not None and times.size >= 2:
        bars = estimate_bars(times, features=features, meter=given)
    else:
        ts = given or TimeSignature(4, 4)
        bars = BarLines(
            assign_bars(times.size, meter=ts.beats, phase=0), [MeterSection(0, 0.0, ts, 0.0, 0.0)]
        )
    beat_in_bar, sections = bars.beat_in_bar, bars.sections
    phase_source = "estimated" if features is not None and times.size >= 2 else "default"
    if first_downbeat is not None:
        # the beat nearest the given time is a downbeat; its section's bars are counted from it
        i0 = int(np.argmin(np.abs(times - float(first_downbeat))))
        sec = max((s for s in sections if s.start <= i0), key=lambda s: s.start)
        end = next((s.start for s in sections if s.start > sec.start), times.size)
        m = sec.time_signature.beats
        beat_in_bar = beat_in_bar.copy()
        beat_in_bar[sec.start : end] = assign_bars(end - sec.start, meter=m, phase=(i0 - sec.start) % m)
        phase_source = "given"
    main = bars.main
    if progress:
        progress("tracking beats", 4, 4)
    logger.debug(
        "tracked %d beats, median %.1f BPM (%s), confidence %.2f",
        times.size,
        np.median(bpm_path),
        octave,
        confidence,
    )
    return Beats(
        times=times,
        beat_in_bar=beat_in_bar,
        meter=max(sec.time_signature.beats for sec in sections),
        tempo_times=sal.times,
        tempo_bpm=bpm_path,
        confidence=confidence,
        source="tracked",
        metadata={
            "octave": octave,
            "octave_evidence": decision.evidence,
            "octave_sections": [[float(a), float(b)] for a, b in decision.sections],
            "tempo_moves": [list(m) for m in hemiola],
            "time_signature": main.time_signature.label,
            "meter_source": "given" if given is not None else "estimated",
            "meter_confidence": bars.confidence if given is None else 1.0,
            "meter_sections": [(sec.start_s, sec.time_signature.label) for sec in sections],
            "meter_section_confidence": [sec.confidence for sec in sections],
            "bar_phase_source": phase_source,
            "snapped_fraction": snapped_fraction,
            "subdivision_ratio": subdivision_ratio,
            "tightness": used_tightness,
            "median_bpm": float(np.median(bpm_path)),
            "coverage": coverage,
        },
    )
