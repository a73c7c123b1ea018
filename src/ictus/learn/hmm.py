"""Bakis (left-to-right) Gaussian HMM over equal-length cycles: Eq. 4 initialisation, Baum–Welch, Viterbi (§3.3).

All cycles have the same length, so forward–backward and Viterbi run on every cycle at once: a loop over the
time steps only, on (n_cycles, n_states) arrays. hmmlearn is the cross-check (tests) and an optional backend.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ictus._validate import as_float_array, positive_int
from ictus.errors import DataError, ParameterError
from ictus.learn.dpgmm import gaussian_log_density

__all__ = [
    "BaumWelchResult",
    "HMMParams",
    "bakis_transmat",
    "baum_welch",
    "default_covars_prior",
    "emission_log_prob",
    "forward_backward",
    "to_hmmlearn",
    "viterbi",
]

logger = logging.getLogger(__name__)
BACKENDS = ("numpy", "hmmlearn")


@dataclass(frozen=True, eq=False)
class HMMParams:
    """Parameters of a Gaussian HMM with full covariances.

    Parameters
    ----------
    startprob : array, shape (K,)
        Initial state distribution (``[1, 0, …, 0]`` for a Bakis model).
    transmat : array, shape (K, K)
        Row-stochastic transition matrix; zeros are structural and stay zero under Baum–Welch.
    means : array, shape (K, d)
    covars : array, shape (K, d, d)
    """

    startprob: np.ndarray
    transmat: np.ndarray
    means: np.ndarray
    covars: np.ndarray

    def __post_init__(self) -> None:
        k = np.asarray(self.startprob).shape[0]
        shapes = {
            "transmat": (k, k),
            "means": (k, np.asarray(self.means).shape[-1]),
            "covars": (k, np.asarray(self.means).shape[-1], np.asarray(self.means).shape[-1]),
        }
        for name, shape in shapes.items():
            arr = np.asarray(getattr(self, name), dtype=np.float64)
            if arr.shape != shape:
                raise DataError(f"HMM {name} must have shape {shape}, got {arr.shape}")
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "startprob", np.asarray(self.startprob, dtype=np.float64))

    @property
    def n_states(self) -> int:
        return int(self.startprob.size)


def bakis_transmat(durations: Any) -> np.ndarray:
    """Transition matrix of paper Eq. 4 from the segment durations of the best gesture.

    ``A[i, i] = (1 - 1/tau_i)/Z``, ``A[i, i+1] = (1/tau_i)/Z``, ``A[i, i+2] = (1/(4 tau_i))/Z``, every other entry
    0, ``Z`` normalising each row (entries past the last state are dropped). A row that would be all zero (the
    last state with ``tau = 1``) gets ``A[i, i] = 1``.

    Parameters
    ----------
    durations : array, shape (K,)
        tau_i in samples, each >= 1.

    Returns
    -------
    transmat : array, shape (K, K)

    Examples
    --------
    >>> bakis_transmat([2, 4, 5]).round(3).tolist()
    [[0.444, 0.444, 0.111], [0.0, 0.75, 0.25], [0.0, 0.0, 1.0]]
    """
    tau = as_float_array(durations, "durations", ndim=1)
    if (tau < 1).any():
        raise DataError(f"segment durations must be >= 1 sample, got {tau.tolist()}")
    k = tau.size
    a = np.zeros((k, k))
    idx = np.arange(k)
    a[idx, idx] = 1 - 1 / tau
    a[idx[:-1], idx[:-1] + 1] = 1 / tau[:-1]
    a[idx[:-2], idx[:-2] + 2] = 1 / (4 * tau[:-2])
    sums = a.sum(axis=1)
    a[sums == 0, sums == 0] = 1.0
    return a / a.sum(axis=1, keepdims=True)


def emission_log_prob(x: np.ndarray, params: HMMParams) -> np.ndarray:
    """``log N(x[c, t] | mu_k, Sigma_k)`` for every cycle, time and state, shape (n_cycles, T, K)."""
    return gaussian_log_density(x, params.means, params.covars)


_BLOCK = 8  # time steps between two normalisations of the scaled forward / backward variables
_BLOCK_FLOOR = 1e-60  # smallest normalisation factor accepted: the rest goes to the log-space pass
_NORM_FLOOR = 1e-280  # smallest per-sample posterior normaliser accepted (far above the subnormal 2.2e-308)


def _log_structural(p: np.ndarray) -> np.ndarray:
    """``log p`` with the structural zeros mapped to ``-inf`` explicitly (no divide-by-zero warning to silence)."""
    p = np.asarray(p, dtype=np.float64)
    return np.log(p, out=np.full(p.shape, -np.inf), where=p > 0)


class _Underflow(Exception):
    """The linear-domain recursion cannot be trusted for the whole batch (NaN or a sample no state can emit)."""


def forward_backward(
    log_b: np.ndarray, startprob: np.ndarray, transmat: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Forward–backward on all cycles at once (scaled; log-space fallback per cycle).

    The emissions are rescaled per sample by their largest density; the forward and backward variables are
    normalised every few steps (the likelihood is rebuilt from the forward factors), and state and transition
    posteriors per sample, so no factor can overflow. A cycle whose normalisation factors fall below a safe floor
    (its reachable states have emission log-densities hundreds of nats below an unreachable state's) is recomputed
    in log space (logsumexp recursions, as hmmlearn's ``implementation="log"``), alone.

    Parameters
    ----------
    log_b : array, shape (n_cycles, T, K)
        Emission log-densities.
    startprob : array, shape (K,)
    transmat : array, shape (K, K)

    Returns
    -------
    log_likelihood : array, shape (n_cycles,)
        ``log p(x_c)`` of every cycle.
    gamma : array, shape (n_cycles, T, K)
        State posteriors.
    xi_sum : array, shape (K, K)
        Expected transition counts summed over cycles and time.

    Raises
    ------
    DataError
        A cycle has zero probability under the model (no allowed state sequence).
    """
    try:
        log_likelihood, gamma, xi_sum, bad = _forward_backward_scaled(log_b, startprob, transmat)
    except _Underflow:
        return _forward_backward_log(log_b, startprob, transmat)
    if bad.any():
        ll_bad, gamma_bad, xi_bad = _forward_backward_log(log_b[bad], startprob, transmat)
        log_likelihood[bad] = ll_bad
        gamma[bad] = gamma_bad
        xi_sum = xi_sum + xi_bad
    return log_likelihood, gamma, xi_sum


def _transitions(transmat: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The non-zero entries of ``transmat`` as ``(src, dst, prob)``, sorted by source then destination."""
    src, dst = np.nonzero(transmat)
    return (
        src.astype(np.int64),
        dst.astype(np.int64),
        np.ascontiguousarray(transmat[src, dst], dtype=np.float64),
    )


def _forward_backward_scaled(
    log_b: np.ndarray, startprob: np.ndarray, transmat: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    # the compiled kernel (ictus.learn._kernels): the same scaled recursion per cycle, over the non-zero
    # transitions only; _forward_backward_scaled_numpy is the reference it is tested against
    from ictus.learn._kernels import forward_backward_scaled

    return forward_backward_scaled(
        np.ascontiguousarray(log_b, dtype=np.float64),
        np.asarray(startprob, dtype=np.float64),
        *_transitions(transmat),
        _KERNEL_FLOOR,
    )


_KERNEL_FLOOR = (
    1e-250  # smallest per-step normalisation factor of the compiled kernel (its scaling is per step)
)


def _forward_backward_scaled_numpy(
    log_b: np.ndarray, startprob: np.ndarray, transmat: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    # No divide/overflow/invalid warning can occur here and none is silenced (tested with np.errstate(..="raise")):
    # every exp() argument is <= 0 and every divisor is checked against a floor far above 0 (or replaced by 1 for
    # a cycle that failed the check: its values are then meaningless and it is marked bad, its contribution to
    # xi_sum is zeroed, and forward_backward redoes it in log space).
    n_cycles, n_t, k = log_b.shape
    shift = log_b.max(axis=2)  # per-sample rescaling keeps exp() in range; added back to the likelihood
    if not np.isfinite(shift).all():
        raise _Underflow  # a sample no state can emit (all -inf) or NaN: the log-space pass decides
    # (T, C, K), contiguous time slices; every exponent is <= 0
    b = np.subtract(log_b.transpose(1, 0, 2), shift.T[:, :, None], out=np.empty((n_t, n_cycles, k)))
    np.exp(b, out=b)
    ones = np.ones(k)
    bad = np.zeros(n_cycles, dtype=bool)
    # Normalised every _BLOCK steps only (a time step is then 2 numpy calls, not 5). Between normalisations the
    # forward sum cannot grow (A is row-stochastic, b <= 1) and the backward sum grows at most by the largest
    # column sum of A (<= K) per step, so requiring every normalisation factor to be >= _BLOCK_FLOOR keeps every
    # intermediate far from both overflow and the subnormal range; a cycle with a smaller factor is marked bad.
    alpha = np.empty_like(b)
    factor = np.ones((n_t, n_cycles))  # forward normalisation divisors (1 where none)
    np.multiply(startprob, b[0], out=alpha[0])
    for t in range(n_t):
        a = alpha[t]
        if t:
            np.matmul(alpha[t - 1], transmat, out=a)
            np.multiply(a, b[t], out=a)
        if t % _BLOCK == 0 or t == n_t - 1:
            f = np.matmul(a, ones, out=factor[t])
            low = f < _BLOCK_FLOOR
            if low.any():
                bad |= low
                f[low] = 1.0
            np.divide(a, f[:, None], out=a)
    beta = np.empty_like(b)
    beta[-1] = 1.0
    w = np.empty_like(b)  # w[t] = b[t] * beta[t], kept for the transition posteriors
    divisor = np.empty(n_cycles)
    transmat_t = transmat.T
    for t in range(n_t - 1, 0, -1):
        np.multiply(b[t], beta[t], out=w[t])
        nxt = beta[t - 1]
        np.matmul(w[t], transmat_t, out=nxt)
        if t % _BLOCK == 0:  # any positive per-sample factor cancels in the posteriors
            np.matmul(nxt, ones, out=divisor)
            low = divisor < _BLOCK_FLOOR
            if low.any():
                bad |= low
                divisor[low] = 1.0
            np.divide(nxt, divisor[:, None], out=nxt)
    log_likelihood = np.log(factor).sum(axis=0) + shift.sum(axis=1)
    gamma = np.multiply(alpha, beta)
    norm = gamma @ ones  # (T, C)
    low = norm < _NORM_FLOOR
    if low.any():
        bad |= low.any(axis=0)
        norm[low] = 1.0
    gamma /= norm[:, :, None]
    if bad.any():
        alpha[:, bad] = 0.0  # no transition counts from cycles that are redone in log space
    # xi_t(i, j) = alpha_t(i) A_ij b_{t+1}(j) beta_{t+1}(j) / Z_t; since alpha_{t+1} = (alpha_t A) * b_{t+1} /
    # factor_{t+1}, Z_t = sum_ij(...) = factor_{t+1} norm_{t+1} needs no extra product
    per_sample = (factor[1:] * norm[1:]).reshape(-1)
    a_prev = alpha[:-1].reshape(-1, k)
    xi_sum = transmat * ((a_prev / per_sample[:, None]).T @ w[1:].reshape(-1, k))
    return log_likelihood, gamma.transpose(1, 0, 2), xi_sum, bad


def _forward_backward_log(
    log_b: np.ndarray, startprob: np.ndarray, transmat: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    from scipy.special import logsumexp

    n_t = log_b.shape[1]
    log_a = _log_structural(transmat)
    log_pi = _log_structural(startprob)
    lb = log_b.transpose(1, 0, 2)  # (T, C, K)
    log_alpha = np.empty_like(lb)
    log_alpha[0] = log_pi + lb[0]
    for t in range(1, n_t):
        log_alpha[t] = logsumexp(log_alpha[t - 1][:, :, None] + log_a[None], axis=1) + lb[t]
    log_beta = np.empty_like(lb)
    log_beta[-1] = 0.0
    for t in range(n_t - 1, 0, -1):
        log_beta[t - 1] = logsumexp(log_a[None] + (lb[t] + log_beta[t])[:, None, :], axis=2)
    log_likelihood = logsumexp(log_alpha[-1], axis=1)
    if not np.isfinite(log_likelihood).all():
        raise DataError("a cycle has zero probability under the HMM (no allowed state sequence)")
    gamma = np.exp(log_alpha + log_beta - log_likelihood[None, :, None])
    log_xi = (
        log_alpha[:-1, :, :, None] + log_a[None, None] + (lb[1:] + log_beta[1:])[:, :, None, :]
    ) - log_likelihood[None, :, None, None]
    xi_sum = np.exp(log_xi).sum(axis=(0, 1))
    return log_likelihood, gamma.transpose(1, 0, 2), xi_sum


def default_covars_prior(x: np.ndarray, strength: float = 1e-2) -> np.ndarray:
    """Covariance regularisation: ``strength`` times the diagonal of every channel's variance, shape (d, d)."""
    flat = x.reshape(-1, x.shape[-1])
    return strength * np.diag(flat.var(axis=0))


#: cycles per block of the E-step and of Viterbi: memory stays bounded (~30 MB of (cycles, T, K) arrays for
#: 200 samples and 10 states) however long the take, and the time loop still runs over many cycles at once
CHUNK_CYCLES = 512


@dataclass
class _Stats:
    """Sufficient statistics of one E-step, accumulated over blocks of cycles."""

    post: np.ndarray  # (K,)
    obs: np.ndarray  # (K, d)
    obs_obs: np.ndarray  # (K, d, d)
    xi_sum: np.ndarray  # (K, K)

    @classmethod
    def zeros(cls, k: int, d: int) -> _Stats:
        return cls(np.zeros(k), np.zeros((k, d)), np.zeros((k, d, d)), np.zeros((k, k)))


def features(x: np.ndarray) -> np.ndarray:
    """``[x_i x_j (i <= j), x_i, 1]`` of every sample, shape (n, d (d + 1) / 2 + d + 1).

    A Gaussian log-density is linear in these (:func:`feature_weights`) and so are the E-step's sufficient
    statistics (the posterior-weighted sums of them), so Baum–Welch computes them once per fit and every E-step's
    emissions and statistics are one small matrix product each. Centre ``x`` first (the quadratic form is then
    expanded about the data's mean, which keeps the cancellation error ~1e-12 relative).
    """
    flat = x.reshape(-1, x.shape[-1])
    i, j = np.triu_indices(flat.shape[1])
    return np.concatenate([flat[:, i] * flat[:, j], flat, np.ones((flat.shape[0], 1))], axis=1)


def feature_weights(params: HMMParams) -> np.ndarray:
    """``W`` (F, K) with ``features(x) @ W = log N(x | mu_k, Sigma_k)`` (the same density as
    :func:`emission_log_prob`, expanded: ``-(x' P x - 2 mu' P x + mu' P mu + log|Sigma| + d log 2 pi) / 2``)."""
    means, covars = params.means, params.covars
    d = means.shape[1]
    try:
        chol = np.linalg.cholesky(covars)
    except np.linalg.LinAlgError:
        raise DataError(
            "a Gaussian covariance is not positive definite; increase the regularisation"
        ) from None
    inv_chol = np.linalg.inv(chol)
    prec = np.einsum("kji,kjl->kil", inv_chol, inv_chol)  # Sigma^-1 = L^-T L^-1
    pm = np.einsum("kij,kj->ki", prec, means)
    log_det = 2 * np.log(np.diagonal(chol, axis1=1, axis2=2)).sum(axis=1)
    i, j = np.triu_indices(d)
    quad = -0.5 * prec[:, i, j] * np.where(i == j, 1.0, 2.0)
    const = -0.5 * (np.einsum("ki,ki->k", pm, means) + log_det + d * np.log(2 * np.pi))
    return np.concatenate([quad, pm, const[:, None]], axis=1).T


def _stats_from_features(phi: np.ndarray, gamma: np.ndarray, d: int) -> tuple[np.ndarray, ...]:
    """Occupancies, first and second moments from ``gamma.T @ phi`` (the features' layout)."""
    m = gamma.reshape(-1, gamma.shape[-1]).T @ phi  # (K, F)
    k = m.shape[0]
    i, j = np.triu_indices(d)
    n_quad = i.size
    second = np.empty((k, d, d))
    second[:, i, j] = m[:, :n_quad]
    second[:, j, i] = m[:, :n_quad]
    return m[:, -1], m[:, n_quad : n_quad + d], second


def e_step(
    x: np.ndarray,
    params: HMMParams,
    *,
    chunk: int = CHUNK_CYCLES,
    phi: np.ndarray | None = None,
    offset: np.ndarray | None = None,
) -> tuple[np.ndarray, _Stats]:
    """Forward–backward over blocks of ``chunk`` cycles: every cycle's log-likelihood and the summed statistics.

    Emissions and statistics are matrix products with the :func:`features` of ``x - offset`` (``offset``: the
    mean of the first block unless given; any point near the data keeps the expansion accurate). ``phi``: those
    features already computed for all of ``x`` with that ``offset`` (Baum–Welch computes them once per fit).

    Returns
    -------
    cycle_log_likelihood : array, shape (n_cycles,)
    stats : the posterior occupancies, first and second moments (about the origin) and transition counts
        summed over cycles
    """
    n_cycles, n_t, d = x.shape
    k = params.n_states
    if offset is None:
        offset = x[:chunk].reshape(-1, d).mean(axis=0)
    centred = replace(params, means=params.means - offset)
    weights = feature_weights(centred)
    post = np.zeros(k)
    obs = np.zeros((k, d))
    obs_obs = np.zeros((k, d, d))
    xi_total = np.zeros((k, k))
    ll = np.empty(n_cycles)
    for lo in range(0, n_cycles, chunk):
        part = x[lo : lo + chunk]
        f = features(part - offset) if phi is None else phi[lo * n_t : (lo + part.shape[0]) * n_t]
        log_b = (f @ weights).reshape(part.shape[0], n_t, k)
        ll[lo : lo + chunk], gamma, xi_sum = forward_backward(log_b, params.startprob, params.transmat)
        p, o, oo = _stats_from_features(f, gamma, d)
        post += p
        obs += o
        obs_obs += oo
        xi_total += xi_sum
    # back from moments about the offset to moments about the origin
    shifted = np.einsum("kd,e->kde", obs, offset)
    obs_obs += shifted + shifted.transpose(0, 2, 1) + post[:, None, None] * np.outer(offset, offset)
    obs += post[:, None] * offset
    return ll, _Stats(post, obs, obs_obs, xi_total)


def cycle_log_likelihood(x: np.ndarray, params: HMMParams) -> np.ndarray:
    """``log p(x_c)`` of every cycle under the HMM, shape (n_cycles,), in blocks of cycles (bounded memory)."""
    x = as_float_array(x, "cycles", ndim=3)
    return e_step(x, params)[0]


def _m_step(stats: _Stats, params: HMMParams, covars_prior: np.ndarray) -> HMMParams:
    post, obs, obs_obs, xi_sum = stats.post, stats.obs, stats.obs_obs, stats.xi_sum
    live = post > 1e-10  # a state no sample visits keeps its previous emission
    means = params.means.copy()
    means[live] = obs[live] / post[live, None]
    c_n = obs_obs - np.einsum("kd,ke->kde", obs, means) - np.einsum("kd,ke->kde", means, obs)
    c_n += np.einsum("kd,ke->kde", means, means) * post[:, None, None]
    covars = params.covars.copy()
    covars[live] = (covars_prior + c_n[live]) / post[live, None, None]
    covars = 0.5 * (covars + covars.transpose(0, 2, 1))
    row = xi_sum.sum(axis=1, keepdims=True)
    transmat = np.where(row > 0, xi_sum / np.where(row > 0, row, 1.0), params.transmat)
    return replace(params, transmat=transmat, means=means, covars=covars)


def _log_prior(params: HMMParams, covars_prior: np.ndarray) -> float:
    # the M-step is the MAP estimate under p(Sigma) ∝ exp(-tr(Sigma^-1 P) / 2); EM never decreases loglik + this
    if not covars_prior.any():
        return 0.0
    inv = np.linalg.inv(params.covars)
    return float(-0.5 * np.einsum("kde,ed->", inv, covars_prior))


@dataclass(frozen=True, eq=False)
class BaumWelchResult:
    """Output of :func:`baum_welch`.

    Parameters
    ----------
    params : HMMParams
        Trained parameters.
    log_likelihood : array, shape (n_iter,)
        Total log-likelihood of all cycles before each M-step (the last entry is for the final parameters).
    objective : array, shape (n_iter,)
        ``log_likelihood`` plus the covariance log-prior: the quantity EM never decreases.
    cycle_log_likelihood : array, shape (n_cycles,)
        Log-likelihood of every cycle under the final parameters.
    converged : bool
    """

    params: HMMParams
    log_likelihood: np.ndarray
    objective: np.ndarray
    cycle_log_likelihood: np.ndarray
    converged: bool

    @property
    def n_iter(self) -> int:
        return int(self.log_likelihood.size - 1)


def baum_welch(
    x: np.ndarray,
    init: HMMParams,
    *,
    n_iter: int = 50,
    tol: float = 1e-3,
    covars_prior: float | np.ndarray | None = None,
    backend: str = "numpy",
    progress: Callable[[str, int, int], None] | None = None,
) -> BaumWelchResult:
    """Baum–Welch (EM) on all cycles with the start distribution fixed (paper §3.3, step 5).

    The transition zeros of ``init`` stay exactly zero (expected counts of a zero transition are zero).
    Covariances are regularised as ``Sigma_k = (P + S_k) / N_k`` (``S_k`` the posterior-weighted scatter,
    ``N_k`` the state occupancy), which cannot become singular as long as ``P`` is positive definite;
    this is hmmlearn's ``covars_prior`` rule with ``covars_weight=1``.

    Parameters
    ----------
    x : array, shape (n_cycles, T, d)
    init : HMMParams
    n_iter : int
        Maximum number of EM iterations.
    tol : float
        Stop when the objective gains less than ``tol`` nats per sample and iteration. On the simulator's
        models the default stops after a median of 14 iterations (4–50); running on to full convergence (1e-5)
        takes 30–250 iterations, moves the time vector by up to 90 ms and does not systematically change the
        learned shape's error, and 2e-4 … 1e-3 give the same error (``docs/method.md``).
    covars_prior : float or array (d, d), optional
        ``P``; default :func:`default_covars_prior` (1 % of each channel's variance on the diagonal).
        A scalar is added to every entry, as hmmlearn does.
    backend : {"numpy", "hmmlearn"}
        The vectorised implementation here (default), or hmmlearn 0.3 (slower; same result).
    progress : callable, optional

    Returns
    -------
    BaumWelchResult
    """
    x = as_float_array(x, "cycles", ndim=3)
    n_iter = positive_int(n_iter, "n_iter")
    if not isinstance(backend, str) or backend not in BACKENDS:
        raise ParameterError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if covars_prior is None:
        prior = default_covars_prior(x)
    else:
        prior = np.broadcast_to(np.asarray(covars_prior, dtype=np.float64), (x.shape[2], x.shape[2])).copy()
    from ictus.learn._threads import one_thread

    with one_thread("blas"):  # tiny matrices: threads cost more than they save
        if backend == "hmmlearn":
            return _baum_welch_hmmlearn(x, init, n_iter=n_iter, tol=tol, prior=prior)
        return _baum_welch_numpy(x, init, n_iter=n_iter, tol=tol, prior=prior, progress=progress)


def _baum_welch_numpy(
    x: np.ndarray,
    init: HMMParams,
    *,
    n_iter: int,
    tol: float,
    prior: np.ndarray,
    progress: Callable[[str, int, int], None] | None,
) -> BaumWelchResult:
    params = init
    n_samples = x.shape[0] * x.shape[1]
    history: list[float] = []
    objective: list[float] = []
    converged = False
    cycle_ll = np.zeros(x.shape[0])
    offset = x.reshape(-1, x.shape[2]).mean(axis=0)
    # the features of every sample once per fit (not per iteration), unless the set is archive-sized
    phi = features(x - offset) if x.shape[0] <= 2 * CHUNK_CYCLES else None
    for it in range(n_iter + 1):
        cycle_ll, stats = e_step(x, params, phi=phi, offset=offset)
        history.append(float(cycle_ll.sum()))
        objective.append(history[-1] + _log_prior(params, prior))
        if progress is not None:
            progress("Baum-Welch", it, n_iter)
        if it and objective[-1] - objective[-2] < tol * n_samples:
            converged = True
            break
        if it == n_iter:
            break
        params = _m_step(stats, params, prior)
    if not converged:
        logger.info("Baum-Welch did not converge in %d iterations", n_iter)
    return BaumWelchResult(
        params=params,
        log_likelihood=np.asarray(history),
        objective=np.asarray(objective),
        cycle_log_likelihood=cycle_ll,
        converged=converged,
    )


def to_hmmlearn(
    params: HMMParams,
    *,
    covars_prior: Any = 1e-2,
    n_iter: int = 10,
    tol: float = 1e-2,
    implementation: str = "scaling",
):
    """An hmmlearn ``GaussianHMM`` (full covariances) holding ``params``, set to keep them as the start of training."""
    from hmmlearn.hmm import GaussianHMM

    model = GaussianHMM(
        n_components=params.n_states,
        covariance_type="full",
        init_params="",
        params="tmc",
        covars_prior=covars_prior,
        n_iter=n_iter,
        tol=tol,
        implementation=implementation,
    )
    model.startprob_ = params.startprob.copy()
    model.transmat_ = params.transmat.copy()
    model.means_ = params.means.copy()
    model.covars_ = params.covars.copy()
    return model


def _baum_welch_hmmlearn(x: np.ndarray, init: HMMParams, *, n_iter: int, tol: float, prior: np.ndarray):
    import warnings

    n_cycles, n_t, d = x.shape
    model = to_hmmlearn(init, covars_prior=prior, n_iter=n_iter, tol=tol * n_cycles * n_t)
    flat = x.reshape(-1, d)
    lengths = [n_t] * n_cycles
    with warnings.catch_warnings():
        # the left-to-right zeros of the transition matrix are log(0) = -inf on purpose; nothing else is hidden
        warnings.filterwarnings(
            "ignore", message="divide by zero encountered in log", category=RuntimeWarning
        )
        model.fit(flat, lengths)
    params = HMMParams(
        startprob=model.startprob_, transmat=model.transmat_, means=model.means_, covars=model.covars_
    )
    history = np.asarray(model.monitor_.history, dtype=np.float64)
    cycle_ll, _, _ = forward_backward(emission_log_prob(x, params), params.startprob, params.transmat)
    return BaumWelchResult(
        params=params,
        log_likelihood=history,
        objective=history,
        cycle_log_likelihood=cycle_ll,
        converged=bool(model.monitor_.converged),
    )


def viterbi(x: np.ndarray, params: HMMParams) -> tuple[np.ndarray, np.ndarray]:
    """Most likely state path of every cycle (paper §3.3, step 6), all cycles at once.

    Parameters
    ----------
    x : array, shape (n_cycles, T, d)
    params : HMMParams

    Returns
    -------
    states : array of int, shape (n_cycles, T)
    log_prob : array, shape (n_cycles,)
        Log joint probability of every cycle with its best path.
    """
    x = as_float_array(x, "cycles", ndim=3)
    states = np.empty(x.shape[:2], dtype=np.int64)
    log_prob = np.empty(x.shape[0])
    for lo in range(0, x.shape[0], CHUNK_CYCLES):  # bounded memory: psi is (cycles, T, K) integers
        states[lo : lo + CHUNK_CYCLES], log_prob[lo : lo + CHUNK_CYCLES] = _viterbi(
            x[lo : lo + CHUNK_CYCLES], params
        )
    return states, log_prob


def _viterbi(x: np.ndarray, params: HMMParams) -> tuple[np.ndarray, np.ndarray]:
    # compiled per-cycle loop over the non-zero transitions (ictus.learn._kernels); _viterbi_numpy is its reference
    from ictus.learn._kernels import viterbi_sparse

    log_b = emission_log_prob(x, params)
    src, dst, prob = _transitions(params.transmat)
    return viterbi_sparse(log_b, _log_structural(params.startprob), src, dst, np.log(prob))


def _viterbi_numpy(x: np.ndarray, params: HMMParams) -> tuple[np.ndarray, np.ndarray]:
    log_b = emission_log_prob(x, params)
    n_cycles, n_t, k = log_b.shape
    log_a = _log_structural(params.transmat)
    log_pi = _log_structural(params.startprob)
    psi = np.empty((n_cycles, n_t, k), dtype=np.int32)
    delta = log_pi[None, :] + log_b[:, 0]
    for t in range(1, n_t):
        cand = delta[:, :, None] + log_a[None]  # (c, from, to)
        psi[:, t] = np.argmax(cand, axis=1)
        delta = np.take_along_axis(cand, psi[:, t, None, :], axis=1)[:, 0] + log_b[:, t]
    states = np.empty((n_cycles, n_t), dtype=np.int64)
    states[:, -1] = np.argmax(delta, axis=1)
    log_prob = delta[np.arange(n_cycles), states[:, -1]]
    rows = np.arange(n_cycles)
    for t in range(n_t - 1, 0, -1):
        states[:, t - 1] = psi[rows, t, states[:, t]]
    return states, log_prob
