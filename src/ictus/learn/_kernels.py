"""Compiled inner loops of the learner: forward–backward, Viterbi and the DTW backtrack (numba, cached on disk).

The numpy versions in :mod:`ictus.learn.hmm` and :mod:`ictus.learn.dtw` loop over the 200 time steps in Python
with (cycles, states) arrays: each step costs a few numpy calls, ~3 ms per E-step at 38 cycles, which is most of a
fit. These kernels do the same arithmetic per cycle in compiled loops over the non-zero transitions only (a Bakis
matrix has ~3 per row). ``cache=True`` writes the machine code next to this file (``__pycache__``), so it is
compiled once per installation, not per process: a fresh process pays numba's import and the cache load
(measured in ``benchmarks/bench_learn.py``, ``fresh_process``). The numpy versions stay as the reference the tests
compare against (``tests/learn/test_kernels.py``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["backtrack", "dtw_cost", "dtw_warp", "forward_backward_scaled", "viterbi_sparse"]

#: relative values below this are set to 0 in the forward–backward recursions: they cannot change any result
#: (1e-200 of the largest) but as subnormal numbers they made the arithmetic ~30x slower (measured: 10 cycles took
#: 31x the time of one)
TINY = 1e-200
LOG_TINY = float(np.log(TINY))


@njit(cache=True, nogil=True)
def forward_backward_scaled(  # pragma: no cover - compiled; tested through its results
    log_b: np.ndarray,
    startprob: np.ndarray,
    src: np.ndarray,
    dst: np.ndarray,
    prob: np.ndarray,
    floor: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Scaled forward–backward of every cycle (Rabiner's scaling, normalised at every step).

    Parameters
    ----------
    log_b : array, shape (C, T, K)
        Emission log-densities; rescaled here per sample by the largest (every exponent <= 0).
    startprob : array, shape (K,)
    src, dst, prob : arrays, shape (E,)
        The non-zero transitions ``A[src[e], dst[e]] = prob[e]``.
    floor : float
        A normalisation factor below this (or a sample no state can emit) marks the cycle bad: its outputs are
        then meaningless, it adds nothing to ``xi_sum``, and the caller redoes it in log space.

    Returns
    -------
    log_likelihood : (C,); gamma : (C, T, K); xi_sum : (K, K); bad : (C,) bool
    """
    n_c, n_t, k = log_b.shape
    n_e = src.shape[0]
    log_scale = np.zeros(n_c)
    gamma = np.empty((n_c, n_t, k))
    xi_sum = np.zeros((k, k))
    xi_c = np.empty(n_e)
    bad = np.zeros(n_c, dtype=np.bool_)
    alpha = np.empty((n_t, k))
    beta = np.empty((n_t, k))
    bc = np.empty((n_t, k))
    w = np.empty(k)
    scale = np.empty(n_t)
    for c in range(n_c):
        gc = gamma[c]
        ok = True
        shift = 0.0
        for t in range(n_t):
            top = -np.inf
            for j in range(k):
                top = max(top, log_b[c, t, j])
            if not np.isfinite(top):  # a sample no state can emit, or NaN
                ok = False
                break
            shift += top
            for j in range(k):
                v = log_b[c, t, j] - top
                bc[t, j] = np.exp(v) if v >= LOG_TINY else 0.0  # below TINY it would be flushed to 0 anyway
        if not ok:
            bad[c] = True
            continue
        for t in range(n_t):
            a = alpha[t]
            if t == 0:
                for j in range(k):
                    a[j] = startprob[j] * bc[0, j]
            else:
                prev = alpha[t - 1]
                for j in range(k):
                    a[j] = 0.0
                for e in range(n_e):
                    a[dst[e]] += prev[src[e]] * prob[e]
                for j in range(k):
                    bj = bc[t, j]
                    a[j] *= bj if bj >= TINY else 0.0
            s = 0.0
            for j in range(k):
                s += a[j]
            if not s >= floor:
                ok = False
                break
            scale[t] = s
            inv = 1.0 / s
            for j in range(k):
                v = a[j] * inv
                a[j] = v if v >= TINY else 0.0  # no subnormal numbers (100x slower arithmetic)
        if not ok:
            bad[c] = True
            continue
        for j in range(k):
            beta[n_t - 1, j] = 1.0
        for e in range(n_e):
            xi_c[e] = 0.0
        for t in range(n_t - 1, 0, -1):
            nxt = beta[t]
            cur = beta[t - 1]
            prev = alpha[t - 1]
            inv = 1.0 / scale[t]
            for j in range(k):
                bj = bc[t, j]
                w[j] = bj * nxt[j] * inv if bj >= TINY else 0.0
                cur[j] = 0.0
            for e in range(n_e):
                cur[src[e]] += prob[e] * w[dst[e]]
                # xi_{t-1}(i, j) = alpha_{t-1}(i) A_ij b_t(j) beta_t(j) / scale_t (summed after the checks)
                xi_c[e] += prev[src[e]] * prob[e] * w[dst[e]]
            top = 0.0
            for i in range(k):
                top = max(top, cur[i])
            for i in range(k):  # beta is not normalised (Rabiner's scaling): flush relative to its largest
                if cur[i] < TINY * top:
                    cur[i] = 0.0
        ls = 0.0
        for t in range(n_t):
            ls += np.log(scale[t])
            a = alpha[t]
            bt = beta[t]
            g = gc[t]
            norm = 0.0
            for j in range(k):
                g[j] = a[j] * bt[j]
                norm += g[j]
            if not (norm >= floor and norm < np.inf):  # beta overflowed or underflowed: log space decides
                ok = False
                break
            inv = 1.0 / norm
            for j in range(k):
                g[j] *= inv
        if not ok:
            bad[c] = True
            continue
        log_scale[c] = ls + shift
        for e in range(n_e):
            xi_sum[src[e], dst[e]] += xi_c[e]
    return log_scale, gamma, xi_sum, bad


@njit(cache=True, nogil=True)
def viterbi_sparse(  # pragma: no cover - compiled; tested through its results
    log_b: np.ndarray, log_pi: np.ndarray, src: np.ndarray, dst: np.ndarray, log_prob: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Most likely state path of every cycle over the non-zero transitions (log space).

    Ties keep the lowest source state, as ``np.argmax`` does in the numpy version (transitions must be sorted by
    source within each destination, which ``np.nonzero`` gives).
    """
    n_c, n_t, k = log_b.shape
    n_e = src.shape[0]
    states = np.empty((n_c, n_t), dtype=np.int64)
    score = np.empty(n_c)
    delta = np.empty(k)
    nxt = np.empty(k)
    arg = np.empty(k, dtype=np.int64)
    psi = np.empty((n_t, k), dtype=np.int64)
    for c in range(n_c):
        for j in range(k):
            delta[j] = log_pi[j] + log_b[c, 0, j]
        for t in range(1, n_t):
            for j in range(k):
                nxt[j] = -np.inf
                arg[j] = 0
            for e in range(n_e):
                v = delta[src[e]] + log_prob[e]
                if v > nxt[dst[e]]:
                    nxt[dst[e]] = v
                    arg[dst[e]] = src[e]
            for j in range(k):
                delta[j] = nxt[j] + log_b[c, t, j]
                psi[t, j] = arg[j]
        best = 0
        for j in range(1, k):
            if delta[j] > delta[best]:
                best = j
        score[c] = delta[best]
        states[c, n_t - 1] = best
        for t in range(n_t - 1, 0, -1):
            states[c, t - 1] = psi[t, states[c, t]]
    return states, score


@njit(cache=True, nogil=True)
def backtrack(acc: np.ndarray, penalty: float) -> np.ndarray:  # pragma: no cover - compiled
    """Optimal DTW path from an accumulated-cost matrix (n + 1, m + 1) with a 0/inf boundary row and column.

    Same rule as :func:`ictus.learn.dtw._backtrack`: from the end, step diagonally unless the vertical or
    horizontal predecessor (plus ``penalty``) is strictly cheaper; ties prefer diagonal, then vertical.
    """
    i = acc.shape[0] - 1
    j = acc.shape[1] - 1
    out = np.empty((i + j, 2), dtype=np.int64)
    n = 0
    out[n, 0] = i - 1
    out[n, 1] = j - 1
    n += 1
    while i > 1 or j > 1:
        if i == 1:
            j -= 1
        elif j == 1:
            i -= 1
        else:
            diag = acc[i - 1, j - 1]
            up = acc[i - 1, j] + penalty
            left = acc[i, j - 1] + penalty
            if diag <= up and diag <= left:
                i -= 1
                j -= 1
            elif up <= left:
                i -= 1
            else:
                j -= 1
        out[n, 0] = i - 1
        out[n, 1] = j - 1
        n += 1
    return out[:n][::-1].copy()


@njit(cache=True, nogil=True)
def dtw_cost(x: np.ndarray, y: np.ndarray, penalty: float) -> np.ndarray:  # pragma: no cover - compiled
    """Accumulated-cost matrix (n + 1, m + 1) of the Euclidean DTW, no band (dtaidistance's layout and values).

    ``acc[i + 1, j + 1] = ||x[i] - y[j]|| + min(acc[i, j], acc[i, j + 1] + penalty, acc[i + 1, j] + penalty)``,
    with 0 at the origin and inf on the rest of row and column 0; the same operations in the same order as
    dtaidistance's C code, so the values are equal to the bit (tested).
    """
    n, d = x.shape
    m = y.shape[0]
    acc = np.full((n + 1, m + 1), np.inf)
    acc[0, 0] = 0.0
    for i in range(n):
        for j in range(m):
            s = 0.0
            for k in range(d):
                v = x[i, k] - y[j, k]
                s += v * v
            best = acc[i, j]
            up = acc[i, j + 1] + penalty
            left = acc[i + 1, j] + penalty
            if up < best:
                best = up
            if left < best:
                best = left
            acc[i + 1, j + 1] = np.sqrt(s) + best
    return acc


@njit(cache=True, nogil=True)
def dtw_warp(
    cycles: np.ndarray, reference: np.ndarray, penalty: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    """DTW of every cycle onto the reference and the warped cycles (:func:`ictus.learn.dtw.warp_to_reference`).

    Returns ``warped`` (C, m, d), the paths padded into (C, n + m - 1, 2) with their ``lengths`` (C,), and the
    path costs (C,).
    """
    n_c, n, d = cycles.shape
    m = reference.shape[0]
    warped = np.zeros((n_c, m, d))
    paths = np.zeros((n_c, n + m - 1, 2), dtype=np.int64)
    lengths = np.zeros(n_c, dtype=np.int64)
    cost = np.zeros(n_c)
    counts = np.zeros(m)
    for c in range(n_c):
        x = cycles[c]
        acc = dtw_cost(x, reference, penalty)
        cost[c] = acc[n, m]
        path = backtrack(acc, penalty)
        k = path.shape[0]
        lengths[c] = k
        paths[c, :k] = path
        counts[:] = 0.0
        w = warped[c]
        for s in range(k):
            i = path[s, 0]
            j = path[s, 1]
            for e in range(d):
                w[j, e] += x[i, e]
            counts[j] += 1.0
        for j in range(m):
            for e in range(d):
                w[j, e] /= counts[j]
    return warped, paths, lengths, cost
