"""Paper §3.6 alternative 2: Gaussian Mixture Regression of the signal on (circular) time.

A scikit-learn ``GaussianMixture`` models the joint density of time and signal; conditioning it on time gives the
regression (Calinon's GMR). Choice of scikit-learn over the ``gmr`` package, and the circular time input, are
argued with numbers in ``docs/benchmark.md``.
"""

from __future__ import annotations

from numbers import Integral, Real
from typing import Any, ClassVar

import numpy as np
from sklearn.utils._param_validation import Interval

from ictus._validate import as_float_array, check_random_state, seed_int
from ictus.baselines._base import dense_knots, spline_gesture
from ictus.data import Gestures
from ictus.errors import DataError, ParameterError
from ictus.learn.base import BaseGeneraliser, Progress


def time_features(phase: Any, *, periodic: bool) -> np.ndarray:
    """Regression input for bar phase(s) in [0, 1]: ``(cos 2πφ, sin 2πφ)`` if periodic, else ``φ``.

    The circular encoding makes the regression periodic by construction: phases 0 and 1 are the same input,
    so the GMR mean joins itself at the bar line and a Gaussian can straddle it.

    Returns
    -------
    array, shape (n, 2) if periodic else (n, 1)
    """
    phase = np.asarray(phase, dtype=np.float64).reshape(-1)
    if periodic:
        angle = 2.0 * np.pi * phase
        return np.column_stack([np.cos(angle), np.sin(angle)])
    return phase[:, None]


def gmr_condition(weights: Any, means: Any, covariances: Any, inputs: Any, *, n_inputs: int) -> np.ndarray:
    """Conditional mean of a Gaussian mixture given its first ``n_inputs`` coordinates (GMR).

    With input block :math:`I`, output block :math:`O` and components :math:`k`,

    .. math::
        h_k(q) = \\frac{\\pi_k \\mathcal N(q \\mid \\mu_{k,I}, \\Sigma_{k,II})}
                       {\\sum_l \\pi_l \\mathcal N(q \\mid \\mu_{l,I}, \\Sigma_{l,II})}, \\qquad
        \\hat y(q) = \\sum_k h_k(q) \\left[\\mu_{k,O} + \\Sigma_{k,OI} \\Sigma_{k,II}^{-1} (q - \\mu_{k,I})\\right]

    Parameters
    ----------
    weights : array, shape (n_components,)
    means : array, shape (n_components, n_features)
    covariances : array, shape (n_components, n_features, n_features)
        Full covariances.
    inputs : array, shape (n_queries, n_inputs)
    n_inputs : int
        Size of the input block (the first coordinates).

    Returns
    -------
    array, shape (n_queries, n_features - n_inputs)

    Examples
    --------
    >>> cov = np.array([[[1.0, 0.5], [0.5, 1.0]]])
    >>> gmr_condition([1.0], [[0.0, 1.0]], cov, [[2.0]], n_inputs=1).tolist()
    [[2.0]]
    """
    w = as_float_array(weights, "weights", ndim=1)
    mu = as_float_array(means, "means", ndim=2)
    cov = as_float_array(covariances, "covariances", ndim=3)
    q = as_float_array(inputs, "inputs", ndim=2)
    k, d = mu.shape
    if w.shape != (k,) or cov.shape != (k, d, d) or not 0 < n_inputs < d or q.shape[1] != n_inputs:
        raise DataError(
            f"inconsistent GMR shapes: weights {w.shape}, means {mu.shape}, covariances {cov.shape}, "
            f"inputs {q.shape}, n_inputs {n_inputs}"
        )
    i, o = slice(0, n_inputs), slice(n_inputs, d)
    s_ii = cov[:, i, i]
    s_oi = cov[:, o, i]
    chol = np.linalg.cholesky(s_ii)  # (k, di, di)
    diff = q[None, :, :] - mu[:, None, i]  # (k, n, di)
    # z = L^{-1} diff, so diff' S^{-1} diff = |z|^2
    z = np.linalg.solve(chol[:, None], diff[..., None])[..., 0]  # (k, n, di)
    log_det = 2.0 * np.log(np.diagonal(chol, axis1=1, axis2=2)).sum(axis=1)  # (k,)
    log_p = (
        np.log(np.maximum(w, 1e-300))[:, None]
        - 0.5 * (z**2).sum(axis=-1)
        - 0.5 * log_det[:, None]
        - 0.5 * n_inputs * np.log(2 * np.pi)
    )  # (k, n)
    log_p -= log_p.max(axis=0, keepdims=True)
    h = np.exp(log_p)
    h /= h.sum(axis=0, keepdims=True)
    # S_OI S_II^{-1} diff = S_OI L^{-T} z
    gain = np.linalg.solve(np.swapaxes(chol, 1, 2)[:, None], z[..., None])[..., 0]  # (k, n, di) = S^{-1} diff
    cond = mu[:, None, o] + np.einsum("koi,kni->kno", s_oi, gain)  # (k, n, do)
    return np.einsum("kn,kno->no", h, cond)


class GMRGeneraliser(BaseGeneraliser):
    """Gaussian Mixture Regression of the 4-D signal on time (paper §3.6, refs [27, 28]).

    A full-covariance ``sklearn.mixture.GaussianMixture`` with ``n_components`` components is fitted to the
    joint samples ``[time features, X[m, n]]`` of every cycle (no alignment); the generalised gesture is the
    conditional mean :func:`gmr_condition` at every sample time, as a dense cubic spline (a knot every other
    sample). The time input is circular (``cos``, ``sin`` of the phase) when ``periodic``, linear otherwise.

    Parameters
    ----------
    n_components : int or None
        Mixture size. The paper sets it to the number of components the DPGMM found: ``None`` (default) fits
        :func:`ictus.learn.dpgmm.fit_dpgmm` to the samples first and takes its effective count; the benchmark
        passes the count of the key-point learner's own DPGMM instead.
    periodic : bool
        Circular time and periodic spline (default) or linear time and open spline.
    reg_covar : float
        Added to the covariance diagonals (scikit-learn's regularisation).
    random_state : int, Generator or None
        Seeds the k-means initialisation.

    Attributes
    ----------
    mixture_ : sklearn.mixture.GaussianMixture
    mean_ : array, shape (n_samples, n_dims)
        The regression at the sample times.
    gesture_ : GeneralisedGesture
        ``method="gmr"``.
    fit_seconds_ : float
    """

    method = "gmr"
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "n_components": [Interval(Integral, 1, None, closed="left"), None],
        "periodic": ["boolean"],
        "reg_covar": [Interval(Real, 0, None, closed="left")],
        "random_state": [Interval(Integral, 0, None, closed="left"), np.random.Generator, None],
    }

    def __init__(
        self,
        *,
        n_components: int | None = None,
        periodic: bool = True,
        reg_covar: float = 1e-6,
        random_state: Any = 0,
    ) -> None:
        self.n_components = n_components
        self.periodic = periodic
        self.reg_covar = reg_covar
        self.random_state = random_state

    def _fit(self, gestures: Gestures, progress: Progress) -> None:
        """Fit the mixture to all samples of ``gestures`` and regress the signal at the bar's sample times."""
        from sklearn.mixture import GaussianMixture

        rng = check_random_state(self.random_state)
        n_cycles, n_samples, n_dims = gestures.shape
        k = self.n_components
        if k is None:
            from ictus.learn.dpgmm import fit_dpgmm

            k = fit_dpgmm(gestures.data.reshape(-1, n_dims), random_state=seed_int(rng)).n_components
        if isinstance(k, bool) or not isinstance(k, int | np.integer) or k < 1:
            raise ParameterError(f"n_components must be a positive integer or None, got {k!r}")
        if k > n_cycles * n_samples // (n_dims + 3):
            raise ParameterError(
                f"n_components={k} is too many for {n_cycles * n_samples} samples; use fewer components"
            )
        periodic = bool(self.periodic)
        if periodic:
            phase = gestures.t / gestures.bar_duration
        else:
            phase = (gestures.t - gestures.t[0]) / (gestures.t[-1] - gestures.t[0])
        feats = time_features(phase, periodic=periodic)
        joint = np.concatenate(
            [np.broadcast_to(feats, (n_cycles, *feats.shape)), gestures.data], axis=-1
        ).reshape(n_cycles * n_samples, -1)
        import warnings

        from sklearn.exceptions import ConvergenceWarning as SkConvergenceWarning

        from ictus.learn.dpgmm import warn_convergence_once

        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", SkConvergenceWarning)
            self.mixture_ = GaussianMixture(
                n_components=int(k),
                covariance_type="full",
                reg_covar=self.reg_covar,
                random_state=seed_int(rng),
            ).fit(joint)
        if any(issubclass(w.category, SkConvergenceWarning) for w in caught):
            # scikit-learn's warning once per fit is noise in a benchmark; ictus's own is shown once per process
            warn_convergence_once(
                "GMR: the Gaussian mixture did not converge in 100 EM iterations; using the last estimate"
            )
        for w in caught:
            if not issubclass(w.category, SkConvergenceWarning):
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        self.mean_ = gmr_condition(
            self.mixture_.weights_,
            self.mixture_.means_,
            self.mixture_.covariances_,
            feats,
            n_inputs=feats.shape[1],
        )
        self.gesture_ = spline_gesture(
            gestures,
            self.mean_,
            dense_knots(gestures.t),
            periodic=periodic,
            method=self.method,
            metadata={
                "n_components": int(k),
                "n_cycles": n_cycles,
                "time_input": "circular" if periodic else "linear",
            },
        )
