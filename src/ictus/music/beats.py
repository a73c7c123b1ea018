"""Beat tracking for conducting: a tempo-varying dynamic programme over the onset envelope at the beat level
a conductor beats, with octave resolution and sub-frame refinement of each beat to its onset.

Pipeline (see docs/beats.md): mel-flux onset envelope (librosa) → tempo salience (autocorrelation × Fourier,
:mod:`ictus.music.tempo`) → Viterbi tempo path with a log-normal prior → octave check on the path's
subdivisions → dynamic programme with a per-frame beat period (Ellis 2007, tempo-varying) → snapping each
beat to the sharpest energy onset within ±40 ms → bar phase (:mod:`ictus.music.downbeat`).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ictus.errors import DataError, ParameterError, QualityWarning
from ictus.music.tempo import TempoPrior, refine_path, tempo_salience, viterbi_tempo
from ictus.music.types import Beats

logger = logging.getLogger(__name__)

Progress = Callable[[str, int, int], None] | None

#: Analysis rate: audio is analysed at 22.05 kHz with a 512-sample hop (43 frames/s).
ANALYSIS_SR = 22050
HOP_LENGTH = 512
#: STFT window (46 ms) and mel bands of the onset envelope: half librosa's defaults, 3× faster, as accurate
#: on the measured clips (docs/beats.md).
N_FFT = 1024
N_MELS = 64
#: Delay of librosa's onset envelope peaks behind the onsets, measured on clicks and synthesised music (s).
ONSET_LATENCY_S = 0.040
#: Subdivisions whose onsets are at least this fraction of the beats' own make the faster level the beat.
DOUBLE_THRESHOLD = 0.9
#: Every other beat weaker than this fraction of the others makes the slower level the beat.
HALVE_THRESHOLD = 0.6
#: Weak beats this many times above the 90th percentile of the onsets between beats (accented metronome:
#: about 9; real music: 1–4; clean synthesised music: over 20) …
STANDOUT_THRESHOLD = 5.0
#: … whose per-band onset spectrum matches the strong beats' this closely (cosine; same click: 0.98, hi-hat
#: off-beats against kick/snare beats: 0.87) are beats in their own right, not subdivisions.
TIMBRE_THRESHOLD = 0.95
#: Below this confidence :func:`track_beats` warns (:class:`~ictus.errors.QualityWarning`); white noise: 0.1–0.2; GTZAN country: 0.55.
LOW_CONFIDENCE = 0.3
#: The octave check needs at least this many beats (a short clip keeps the Viterbi path's level).
MIN_PARITY_BEATS = 8


@dataclass(frozen=True, eq=False)
class SpectralFeatures:
    """Frame features shared by beat tracking and downbeat estimation (43 frames/s).

    Parameters
    ----------
    onset : array, shape (n_frames,)
        Mel spectral-flux onset strength (librosa's ``onset_strength`` on one STFT).
    low_onset : array, shape (n_frames,)
        Spectral flux of the band below 200 Hz (kick drum, bass).
    chroma : array, shape (12, n_frames)
        Chroma energy (pitch classes), for harmonic change.
    band_flux : array of float32, shape (n_mels, n_frames)
        Positive log-mel flux per band (``onset`` is its mean over bands).
    fps : float
        Frames per second.
    """

    onset: np.ndarray
    low_onset: np.ndarray
    chroma: np.ndarray
    band_flux: np.ndarray
    fps: float


def spectral_features(y: np.ndarray, sr: int) -> SpectralFeatures:
    """Compute one STFT (1024-sample window, 512-sample hop at 22.05 kHz) and the features derived from it.

    Parameters
    ----------
    y : array, shape (n_samples,)
        Mono audio at ``sr`` (resampled to 22.05 kHz first if different).
    sr : int
        Sampling rate in Hz.

    Returns
    -------
    SpectralFeatures
        Frame ``i`` is at ``i * 512 / 22050`` s.
    """
    import librosa

    if sr != ANALYSIS_SR:
        y = librosa.resample(y=y, orig_sr=sr, target_sr=ANALYSIS_SR, res_type="soxr_mq")
    stft = librosa.stft(y=y, n_fft=N_FFT, hop_length=HOP_LENGTH)
    power = stft.real**2 + stft.imag**2
    mel = librosa.feature.melspectrogram(S=power, sr=ANALYSIS_SR, n_fft=N_FFT, n_mels=N_MELS)
    mel_db = librosa.power_to_db(S=mel)
    # librosa's onset_strength (lag 1, mean over bands), kept per band for the octave check's timbre test;
    # the 3-frame front padding is librosa's own for centred frames (its default n_fft of 2048)
    band_flux = np.maximum(mel_db[:, 1:] - mel_db[:, :-1], 0.0)
    band_flux = np.pad(band_flux, ((0, 0), (3, 0)))[:, : mel_db.shape[1]].astype(np.float32)
    onset = band_flux.mean(axis=0, dtype=np.float64)
    n_low = int(200.0 / (ANALYSIS_SR / N_FFT)) + 1
    low = np.log1p(1e3 * power[1:n_low].sum(axis=0) / max(float(power.max()), 1e-12))
    low_onset = np.maximum(np.diff(low, prepend=low[:1]), 0.0)
    chroma = librosa.feature.chroma_stft(
        S=power, sr=ANALYSIS_SR, n_fft=N_FFT, hop_length=HOP_LENGTH, tuning=0.0
    )
    n = min(onset.size, low_onset.size, chroma.shape[1])
    return SpectralFeatures(
        onset=onset[:n],
        low_onset=low_onset[:n],
        chroma=chroma[:, :n],
        band_flux=band_flux[:, :n],
        fps=ANALYSIS_SR / HOP_LENGTH,
    )


def onset_envelope(y: np.ndarray, sr: int) -> np.ndarray:
    """Mel spectral-flux onset strength at 43 frames/s (see :func:`spectral_features`), shape (n_frames,)."""
    import librosa

    if sr != ANALYSIS_SR:
        y = librosa.resample(y=y, orig_sr=sr, target_sr=ANALYSIS_SR, res_type="soxr_mq")
    return librosa.onset.onset_strength(y=y, sr=ANALYSIS_SR, hop_length=HOP_LENGTH)


def dp_beats(onset: np.ndarray, period: np.ndarray, *, tightness: float = 100.0) -> np.ndarray:
    """Dynamic-programming beat tracker with a beat period that varies per frame.

    Maximises ``Σ onset[b_i] - tightness · Σ log²((b_i - b_{i-1}) / period[b_i])`` over beat frames ``b``
    (Ellis 2007, with ``period`` a curve instead of a constant).

    Parameters
    ----------
    onset : array, shape (n_frames,)
        Onset strength, normalised (unit standard deviation).
    period : array, shape (n_frames,)
        Expected beat period in frames at each frame.
    tightness : float
        Weight of the tempo-consistency penalty.

    Returns
    -------
    array of int, shape (n_beats,)
        Beat frames, increasing.
    """
    n = onset.size
    score = np.zeros(n)
    back = np.full(n, -1, dtype=np.int64)
    cache: dict[int, tuple[int, int, np.ndarray]] = {}
    q_period = np.round(period * 4).astype(np.int64)  # quarter-frame quantisation of the period
    for t in range(n):
        q = int(q_period[t])
        entry = cache.get(q)
        if entry is None:
            p = q / 4.0
            d_min, d_max = max(1, round(p / 2)), max(2, round(2 * p))
            d = np.arange(d_max, d_min - 1, -1)  # lags, so that prev = t - d increases
            entry = (d_min, d_max, -tightness * np.log(d / p) ** 2)
            cache[q] = entry
        d_min, d_max, pen = entry
        lo = t - d_max
        hi = t - d_min + 1
        if hi <= 0:
            score[t] = onset[t]
            continue
        if lo < 0:
            cand = score[0:hi] + pen[-lo:]
            offset = 0
        else:
            cand = score[lo:hi] + pen
            offset = lo
        j = int(np.argmax(cand))
        if cand[j] > 0:
            score[t] = onset[t] + cand[j]
            back[t] = offset + j
        else:
            score[t] = onset[t]
    # end on the best-scoring frame within the last beat period
    tail = max(1, round(period[-1]))
    t = n - tail + int(np.argmax(score[n - tail :]))
    beats = []
    while t >= 0:
        beats.append(t)
        t = int(back[t])
    return np.asarray(beats[::-1], dtype=np.int64)


def _fine_onset(y: np.ndarray, sr: int, hop: int) -> np.ndarray:
    """Log-energy rise per ``hop`` samples of pre-emphasised audio; value ``k`` belongs to time ``k*hop/sr``."""
    x = np.empty_like(y)
    x[0] = y[0]
    x[1:] = y[1:] - 0.97 * y[:-1]
    n_blocks = x.size // hop
    e = (x[: n_blocks * hop].astype(np.float64) ** 2).reshape(n_blocks, hop).sum(axis=1)
    # energy of the window ending at block k (8 blocks), in dB
    c = np.concatenate([[0.0], np.cumsum(e)])
    w = 8
    win = (
        c[np.minimum(np.arange(1, n_blocks + 1), n_blocks)] - c[np.maximum(np.arange(1, n_blocks + 1) - w, 0)]
    )
    level = 10 * np.log10(win + 1e-10 * max(win.max(), 1e-20))
    rise = np.zeros(n_blocks + 1)
    rise[1:-1] = np.maximum(level[1:] - level[:-1], 0.0)
    return rise


def refine_to_onsets(
    times: np.ndarray, y: np.ndarray, sr: int, *, radius_s: float = 0.04, min_rise_db: float = 6.0
) -> tuple[np.ndarray, np.ndarray]:
    """Move each beat to the sharpest energy onset within ``radius_s`` (if one rises by ``min_rise_db``).

    Parameters
    ----------
    times : array, shape (n_beats,)
        Beat times in seconds.
    y : array, shape (n_samples,)
        Mono audio.
    sr : int
        Sampling rate in Hz.
    radius_s : float
        Search radius in seconds.
    min_rise_db : float
        Minimum level rise (dB per ~1.5 ms block, over a 12 ms window) to count as an onset.

    Returns
    -------
    times : array, shape (n_beats,)
        Refined times (s), strictly increasing.
    snapped : array of bool, shape (n_beats,)
        Which beats moved to an onset.
    """
    hop = max(1, round(sr * 0.00145))
    rise = _fine_onset(y, sr, hop)
    r = round(radius_s * sr / hop)
    out = times.copy()
    snapped = np.zeros(times.size, dtype=bool)
    for i, t in enumerate(times):
        k = round(t * sr / hop)
        lo, hi = max(0, k - r), min(rise.size, k + r + 1)
        if hi <= lo:
            continue
        j = lo + int(np.argmax(rise[lo:hi]))
        if rise[j] >= min_rise_db:
            out[i] = (j + 0.5) * hop / sr  # rise[j] is block j (samples j*hop … (j+1)*hop) entering
            snapped[i] = True
    # keep strict order (a snap can never cross a neighbour by more than the radius, but be safe)
    keep = np.concatenate([[True], np.diff(out) > 0.05])
    return out[keep], snapped[keep]


def _period_frames(bpm_path: np.ndarray, path_times: np.ndarray, n_frames: int, fps: float) -> np.ndarray:
    frame_t = np.arange(n_frames) / fps
    bpm = np.exp(np.interp(frame_t, path_times, np.log(bpm_path)))
    return 60.0 * fps / bpm  # [frames/s] * [60 s/min] / [beats/min]


def _strength_at(onset: np.ndarray, frames: np.ndarray) -> np.ndarray:
    lo = np.clip(frames - 1, 0, onset.size - 1)
    hi = np.clip(frames + 1, 0, onset.size - 1)
    return np.maximum(np.maximum(onset[lo], onset[np.clip(frames, 0, onset.size - 1)]), onset[hi])


def _parity_ratio(onset: np.ndarray, frames: np.ndarray) -> tuple[float, int, float]:
    """Alternate-beat statistics of a beat sequence.

    Returns ``(ratio, strong, standout)``: weaker / stronger median onset strength of the two parities (NaN
    if there are too few beats), the stronger parity (0 or 1), and the weaker parity's median strength over
    the 90th percentile of the onset envelope between beats (large when even the weak beats are isolated,
    clear events, as in an accented metronome; about 1–3 for subdivisions in real music).
    """
    s = _strength_at(onset, frames)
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


def trim_weak_ends(onset: np.ndarray, frames: np.ndarray, *, fraction: float = 0.25) -> np.ndarray:
    """Drop leading and trailing beats whose onset strength is below ``fraction`` × the median beat's.

    The dynamic programme keeps beating through silence (what a conductor does inside a piece), but not
    before the music starts or after it ends. Returns the kept frames, shape (n_kept,).
    """
    if frames.size < 3:
        return frames
    strength = _strength_at(onset, frames)
    strong = np.flatnonzero(strength >= fraction * float(np.median(strength)))
    if strong.size < 2:
        return frames
    return frames[strong[0] : strong[-1] + 1]


def _parity_timbre(band_flux: np.ndarray | None, onset: np.ndarray, frames: np.ndarray) -> float:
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
    contrast = float(_strength_at(onset, frames).mean()) / mean if mean > 0 else 0.0
    c_clarity = float(np.clip((clarity - 0.1) / 0.4, 0.0, 1.0))
    c_contrast = float(np.clip((contrast - 1.2) / 2.5, 0.0, 1.0))
    return float(np.sqrt(c_clarity * c_contrast))


def track_beats(
    *,
    y: np.ndarray | None = None,
    sr: int | None = None,
    onset_envelope: np.ndarray | None = None,
    meter: int = 4,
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
    meter : int
        Beats per bar (2, 3 or 4 …), for ``beat_in_bar``.
    first_downbeat : float, optional
        Time (s) of a downbeat; the beat nearest to it and every ``meter``-th beat from it become beat 1.
        Otherwise the bar phase is estimated (:func:`ictus.music.downbeat.estimate_downbeat_phase`).
    min_bpm, max_bpm : float
        Range of the beat tempo in BPM (conducting: 40–200).
    prior : TempoPrior or None
        Log-normal tempo prior (default centred at 90 BPM, σ 0.6 octave); ``None`` for a flat prior.
    tightness : float
        How strongly beats keep to the local tempo (Ellis's α; default 400, measured best on GTZAN country
        among 50–1600 while still following the 90↔140 BPM glide).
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
        holds ``octave`` (the level decision), ``bar_phase`` and ``snapped_fraction``.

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
    from ictus._validate import positive_float, positive_int

    meter = positive_int(meter, "meter")
    min_bpm = positive_float(min_bpm, "min_bpm")
    max_bpm = positive_float(max_bpm, "max_bpm")
    if max_bpm < 1.5 * min_bpm:
        raise ParameterError(f"max_bpm ({max_bpm:g}) must be at least 1.5 × min_bpm ({min_bpm:g})")
    if y is None and onset_envelope is None:
        raise ParameterError("track_beats needs audio (y and sr) or an onset_envelope")
    if first_downbeat is not None and not (np.isfinite(first_downbeat) and first_downbeat >= 0):
        raise ParameterError(f"first_downbeat must be a time >= 0 s, got {first_downbeat!r}")
    if y is not None:
        from ictus.music.audio import check_signal

        if sr is None:
            raise ParameterError("sr (Hz) is required with y")
        y, sr = check_signal(y, sr)
    fps = ANALYSIS_SR / HOP_LENGTH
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
    bpm_path = refine_path(sal, path)
    if progress:
        progress("tracking beats", 2, 4)

    octave = "path"
    frames = dp_beats(onset_n, _period_frames(bpm_path, sal.times, onset.size, fps), tightness=tightness)
    # octave check (docs/beats.md): subdivisions as strong as the beats make the faster level the beat; every
    # other beat weak makes the slower level the beat, unless the weak beats are clear events that sound like
    # the strong ones (an accented metronome)
    if np.all(2 * bpm_path <= max_bpm * 1.02):
        fast = dp_beats(
            onset_n, _period_frames(2 * bpm_path, sal.times, onset.size, fps), tightness=tightness
        )
        ratio, _, _ = _parity_ratio(onset_n, fast)
        logger.debug("at double tempo: parity ratio %.2f", ratio)
        if ratio >= DOUBLE_THRESHOLD:
            frames, bpm_path, octave = fast, 2 * bpm_path, "doubled"
    if octave == "path" and np.all(bpm_path / 2 >= min_bpm * 0.98):
        ratio, strong, standout = _parity_ratio(onset_n, frames)
        timbre = _parity_timbre(features.band_flux if features is not None else None, onset_n, frames)
        logger.debug("at path tempo: parity ratio %.2f, standout %.2f, timbre %.3f", ratio, standout, timbre)
        metronome = standout >= STANDOUT_THRESHOLD and timbre >= TIMBRE_THRESHOLD
        if ratio < HALVE_THRESHOLD and not metronome:
            frames, bpm_path, octave = frames[strong::2], bpm_path / 2, "halved"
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
    if confidence < LOW_CONFIDENCE:
        import warnings

        warnings.warn(
            f"beat tracking confidence is {confidence:.2f} (below {LOW_CONFIDENCE}): the audio has no clear "
            "pulse; check the beats or pass a beat file",
            QualityWarning,
            stacklevel=2,
        )

    from ictus.music.downbeat import assign_bars, estimate_downbeat_phase

    if first_downbeat is not None:
        phase = int(np.argmin(np.abs(times - float(first_downbeat)))) % meter
        phase_source = "given"
    elif y is not None and 1 < meter <= times.size:
        if features is None:
            features = spectral_features(y, sr)
        phase = estimate_downbeat_phase(times, features=features, meter=meter)
        phase_source = "estimated"
    else:
        phase, phase_source = 0, "default"
    beat_in_bar = assign_bars(times.size, meter=meter, phase=phase)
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
        meter=meter,
        tempo_times=sal.times,
        tempo_bpm=bpm_path,
        confidence=confidence,
        source="tracked",
        metadata={
            "octave": octave,
            "bar_phase": phase,
            "bar_phase_source": phase_source,
            "snapped_fraction": snapped_fraction,
            "median_bpm": float(np.median(bpm_path)),
        },
    )
