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
    onset = np.asarray(onset, dtype=np.float64)
    q_period = np.round(np.asarray(period, dtype=np.float64) * 4).astype(np.int64)  # quarter-frame periods
    # the lags and penalties of every distinct period, padded to one width (-inf beyond a period's lags)
    qs, which = np.unique(q_period, return_inverse=True)
    p = qs / 4.0
    d_min = np.maximum(1, np.round(p / 2)).astype(np.int64)
    d_max = np.maximum(2, np.round(2 * p)).astype(np.int64)
    width = int((d_max - d_min).max()) + 1
    lags = d_max[:, None] - np.arange(width)[None, :]  # longest first: the earliest frame wins ties
    pens = np.where(
        lags >= d_min[:, None], -tightness * np.log(np.maximum(lags, 1) / p[:, None]) ** 2, -np.inf
    )
    lags = np.maximum(lags, 1)
    pad = int(d_max.max())
    padded = np.full(pad + n, -np.inf)  # score of frame t at pad + t; before the start: -inf
    score = padded[pad:]
    back = np.full(n, -1, dtype=np.int64)
    frame_min = d_min[which]
    # frames t … t+L-1 with L no longer than their shortest lag look back only at frames before t, so they
    # are scored in one vectorised step (the same maximisation as frame by frame, in ~p/2 times fewer steps)
    t = 0
    while t < n:
        span = int(frame_min[t])
        length = max(1, min(span, int(frame_min[t : t + span].min())))
        u = np.arange(t, min(n, t + length))
        k = which[u]
        prev = u[:, None] - lags[k]
        cand = padded[pad + prev] + pens[k]
        j = np.argmax(cand, axis=1)
        rows = np.arange(u.size)
        best = cand[rows, j]
        take = best > 0
        score[u] = onset[u] + np.where(take, best, 0.0)
        back[u] = np.where(take, prev[rows, j], -1)
        t += u.size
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
