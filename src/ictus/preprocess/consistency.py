"""How well one mean cycle explains the cycles: the consistency score of a segmentation, per channel.

A right bar period makes every cycle look like the mean cycle; a wrong one smears them. The score is the share
of the variance (after the time-normalisation of the bars and the removal of each cycle's mean) explained by the
mean cycle, adjusted for the number of cycles so that periods giving few and many cycles compare fairly.
"""

from __future__ import annotations

import numpy as np

from ictus._validate import as_float_array

#: below this (position channels) the bars hardly repeat: a warning says so
LOW_CONSISTENCY = 0.2
#: another period must explain this much more (absolute, and 1.5 times as much) to be reported as better
CLEARLY_BETTER = 0.1


def explained_variance(cycles: np.ndarray) -> np.ndarray:
    """Share of each channel's variance explained by the mean cycle, adjusted for the number of cycles.

    ``R²_adj = 1 − [SS_res / (N (K − 1))] / [SS_tot / (N K − 1)]`` with ``SS_res = Σ_k Σ_n (x_kn − x̄_n)²`` (about the
    mean cycle ``x̄``) and ``SS_tot = Σ_k Σ_n (x_kn − x̄)²`` (about the grand mean), K cycles of N samples. Cycles of
    pure noise score about 0 whatever K, identical cycles score 1; it can be negative.

    Parameters
    ----------
    cycles : array, shape (n_cycles >= 2, n_samples, n_dims)

    Returns
    -------
    array, shape (n_dims,)

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0, 1, 50, endpoint=False)
    >>> same = np.tile(np.sin(2 * np.pi * t)[None, :, None], (6, 1, 1))
    >>> float(explained_variance(same)[0])
    1.0
    """
    x = as_float_array(cycles, "cycles", ndim=3)
    k, n, _ = x.shape
    if k < 2:
        return np.full(x.shape[2], np.nan)
    mean = x.mean(axis=0)
    res = ((x - mean) ** 2).sum(axis=(0, 1))
    tot = ((x - x.mean(axis=(0, 1))) ** 2).sum(axis=(0, 1))
    with np.errstate(divide="ignore", invalid="ignore"):
        score = 1.0 - (res / (n * (k - 1))) / (tot / (n * k - 1))
    return np.where(tot > 0, score, np.nan)


def cycles_at(
    signal: np.ndarray, sample_rate: float, period: float, *, start: float = 0.0, n_samples: int = 100
):
    """Cut ``signal`` (n_frames, n_dims) into whole cycles of ``period`` s from ``start`` s, each resampled to
    ``n_samples`` (linear interpolation) with its own mean removed; shape (n_cycles, n_samples, n_dims)."""
    fs = float(sample_rate)
    last = (signal.shape[0] - 1) / fs
    k = int(np.floor((last - start) / period + 1e-9)) if last > start else 0
    if k < 1:
        return np.zeros((0, n_samples, signal.shape[1]))
    t = start + np.arange(k)[:, None] * period + np.arange(n_samples)[None, :] * period / n_samples
    frames = np.arange(signal.shape[0]) / fs
    out = np.stack([np.interp(t.ravel(), frames, signal[:, c]) for c in range(signal.shape[1])], axis=-1)
    out = out.reshape(k, n_samples, signal.shape[1])
    return out - out.mean(axis=1, keepdims=True)


def score_period(
    signal: np.ndarray,
    sample_rate: float,
    period: float,
    *,
    start: float = 0.0,
    n_samples: int = 100,
    drop_first: int = 0,
    drop_last: int = 0,
) -> np.ndarray:
    """:func:`explained_variance` of the cycles of ``period`` seconds (per channel); NaN with fewer than 3."""
    cyc = cycles_at(signal, sample_rate, period, start=start, n_samples=n_samples)
    cyc = cyc[drop_first : cyc.shape[0] - drop_last if drop_last else None]
    if cyc.shape[0] < 3:
        return np.full(signal.shape[1], np.nan)
    return explained_variance(cyc)


def position_score(scores: np.ndarray, channels: tuple[str, ...]) -> float:
    """The mean score of the position channels (``pos_*``)."""
    idx = [i for i, c in enumerate(channels) if c.startswith("pos")] or list(range(len(channels)))
    return (
        float(np.nanmean(np.asarray(scores)[idx]))
        if np.isfinite(np.asarray(scores)[idx]).any()
        else float("nan")
    )
