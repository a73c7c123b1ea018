"""Onset snapping: move each tracked beat to the sharpest energy onset near it, at ~1.5 ms resolution."""

from __future__ import annotations

import numpy as np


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
