"""Dirichlet-process Gaussian mixture of all samples, the best gesture (Eq. 3) and its segments (paper §3.3).

The segments of the best gesture (runs of one winning component) give the HMM its number of states and its
initial durations and emissions.
"""

from __future__ import annotations

import logging
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from ictus._validate import as_float_array, check_random_state, positive_int, seed_int
from ictus.errors import ConvergenceWarning, DataError, ParameterError

__all__ = [
    "Mixture",
    "Segments",
    "best_gesture",
    "fit_dpgmm",
    "gaussian_log_density",
    "merge_flicker",
    "segments_of",
]

logger = logging.getLogger(__name__)
_WARNED: set[str] = set()  # texts already warned in this process


def warn_convergence_once(message: str) -> None:
    """An ictus :class:`ConvergenceWarning`, the first time only in this process (later ones are logged at INFO).

    Python's own "default" filter cannot do this here: every fit enters ``warnings.catch_warnings`` (to mute
    scikit-learn's warning), which resets the per-location registry that filter relies on.
    """
    if message in _WARNED:
        logger.info(message)
        return
    _WARNED.add(message)
    warnings.warn(message, ConvergenceWarning, stacklevel=3)


_ROWS = 1 << 15  # samples per block of gaussian_log_density


def gaussian_log_density(x: np.ndarray, means: np.ndarray, covariances: np.ndarray) -> np.ndarray:
    """Log density of every sample under every full-covariance Gaussian.

    Parameters
    ----------
    x : array, shape (..., d)
    means : array, shape (K, d)
    covariances : array, shape (K, d, d)
        Symmetric positive definite.

    Returns
    -------
    log_density : array, shape (..., K)

    Raises
    ------
    DataError
        A covariance is not positive definite.
    """
    x = np.asarray(x, dtype=np.float64)
    d = means.shape[1]
    try:
        chol = np.linalg.cholesky(covariances)  # (K, d, d) lower
    except np.linalg.LinAlgError:
        raise DataError(
            "a Gaussian covariance is not positive definite; increase the regularisation"
        ) from None
    flat = x.reshape(-1, d)
    inv_chol = np.linalg.inv(chol)  # (K, d, d); z_k = L_k^-1 (x - mu_k)
    k = means.shape[0]
    proj = inv_chol.transpose(2, 0, 1).reshape(d, k * d)
    shift = np.einsum("kij,kj->ki", inv_chol, means).reshape(-1)
    summer = np.repeat(np.eye(k), d, axis=0)
    log_det = 2 * np.log(np.diagonal(chol, axis1=1, axis2=2)).sum(axis=1)  # (K,)
    const = log_det + d * np.log(2 * np.pi)
    maha = np.empty((flat.shape[0], k))
    # in blocks of rows, so the (rows, K d) intermediate stays small however many cycles come in (10,000 bars:
    # 2 M samples would make it 640 MB)
    for lo in range(0, flat.shape[0], _ROWS):
        # one (n, d) @ (d, K d) product instead of K small batched ones
        z = flat[lo : lo + _ROWS] @ proj
        z -= shift
        np.square(z, out=z)
        out = maha[lo : lo + _ROWS]
        np.matmul(z, summer, out=out)  # sum over d as a BLAS product
        out += const
        out *= -0.5
    return maha.reshape(*x.shape[:-1], k)


@dataclass(frozen=True, eq=False)
class Mixture:
    """The effective components of a fitted DPGMM, in the units of the data.

    Parameters
    ----------
    weights : array, shape (K,)
        Mixing weights of the effective components, renormalised to sum to 1.
    means : array, shape (K, d)
    covariances : array, shape (K, d, d)
    n_iter : int
        Variational iterations used.
    converged : bool
        Whether the variational bound converged within ``max_iter``.
    raw_weights : array, shape (max_components,)
        All weights of the truncated Dirichlet process (most are negligible).
    estimator : object
        The fitted ``sklearn.mixture.BayesianGaussianMixture`` (on standardised samples), for inspection.
    """

    weights: np.ndarray
    means: np.ndarray
    covariances: np.ndarray
    n_iter: int
    converged: bool
    raw_weights: np.ndarray
    estimator: Any = None

    @property
    def n_components(self) -> int:
        """Number of effective components K."""
        return int(self.weights.size)

    def log_prob(self, x: np.ndarray) -> np.ndarray:
        """``log pi_k + log N(x | mu_k, Sigma_k)`` for every sample and component, shape ``x.shape[:-1] + (K,)``."""
        return gaussian_log_density(x, self.means, self.covariances) + np.log(self.weights)

    def score_samples(self, x: np.ndarray) -> np.ndarray:
        """Log-likelihood of every sample under the mixture (paper Eq. 2), shape ``x.shape[:-1]``."""
        lp = self.log_prob(x)
        top = lp.max(axis=-1, keepdims=True)  # finite: every component has a positive weight
        return (top + np.log(np.exp(lp - top).sum(axis=-1, keepdims=True)))[..., 0]

    def predict(self, x: np.ndarray) -> np.ndarray:
        """Index of the winning component of every sample, shape ``x.shape[:-1]``."""
        return np.argmax(self.log_prob(x), axis=-1)


def fit_dpgmm(
    samples: np.ndarray,
    *,
    max_components: int = 10,
    weight_concentration_prior: float | None = None,
    weight_threshold: float = 0.01,
    max_samples: int | None = 2000,
    max_iter: int = 100,
    tol: float = 3e-3,
    reg_covar: float = 1e-6,
    init_params: str = "k-means++",
    random_state: Any = None,
) -> Mixture:
    """Fit a Dirichlet-process Gaussian mixture to all samples (paper §3.3, step 1).

    scikit-learn's ``BayesianGaussianMixture`` with ``weight_concentration_prior_type='dirichlet_process'``,
    full covariances and k-means++ initialisation, on samples standardised per channel (z-scores, so that
    positions in metres and velocities in m/s weigh alike); the result is mapped back to data units.

    Parameters
    ----------
    samples : array, shape (n_samples, d)
        Every sample of every cycle.
    max_components : int
        Truncation level of the Dirichlet process (upper bound on K). On continuous conducting trajectories
        the mixture tiles the path, so K usually reaches this bound: it is the main knob on the number of
        HMM states.
    weight_concentration_prior : float, optional
        Dirichlet-process concentration; ``None`` = scikit-learn's ``1 / max_components``.
    weight_threshold : float
        Components with weight below this are negligible and dropped (the rest are renormalised).
    max_samples : int or None
        Fit on at most this many samples, a seeded random subset of the whole set (the 100 Hz samples are
        strongly correlated, so this costs little accuracy and divides the time); ``None`` = all. Until issue 14
        this was a regular stride, which on 1000 cycles of 200 samples (stride 100) kept only two phases of the bar.
    max_iter : int
        Maximum variational iterations.
    tol : float
        Stop when the variational lower bound gains less than ``tol`` nats **per sample** (scikit-learn's
        ``tol`` is on the total bound, so it is given ``tol * n_fit_samples``). The mixture only initialises
        the HMM, which Baum–Welch then refines: on the five simulated models (2 subjects × 3 seeds) the default
        3e-3 takes a median of 11 iterations instead of 47 with 1e-4 and leaves the learned shape's error
        unchanged (``docs/method.md``).
    reg_covar : float
        Added to the covariance diagonals, in standardised units (scikit-learn's).
    init_params : {"k-means++", "random_from_data", "kmeans", "random"}
        scikit-learn's initialisation of the responsibilities (``docs/method.md`` compares them).
    random_state : None, int or numpy Generator

    Returns
    -------
    Mixture

    Raises
    ------
    DataError
        NaN, fewer samples than components, or a channel with zero variance (a constant signal).
    ParameterError
        Out-of-range hyper-parameters.

    Warns
    -----
    ConvergenceWarning
        The bound had not converged after ``max_iter`` iterations (the last estimate is used). Never seen on the
        simulated models or the LASA folds with the defaults; shown once per process (later ones are
        only logged at INFO).
    """
    from sklearn.exceptions import ConvergenceWarning as SkConvergenceWarning
    from sklearn.mixture import BayesianGaussianMixture

    x = as_float_array(samples, "samples", ndim=2)
    k_max = positive_int(max_components, "max_components")
    if not 0 <= weight_threshold < 1:
        raise ParameterError(f"weight_threshold must be in [0, 1), got {weight_threshold!r}")
    if x.shape[0] < 2 * k_max:
        raise DataError(f"need at least {2 * k_max} samples for {k_max} components, got {x.shape[0]}")
    offset = x.mean(axis=0)
    scale = x.std(axis=0)
    flat = scale <= 1e-12 * max(1.0, float(np.abs(x).max()))
    if flat.any():
        raise DataError(
            f"channel(s) {np.flatnonzero(flat).tolist()} are constant: a constant signal has no gesture to learn"
        )
    rng = check_random_state(random_state)
    seed = seed_int(rng)
    if max_samples is not None and x.shape[0] > positive_int(max_samples, "max_samples", minimum=2 * k_max):
        # a seeded random subset, not a regular stride: a stride that divides the samples per cycle (100 for 1000
        # cycles of 200 samples) would show the mixture only the same few phases of every bar
        pick = np.sort(np.random.default_rng(seed).choice(x.shape[0], size=int(max_samples), replace=False))
    else:
        pick = slice(None)
    z_fit = (x[pick] - offset) / scale  # standardise only what is fitted (no copy of a 10,000-bar take)
    # The Wishart prior's scale is the data covariance; on noise-free data it can be singular (a pure ellipse has
    # velocities that are a linear function of the positions), and a component with almost no responsibility
    # then gets that singular matrix as its covariance (scikit-learn's "ill-defined empirical covariance"
    # ValueError). Regularising the prior by reg_covar (standardised units, i.e. relative to each channel's
    # scale) keeps every component positive definite and changes nothing measurable on noisy data.
    cov_prior = np.atleast_2d(np.cov(z_fit, rowvar=False)) + reg_covar * np.eye(z_fit.shape[1])
    from ictus.learn._threads import one_thread

    model = None
    for reg in (reg_covar, *(r for r in (1e-4, 1e-2) if r > reg_covar)):
        model = BayesianGaussianMixture(
            n_components=k_max,
            covariance_type="full",
            weight_concentration_prior_type="dirichlet_process",
            weight_concentration_prior=weight_concentration_prior,
            covariance_prior=cov_prior + (reg - reg_covar) * np.eye(z_fit.shape[1]),
            init_params=init_params,
            max_iter=max_iter,
            tol=tol * z_fit.shape[0],
            reg_covar=reg,
            random_state=seed,
        )
        # one thread (BLAS and OpenMP): the 4x4 triangular solves of every iteration are 8x slower with OpenBLAS
        # threading on this shared 2-core machine, and k-means initialisation would use OpenMP
        with warnings.catch_warnings(), one_thread():
            # replaced by ictus's own ConvergenceWarning below (one line, once per process), not lost
            warnings.simplefilter("ignore", SkConvergenceWarning)
            try:
                model.fit(z_fit)
                break
            except ValueError as exc:  # scikit-learn's covariance collapse
                logger.info(
                    "DPGMM failed with reg_covar=%g (%s); retrying with more regularisation", reg, exc
                )
                model = None
    if model is None:
        raise DataError(
            f"the DPGMM's covariances collapsed even with reg_covar=1e-2 ({x.shape[0]} samples, "
            f"max_components={k_max}): the samples lie on very few distinct points; lower max_components "
            "or pass n_states"
        )
    if not model.converged_:
        logger.info(
            "DPGMM did not converge in %d iterations (tol=%g nats per sample); using the last estimate",
            max_iter,
            tol,
        )
        warn_convergence_once(
            "the DPGMM did not converge within max_iter; the last estimate is used "
            "(raise max_iter or tol of fit_dpgmm)"
        )
    keep = np.flatnonzero(model.weights_ >= weight_threshold)
    if keep.size == 0:
        keep = np.array([int(np.argmax(model.weights_))])
    keep = keep[np.argsort(-model.weights_[keep])]
    weights = model.weights_[keep] / model.weights_[keep].sum()
    means = model.means_[keep] * scale + offset
    covariances = model.covariances_[keep] * np.outer(scale, scale)
    logger.debug("DPGMM: %d effective components of %d after %d iterations", keep.size, k_max, model.n_iter_)
    return Mixture(
        weights=weights,
        means=means,
        covariances=covariances,
        n_iter=int(model.n_iter_),
        converged=bool(model.converged_),
        raw_weights=model.weights_.copy(),
        estimator=model,
    )


def best_gesture(cycles: np.ndarray, mixture: Mixture) -> tuple[int, np.ndarray]:
    """The cycle with the highest summed log-likelihood under the mixture (paper Eq. 3).

    ``m* = argmax_m sum_n log sum_k pi_k N(x[m, n] | mu_k, Sigma_k)``.

    Parameters
    ----------
    cycles : array, shape (n_cycles, n_samples, d)
    mixture : Mixture

    Returns
    -------
    index : int
        m*.
    scores : array, shape (n_cycles,)
        Summed log-likelihood of every cycle.
    """
    cycles = as_float_array(cycles, "cycles", ndim=3)
    step = max(1, _ROWS // cycles.shape[1])  # cycles per block: no (n_cycles, n_samples, K) array at once
    scores = np.concatenate(
        [mixture.score_samples(cycles[c : c + step]).sum(axis=1) for c in range(0, cycles.shape[0], step)]
    )
    return int(np.argmax(scores)), scores


@dataclass(frozen=True, eq=False)
class Segments:
    """Runs of consecutive samples with the same winning component.

    Parameters
    ----------
    labels : array of int, shape (n_segments,)
        Component of every run.
    starts : array of int, shape (n_segments,)
        First sample of every run.
    lengths : array of int, shape (n_segments,)
        Duration of every run in samples (tau_i of Eq. 4).
    """

    labels: np.ndarray
    starts: np.ndarray
    lengths: np.ndarray

    @property
    def n_segments(self) -> int:
        return int(self.labels.size)


def segments_of(labels: np.ndarray) -> Segments:
    """Split a label sequence (n,) into runs; the bar is not wrapped (first and last run stay apart)."""
    labels = np.asarray(labels)
    if labels.ndim != 1 or labels.size == 0:
        raise DataError(f"labels must be a non-empty 1-D array, got shape {labels.shape}")
    change = np.flatnonzero(np.diff(labels)) + 1
    starts = np.r_[0, change]
    lengths = np.diff(np.r_[starts, labels.size])
    return Segments(labels=labels[starts].astype(np.int64), starts=starts, lengths=lengths)


def merge_flicker(labels: np.ndarray, log_prob: np.ndarray, *, min_length: int = 3) -> np.ndarray:
    """Remove runs shorter than ``min_length`` samples (one-sample "flicker" between two components).

    Rule: while a run shorter than ``min_length`` exists (and more than one run is left), take the shortest
    (the earliest on ties) and give its samples to the neighbouring run (previous or next) whose component
    has the higher summed ``log_prob`` over those samples; neighbours with the same label then join.

    Parameters
    ----------
    labels : array of int, shape (n,)
        Winning component of every sample.
    log_prob : array, shape (n, K)
        Per-sample, per-component log weight + log density (:meth:`Mixture.log_prob`).
    min_length : int
        Shortest run kept, in samples.

    Returns
    -------
    labels : array of int, shape (n,)
    """
    labels = np.array(labels, dtype=np.int64, copy=True)
    min_length = positive_int(min_length, "min_length")
    while True:
        seg = segments_of(labels)
        if seg.n_segments <= 1 or seg.lengths.min() >= min_length:
            return labels
        i = int(np.argmin(seg.lengths))
        lo, hi = seg.starts[i], seg.starts[i] + seg.lengths[i]
        candidates = [seg.labels[j] for j in (i - 1, i + 1) if 0 <= j < seg.n_segments]
        scores = [log_prob[lo:hi, c].sum() for c in candidates]
        labels[lo:hi] = candidates[int(np.argmax(scores))]
