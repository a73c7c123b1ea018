"""Explicit state durations (hidden semi-Markov model, paper §5): Gaussian durations and segmental Viterbi.

The Bakis HMM's self-transitions give geometric durations; an HSMM gives every state a duration distribution
(Yu 2010; pbdlib's ``HSMM`` uses Gaussian durations, as here). With the HMM's emissions, every cycle is cut into
its K states in order by the segmentation that maximises emissions × duration probabilities.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ictus._validate import as_float_array
from ictus.errors import DataError
from ictus.learn.hmm import HMMParams

__all__ = ["DurationModel", "fit_durations", "hsmm_keypoints", "hsmm_segment"]

#: cycles per block of the segmental Viterbi: its (cycles, T + 1, max duration) score array stays small
CHUNK_CYCLES = 128


@dataclass(frozen=True)
class DurationModel:
    """Gaussian duration of every state, in samples: ``mean`` and ``std``, shape (K,)."""

    mean: np.ndarray
    std: np.ndarray

    def log_prob(self, durations: np.ndarray) -> np.ndarray:
        """``log N(d | mean_k, std_k)`` for ``durations`` (n,) and every state: shape (n, K)."""
        d = np.asarray(durations, dtype=np.float64)[:, None]
        z = (d - self.mean[None, :]) / self.std[None, :]
        return -0.5 * z**2 - np.log(self.std[None, :] * np.sqrt(2 * np.pi))


def fit_durations(durations: np.ndarray, *, min_std: float = 1.0) -> DurationModel:
    """Gaussian durations from observed ones (n_cycles, K), in samples; ``std`` is at least ``min_std``.

    A state a cycle skipped (duration 0) still counts in the mean (an HSMM state lasts at least one sample, so the
    mean is floored at 1).
    """
    d = as_float_array(durations, "durations", ndim=2)
    mean = np.maximum(d.mean(axis=0), 1.0)
    std = np.maximum(d.std(axis=0, ddof=1) if d.shape[0] > 1 else np.zeros(d.shape[1]), min_std)
    return DurationModel(mean=mean, std=std)


def hsmm_segment(log_b: np.ndarray, durations: DurationModel) -> tuple[np.ndarray, np.ndarray]:
    """Best left-to-right segmentation of every cycle into its K states, each visited once (segmental Viterbi).

    With :math:`B_k(s, t) = \\sum_{s \\le u < t} \\log b_k(u)` and :math:`p_k` the duration distribution, the score of
    a segmentation :math:`0 = s_0 < s_1 < \\dots < s_K = T` is :math:`\\sum_k B_k(s_k, s_{k+1}) + \\log p_k(s_{k+1}
    - s_k)`, maximised by dynamic programming over the segment ends, :math:`O(K T D)` per cycle (durations up to
    :math:`D` = the largest mean + 6 sd).

    Parameters
    ----------
    log_b : array, shape (n_cycles, T, K)
        Emission log-densities (the HMM's).
    durations : DurationModel

    Returns
    -------
    boundaries : array of int, shape (n_cycles, K - 1)
        First sample of states 1 … K-1 (the key points).
    score : array, shape (n_cycles,)
        Log score of the best segmentation.
    """
    log_b = as_float_array(log_b, "log_b", ndim=3, allow_nan=False)
    n_cycles, n_t, k = log_b.shape
    if k > n_t:
        raise DataError(f"{k} states cannot each last a sample of a {n_t}-sample cycle")
    if durations.mean.shape != (k,):
        raise DataError(f"duration model has {durations.mean.size} states, emissions {k}")
    bounds = np.empty((n_cycles, k - 1), dtype=np.int64)
    score = np.empty(n_cycles)
    for lo in range(0, n_cycles, CHUNK_CYCLES):
        bounds[lo : lo + CHUNK_CYCLES], score[lo : lo + CHUNK_CYCLES] = _segment(
            log_b[lo : lo + CHUNK_CYCLES], durations
        )
    return bounds, score


def _segment(log_b: np.ndarray, durations: DurationModel) -> tuple[np.ndarray, np.ndarray]:
    n_cycles, n_t, k = log_b.shape
    cum = np.zeros((n_cycles, n_t + 1, k))
    np.cumsum(log_b, axis=1, out=cum[:, 1:])
    # durations beyond mean + 6 sd have probability < 1e-8 of the mode: not searched (O(K T D), not O(K T^2))
    d_max = int(min(n_t, np.ceil((durations.mean + 6 * durations.std).max())))
    dur = np.arange(1, d_max + 1)
    dur_lp = durations.log_prob(dur)  # (D, K)
    ends = np.arange(n_t + 1)
    starts = ends[:, None] - dur[None, :]  # (T + 1, D)
    valid = starts >= 0
    starts = np.clip(starts, 0, None)
    # best[c, t]: best score of states 0..j with state j ending at t (exclusive)
    best = np.full((n_cycles, n_t + 1), -np.inf)
    first = np.arange(1, n_t + 1)
    lp0 = np.where(first <= d_max, durations.log_prob(first)[:, 0], -np.inf)
    best[:, 1:] = cum[:, 1:, 0] + lp0
    back = np.zeros((k, n_cycles, n_t + 1), dtype=np.int64)
    rows = np.arange(n_cycles)
    for j in range(1, k):
        # cand[c, t, d] = best[c, t - d] + B_j(t - d, t) + log p_j(d)
        cand = best[:, starts] - cum[:, starts, j] + cum[:, :, j, None] + dur_lp[None, None, :, j]
        cand[:, ~valid] = -np.inf
        pick = np.argmax(cand, axis=2)  # (c, t)
        back[j] = ends[None, :] - dur[pick]
        best = np.take_along_axis(cand, pick[:, :, None], axis=2)[:, :, 0]
    score = best[:, n_t]
    if not np.isfinite(score).all():
        raise DataError("a cycle has no segmentation with every state lasting at least one sample")
    bounds = np.empty((n_cycles, k - 1), dtype=np.int64)
    t = np.full(n_cycles, n_t)
    for j in range(k - 1, 0, -1):
        t = back[j, rows, t]
        bounds[:, j - 1] = t
    return bounds, score


def hsmm_keypoints(
    x: np.ndarray, params: HMMParams, durations: DurationModel
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`hsmm_segment` of every cycle ``x`` (n_cycles, T, d) with the HMM's Gaussian emissions, in blocks."""
    from ictus.learn.hmm import emission_log_prob

    bounds = np.empty((x.shape[0], params.n_states - 1), dtype=np.int64)
    score = np.empty(x.shape[0])
    for lo in range(0, x.shape[0], CHUNK_CYCLES):
        part = slice(lo, lo + CHUNK_CYCLES)
        bounds[part], score[part] = hsmm_segment(emission_log_prob(x[part], params), durations)
    return bounds, score
