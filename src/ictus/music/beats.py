"""Beat tracking for conducting: a tempo-varying dynamic programme over the onset envelope at the beat level
a conductor beats, with octave resolution and sub-frame refinement of each beat to its onset.

Pipeline (see docs/beats.md): mel-flux onset envelope (librosa's recipe, computed with numpy) → tempo salience
(autocorrelation × Fourier, :mod:`ictus.music.tempo`) → Viterbi tempo path with a log-normal prior → octave
check on the path's subdivisions (per section where the path jumps) → dynamic programme with a per-frame beat
period (Ellis 2007, tempo-varying) → snapping each beat to the sharpest energy onset within ±40 ms → bar phase
(:mod:`ictus.music.downbeat`)."""

from __future__ import annotations

import itertools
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
#: Sections between sudden tempo jumps get their own octave check when they hold at least this many beats.
MIN_SECTION_BEATS = 16
#: … and leave the whole piece's octave level only when their parity ratio clears the threshold by this much.
SECTION_MARGIN = 0.1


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


def _hz_to_mel(f: np.ndarray) -> np.ndarray:
    """Slaney mel scale (librosa's default): linear to 1 kHz, logarithmic above."""
    f = np.asarray(f, dtype=np.float64)
    f_sp, min_log_hz = 200.0 / 3, 1000.0
    min_log_mel, logstep = min_log_hz / f_sp, np.log(6.4) / 27.0
    return np.where(
        f >= min_log_hz, min_log_mel + np.log(np.maximum(f, 1e-12) / min_log_hz) / logstep, f / f_sp
    )


def _mel_to_hz(m: np.ndarray) -> np.ndarray:
    f_sp, min_log_hz = 200.0 / 3, 1000.0
    min_log_mel, logstep = min_log_hz / f_sp, np.log(6.4) / 27.0
    return np.where(m >= min_log_mel, min_log_hz * np.exp(logstep * (m - min_log_mel)), f_sp * m)


def mel_filters(sr: int = ANALYSIS_SR, n_fft: int = N_FFT, n_mels: int = N_MELS) -> np.ndarray:
    """Slaney-normalised triangular mel filterbank from 0 Hz to ``sr / 2``, as ``librosa.filters.mel``.

    Returns an array of float32, shape (n_mels, 1 + n_fft // 2).
    """
    fft_f = np.linspace(0.0, sr / 2.0, 1 + n_fft // 2)
    mel_f = _mel_to_hz(np.linspace(_hz_to_mel(0.0), _hz_to_mel(sr / 2.0), n_mels + 2))
    fdiff = np.diff(mel_f)
    ramps = mel_f[:, None] - fft_f[None, :]
    lower = -ramps[:-2] / fdiff[:-1, None]
    upper = ramps[2:] / fdiff[1:, None]
    weights = np.maximum(0.0, np.minimum(lower, upper))
    weights *= (2.0 / (mel_f[2:] - mel_f[:-2]))[:, None]
    return weights.astype(np.float32)


def chroma_filters(sr: int = ANALYSIS_SR, n_fft: int = N_FFT) -> np.ndarray:
    """12-bin chroma filterbank (A440 tuning, Gaussian octave weighting at C5 ± 2 octaves, bin 0 = C),
    as ``librosa.filters.chroma`` with its defaults.

    Returns an array of float32, shape (12, 1 + n_fft // 2).
    """
    n_chroma = 12
    freqs = np.linspace(0, sr, n_fft, endpoint=False)[1:]
    frqbins = n_chroma * np.log2(freqs / (440.0 / 16))
    frqbins = np.concatenate(([frqbins[0] - 1.5 * n_chroma], frqbins))
    binwidth = np.concatenate((np.maximum(frqbins[1:] - frqbins[:-1], 1.0), [1.0]))
    d = frqbins[None, :] - np.arange(n_chroma, dtype=np.float64)[:, None]
    half = np.round(n_chroma / 2.0)
    d = np.remainder(d + half + 10 * n_chroma, n_chroma) - half
    wts = np.exp(-0.5 * (2 * d / binwidth[None, :]) ** 2)
    wts /= np.sqrt((wts**2).sum(axis=0, keepdims=True))
    wts *= np.exp(-0.5 * ((frqbins / n_chroma - 5.0) / 2.0) ** 2)[None, :]
    wts = np.roll(wts, -3, axis=0)
    return np.ascontiguousarray(wts[:, : 1 + n_fft // 2], dtype=np.float32)


def _resample(y: np.ndarray, sr: int) -> np.ndarray:
    """``y`` at :data:`ANALYSIS_SR` (soxr, medium quality, as librosa's ``res_type='soxr_mq'``)."""
    if sr == ANALYSIS_SR:
        return y
    import soxr

    return soxr.resample(y, sr, ANALYSIS_SR, quality="soxr_mq").astype(np.float32, copy=False)


def spectral_features(y: np.ndarray, sr: int, *, block_frames: int = 512) -> SpectralFeatures:
    """Compute one STFT (1024-sample window, 512-sample hop at 22.05 kHz) and the features derived from it.

    The STFT (periodic Hann window, centred frames with zero padding, as ``librosa.stft``) is computed with
    numpy in blocks of ``block_frames`` frames and reduced to mel bands, chroma and the low band at once,
    so the whole complex spectrogram is never held (memory stays ~ the audio's own size) and librosa's
    slow first import (scipy.signal, numba; 2–4 s) is not paid. The features equal librosa's
    ``stft`` → ``melspectrogram`` → ``power_to_db`` and ``chroma_stft(tuning=0)`` to float32 rounding.

    Parameters
    ----------
    y : array, shape (n_samples,)
        Mono audio at ``sr`` (resampled to 22.05 kHz first if different).
    sr : int
        Sampling rate in Hz.
    block_frames : int
        STFT frames per block (memory ~ ``block_frames × 1024 × 12`` bytes).

    Returns
    -------
    SpectralFeatures
        Frame ``i`` is at ``i * 512 / 22050`` s.
    """
    y = np.asarray(_resample(np.asarray(y, dtype=np.float32), int(sr)), dtype=np.float32)
    n_frames = 1 + y.size // HOP_LENGTH
    half = N_FFT // 2
    window = (0.5 - 0.5 * np.cos(2 * np.pi * np.arange(N_FFT) / N_FFT)).astype(np.float32)
    mel_fb, chroma_fb = mel_filters(), chroma_filters()
    n_low = int(200.0 / (ANALYSIS_SR / N_FFT)) + 1
    mel = np.empty((N_MELS, n_frames), dtype=np.float32)
    chroma = np.empty((12, n_frames), dtype=np.float32)
    low_raw = np.empty(n_frames, dtype=np.float64)
    p_max = 0.0
    from threadpoolctl import threadpool_limits

    # small matrix products: BLAS threads cost more than they save (and stall on a loaded machine)
    with threadpool_limits(limits=1, user_api="blas"):
        for start in range(0, n_frames, block_frames):
            stop = min(n_frames, start + block_frames)
            # samples of frames start … stop-1 (frame i is centred on sample i*hop), zero outside the audio
            lo, hi = start * HOP_LENGTH - half, (stop - 1) * HOP_LENGTH + half
            seg = np.zeros(hi - lo, dtype=np.float32)
            seg[max(0, -lo) : min(hi, y.size) - lo] = y[max(lo, 0) : min(hi, y.size)]
            frames = np.lib.stride_tricks.sliding_window_view(seg, N_FFT)[::HOP_LENGTH]
            spec = np.fft.rfft(frames * window, axis=1)  # (k, 513)
            power = (spec.real**2 + spec.imag**2).astype(np.float32, copy=False)
            mel[:, start:stop] = mel_fb @ power.T
            chroma[:, start:stop] = chroma_fb @ power.T
            low_raw[start:stop] = power[:, 1:n_low].sum(axis=1, dtype=np.float64)
            p_max = max(p_max, float(power.max()))
    mel_db = 10.0 * np.log10(np.maximum(mel, 1e-10))
    mel_db = np.maximum(mel_db, mel_db.max() - 80.0)  # librosa's power_to_db (ref 1, top_db 80)
    # librosa's onset_strength (lag 1, mean over bands), kept per band for the octave check's timbre test;
    # the 3-frame front padding is librosa's own for centred frames (its default n_fft of 2048)
    band_flux = np.maximum(mel_db[:, 1:] - mel_db[:, :-1], 0.0)
    band_flux = np.pad(band_flux, ((0, 0), (3, 0)))[:, : mel_db.shape[1]].astype(np.float32)
    onset = band_flux.mean(axis=0, dtype=np.float64)
    low = np.log1p(1e3 * low_raw / max(p_max, 1e-12))
    low_onset = np.maximum(np.diff(low, prepend=low[:1]), 0.0)
    # chroma_stft: each frame scaled to a maximum of 1 (frames of all zeros left as they are)
    peak = chroma.max(axis=0, keepdims=True)
    chroma = chroma / np.where(peak < np.finfo(np.float32).tiny, 1.0, peak)
    return SpectralFeatures(
        onset=onset, low_onset=low_onset, chroma=chroma, band_flux=band_flux, fps=ANALYSIS_SR / HOP_LENGTH
    )


def onset_envelope(y: np.ndarray, sr: int) -> np.ndarray:
    """Mel spectral-flux onset strength at 43 frames/s (see :func:`spectral_features`), shape (n_frames,)."""
    import librosa

    y = _resample(np.asarray(y, dtype=np.float32), int(sr))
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
    x = np.empty(y.shape, dtype=np.float32)
    x[0] = y[0]
    np.multiply(y[:-1], -0.97, out=x[1:])
    x[1:] += y[1:]
    n_blocks = x.size // hop
    blocks = x[: n_blocks * hop].reshape(n_blocks, hop)
    e = np.einsum(
        "ij,ij->i", blocks, blocks, dtype=np.float64
    )  # block energies, no float64 copy of the audio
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


def _bins_per_octave(sal) -> float:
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
) -> list[tuple[float, float]]:
    """Split a piece at the tempo path's sudden jumps into sections of at least ``min_beats`` beats.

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
        A section with fewer beats is merged into the previous one (or, for the first, into the next).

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
    merged = [edges[0]]
    for k in range(1, len(edges) - 1):
        n_prev = int(np.sum((beat_times >= merged[-1]) & (beat_times < edges[k])))
        if n_prev >= min_beats:
            merged.append(edges[k])
    if len(merged) > 1 and np.sum(beat_times >= merged[-1]) < min_beats:
        merged.pop()  # the last section is too short: join it to the one before
    merged.append(np.inf)
    return list(itertools.pairwise(merged))


def _octave_choice(
    onset: np.ndarray,
    frames: np.ndarray,
    fast: np.ndarray | None,
    can_halve: bool,
    band_flux: np.ndarray | None,
    *,
    prefer: str | None = None,
) -> tuple[str, int]:
    """The octave check of docs/beats.md on one stretch of beats: ``("path" | "doubled" | "halved", parity)``.

    Subdivisions (``fast``: beats tracked at twice the path) as strong as the beats make the faster level the
    beat; every other beat weak makes the slower level the beat (keeping ``parity``), unless the weak beats
    are clear events that sound like the strong ones (an accented metronome). With ``prefer`` (the whole
    piece's choice, for one section of it) the thresholds have a hysteresis of :data:`SECTION_MARGIN`:
    a section leaves the preferred level only on clear evidence.
    """
    h = SECTION_MARGIN if prefer is not None else 0.0
    if fast is not None:
        ratio, _, _ = _parity_ratio(onset, fast)
        logger.debug("at double tempo: parity ratio %.2f", ratio)
        if ratio >= DOUBLE_THRESHOLD - (h if prefer == "doubled" else 0.0):
            return "doubled", 0
    if can_halve:
        ratio, strong, standout = _parity_ratio(onset, frames)
        timbre = _parity_timbre(band_flux, onset, frames)
        logger.debug("at path tempo: parity ratio %.2f, standout %.2f, timbre %.3f", ratio, standout, timbre)
        metronome = standout >= STANDOUT_THRESHOLD and timbre >= TIMBRE_THRESHOLD
        if ratio < HALVE_THRESHOLD + (h if prefer == "halved" else -h) and not metronome:
            return "halved", strong
    return "path", 0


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
        holds ``octave`` (the level decision: ``path``, ``doubled``, ``halved``, or one per tempo section
        joined by ``+`` such as ``path+halved`` when sections differ, see :func:`tempo_sections`),
        ``bar_phase`` and ``snapped_fraction``.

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
    period = _period_frames(bpm_path, sal.times, onset.size, fps)
    frames = dp_beats(onset_n, period, tightness=tightness)
    band_flux = features.band_flux if features is not None else None
    sections = tempo_sections(path, sal.times, frames / fps, bins_per_octave=_bins_per_octave(sal))
    fast = None
    if np.all(2 * bpm_path <= max_bpm * 1.02) or len(sections) > 1:
        fast_bpm = np.minimum(2 * bpm_path, max_bpm)
        fast = dp_beats(onset_n, _period_frames(fast_bpm, sal.times, onset.size, fps), tightness=tightness)
    choice, strong = _octave_choice(
        onset_n,
        frames,
        fast if np.all(2 * bpm_path <= max_bpm * 1.02) else None,
        np.all(bpm_path / 2 >= min_bpm * 0.98),
        band_flux,
    )
    choices = [choice]
    if len(sections) > 1:
        # a subito tempo change can leave one section at the wrong octave (the path takes the nearer octave
        # of the new tempo): each section between the path's jumps checks its own beats, and keeps the whole
        # piece's level unless its evidence is clear (hysteresis)
        factor = np.ones(sal.times.size)
        choices = []
        for t0, t1 in sections:
            f0 = max(0, int(np.floor(t0 * fps))) if np.isfinite(t0) else 0
            f1 = min(onset.size, int(np.ceil(t1 * fps))) if np.isfinite(t1) else onset.size
            win = (sal.times >= t0) & (sal.times < t1)
            sec = frames[(frames >= f0) & (frames < f1)] - f0
            sec_fast = None
            if fast is not None and np.all(2 * bpm_path[win] <= max_bpm * 1.02):
                sec_fast = fast[(fast >= f0) & (fast < f1)] - f0
            sec_band = band_flux[:, f0:f1] if band_flux is not None else None
            can_halve = bool(np.all(bpm_path[win] / 2 >= min_bpm * 0.98))
            sec_choice, _ = _octave_choice(onset_n[f0:f1], sec, sec_fast, can_halve, sec_band, prefer=choice)
            factor[win] = {"doubled": 2.0, "halved": 0.5}.get(sec_choice, 1.0)
            choices.append(sec_choice)
        logger.debug("octave by section %s: %s", [(round(a, 1), round(b, 1)) for a, b in sections], choices)
    if len(set(choices)) > 1:
        bpm_path = refine_path(sal, path, scale=factor)  # scaled before smoothing: a clean step at the cut
        frames = dp_beats(onset_n, _period_frames(bpm_path, sal.times, onset.size, fps), tightness=tightness)
        octave = "+".join(choices)
    elif choices[0] == "doubled":
        frames, bpm_path, octave = fast, 2 * bpm_path, "doubled"
    elif choices[0] == "halved":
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
