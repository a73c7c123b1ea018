"""The dynamic programme that places beats: Ellis's (2007) beat tracker with a beat period that varies per
frame, so that it follows the tempo path (:mod:`ictus.music.tempo`) through glides and sudden changes."""

from __future__ import annotations

import numpy as np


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


def period_frames(bpm_path: np.ndarray, path_times: np.ndarray, n_frames: int, fps: float) -> np.ndarray:
    """Beat period in frames at every frame, shape (n_frames,), from a tempo path (BPM at ``path_times`` s)."""
    frame_t = np.arange(n_frames) / fps
    bpm = np.exp(np.interp(frame_t, path_times, np.log(bpm_path)))
    return 60.0 * fps / bpm  # [frames/s] * [60 s/min] / [beats/min]


def strength_at(onset: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """Onset strength at each beat frame: the maximum over the frame and its two neighbours, shape (n_beats,)."""
    lo = np.clip(frames - 1, 0, onset.size - 1)
    hi = np.clip(frames + 1, 0, onset.size - 1)
    return np.maximum(np.maximum(onset[lo], onset[np.clip(frames, 0, onset.size - 1)]), onset[hi])
