"""Bar phase for a known meter: which beat of every ``meter`` is the downbeat.

Each candidate phase is scored by how much low-frequency onset energy (kick drum, bass notes) and harmonic
change its beats carry compared with the other beats, and by how much the chords of bars that start there
differ from bar to bar (chords change at bar lines).
"""

from __future__ import annotations

import itertools

import numpy as np

from ictus._validate import positive_int
from ictus.errors import DataError, ParameterError
from ictus.music.features import SpectralFeatures, spectral_features


def assign_bars(n_beats: int, *, meter: int, phase: int) -> np.ndarray:
    """``beat_in_bar`` for ``n_beats`` beats when beat ``phase`` (0-based, mod ``meter``) is a downbeat.

    Returns
    -------
    array of int, shape (n_beats,)
        Values in 1..meter, 1 at beats ``phase, phase + meter, …``.

    Examples
    --------
    >>> assign_bars(6, meter=4, phase=1).tolist()
    [4, 1, 2, 3, 4, 1]
    """
    meter = positive_int(meter, "meter")
    return ((np.arange(n_beats) - int(phase)) % meter + 1).astype(np.int64)


def _beat_values(frame_values: np.ndarray, frames: np.ndarray, radius: int = 2) -> np.ndarray:
    n = frame_values.size
    out = np.empty(frames.size)
    for i, f in enumerate(frames):
        lo, hi = max(0, f - radius), min(n, f + radius + 1)
        out[i] = frame_values[lo:hi].max() if hi > lo else 0.0
    return out


def _zscore(v: np.ndarray) -> np.ndarray:
    s = v.std()
    return (v - v.mean()) / s if s > 0 else np.zeros_like(v)


def beat_frames(times: np.ndarray, features: SpectralFeatures) -> np.ndarray:
    """Feature frame of each beat time, clipped to the features, shape (n_beats,)."""
    return np.clip(np.round(np.asarray(times) * features.fps).astype(np.int64), 0, features.n_frames - 1)


def beat_accents(times: np.ndarray, features: SpectralFeatures) -> np.ndarray:
    """What makes a beat a downbeat, per beat, each z-scored over the piece, shape (n_beats, 4).

    Columns: sub-200 Hz flux at the beat (kick, bass), chroma change from the previous beat interval to this
    one (1 − cosine of the beat-synchronous mean chroma), the onset strength at the beat, and the chroma change
    from the two beats before it to the two beats from it (harmony that changes per bar marks beat 1 of 4/4
    but not beat 3; per two beats, every beat 1 of 2/4).
    """
    times = np.asarray(times, dtype=float)
    frames = beat_frames(times, features)
    low = _zscore(_beat_values(features.low_onset, frames))
    # beat-synchronous chroma: mean over each beat interval; change = 1 - cosine with the previous interval
    chroma = features.chroma
    bounds = np.concatenate([frames, [chroma.shape[1]]])
    sync = np.stack(
        [
            chroma[:, a:b].mean(axis=1) if b > a else chroma[:, min(a, chroma.shape[1] - 1)]
            for a, b in itertools.pairwise(bounds)
        ],
        axis=1,
    )
    norm = np.linalg.norm(sync, axis=0) + 1e-9
    cos = np.sum(sync[:, 1:] * sync[:, :-1], axis=0) / (norm[1:] * norm[:-1])
    change = _zscore(np.concatenate([[0.0], 1.0 - cos]))
    onset = _zscore(_beat_values(features.onset, frames, radius=1))
    # harmonic change across the beat at the half-bar scale: the two beats after it against the two before
    two = sync[:, :-1] + sync[:, 1:] if sync.shape[1] > 1 else sync  # two = beats (i, i+1)
    wide = np.zeros(times.size)
    for i in range(2, times.size - 1):
        a, b = two[:, i - 2], two[:, i]
        wide[i] = 1.0 - float(a @ b) / (float(np.linalg.norm(a) * np.linalg.norm(b)) + 1e-9)
    return np.column_stack([low, change, onset, _zscore(wide)])


def downbeat_scores(times: np.ndarray, *, features: SpectralFeatures, meter: int) -> np.ndarray:
    """Score of each bar phase: low-band onset and harmonic change at its beats, plus bar-to-bar chord change.

    ``score[p] = mean_{i ≡ p} (z(low_i) + z(change_i)) + z_p(bar change)``, where ``low_i`` is the sub-200 Hz
    flux at beat ``i``, ``change_i`` the chroma change from the previous beat interval, and the last term the
    chroma change between consecutive bars that start at phase ``p`` (z-scored over the phases).

    Parameters
    ----------
    times : array, shape (n_beats,)
        Beat times in seconds.
    features : SpectralFeatures
        From :func:`ictus.music.features.spectral_features`.
    meter : int
        Beats per bar.

    Returns
    -------
    array, shape (meter,)
        Score of phase 0..meter-1 (higher = more downbeat-like).
    """
    meter = positive_int(meter, "meter")
    times = np.asarray(times, dtype=float)
    frames = beat_frames(times, features)
    acc = beat_accents(times, features)
    low, change = acc[:, 0], acc[:, 1]  # the downbeat scores use these two
    chroma = features.chroma
    total = low + change
    idx = np.arange(times.size)
    beat_score = np.array(
        [total[idx % meter == p].mean() if np.any(idx % meter == p) else -np.inf for p in range(meter)]
    )
    return beat_score + _bar_change_scores(frames, chroma, meter)


def _bar_change_scores(frames: np.ndarray, chroma: np.ndarray, meter: int) -> np.ndarray:
    """Per phase: mean chroma change between consecutive bars if bars start at that phase, z-scored over phases.

    Chords change at bar lines, so bars that start on the true downbeat differ more from their neighbours
    than bars that straddle the change. The spread is floored at 10 % of the mean so that music without
    harmonic change (clicks) adds only small values.
    """
    values = np.zeros(meter)
    for p in range(meter):
        starts = frames[p::meter]
        if starts.size < 3:
            return np.zeros(meter)
        bars = np.stack(
            [chroma[:, a:b].mean(axis=1) if b > a else chroma[:, a] for a, b in itertools.pairwise(starts)],
            axis=1,
        )
        norm = np.linalg.norm(bars, axis=0) + 1e-9
        cos = np.sum(bars[:, 1:] * bars[:, :-1], axis=0) / (norm[1:] * norm[:-1])
        values[p] = float(np.mean(1.0 - cos))
    mean = float(values.mean())
    spread = max(float(values.std()), 0.1 * mean, 1e-9)
    return (values - mean) / spread


def estimate_downbeat_phase(
    times: np.ndarray, *, features: SpectralFeatures | None = None, y=None, sr=None, meter: int = 4
) -> int:
    """Estimate which beat (index mod ``meter``) is the downbeat.

    Parameters
    ----------
    times : array, shape (n_beats,)
        Beat times in seconds.
    features : SpectralFeatures, optional
        Precomputed frame features; otherwise computed from ``y`` and ``sr``.
    y : array, shape (n_samples,), optional
        Mono audio.
    sr : int, optional
        Sampling rate in Hz.
    meter : int
        Beats per bar.

    Returns
    -------
    int
        Phase in ``0..meter-1``: beats ``phase, phase + meter, …`` are downbeats.

    Raises
    ------
    ParameterError
        If neither ``features`` nor ``y``/``sr`` is given.
    DataError
        If there are fewer beats than ``meter``.
    """
    meter = positive_int(meter, "meter")
    times = np.asarray(times, dtype=float)
    if meter == 1:
        return 0
    if times.size < meter:
        raise DataError(
            f"{times.size} beats are too few to find the bar phase in {meter}/4; need at least {meter}"
        )
    if features is None:
        if y is None or sr is None:
            raise ParameterError("estimate_downbeat_phase needs features or audio (y and sr)")
        features = spectral_features(np.asarray(y, dtype=np.float32), int(sr))
    return int(np.argmax(downbeat_scores(times, features=features, meter=meter)))


def downbeat_accuracy(estimated, reference, *, tolerance_s: float = 0.07) -> float:
    """Fraction of reference downbeats that have an estimated downbeat within ``tolerance_s``.

    Parameters
    ----------
    estimated, reference : Beats
        Both with ``beat_in_bar``.
    tolerance_s : float
        Match window in seconds (mir_eval's beat F-measure window, 70 ms).

    Returns
    -------
    float
        In [0, 1]; NaN if the reference has no downbeat.
    """
    ref = reference.downbeats
    est = estimated.downbeats
    if ref.size == 0:
        return float("nan")
    if est.size == 0:
        return 0.0
    d = np.abs(ref[:, None] - est[None, :]).min(axis=1)
    return float(np.mean(d <= tolerance_s))
