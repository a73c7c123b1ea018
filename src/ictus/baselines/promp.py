"""Probabilistic movement primitive (Paraschos et al. 2013) learned from all cycles, with bar phase as its phase.

Basis functions as in movement_primitives 0.9 (``ProMP._rbfs_1d_sequence``: normalised Gaussians, centres evenly
spread, width from an overlap of 0.7); periodic ones wrap the phase so that the bar line joins itself.
"""

from __future__ import annotations

from numbers import Integral, Real
from typing import Any, ClassVar

import numpy as np
from sklearn.utils._param_validation import Interval

from ictus._validate import as_float_array
from ictus.baselines._base import dense_knots, spline_gesture
from ictus.data import Gestures
from ictus.errors import ParameterError
from ictus.learn.base import BaseGeneraliser, Progress

__all__ = ["ProMPGeneraliser", "promp_basis", "promp_weights"]

DEFAULT_N_BASIS = 20
OVERLAP = 0.7  # movement_primitives' default: neighbouring basis functions cross at 0.7 of their peak


def promp_basis(phase: Any, n_basis: int, *, periodic: bool, overlap: float = OVERLAP) -> np.ndarray:
    """Normalised Gaussian basis functions of the phase, shape (n_phases, n_basis).

    .. math::
        \\psi_i(\\phi) = \\frac{\\exp(-d(\\phi, c_i)^2 / 2h)}{\\sum_j \\exp(-d(\\phi, c_j)^2 / 2h)}, \\qquad
        h = \\frac{-1}{8 n^2 \\ln(\\mathrm{overlap})}

    Open: centres :math:`c_i = i / (n - 1)` and :math:`d(\\phi, c) = \\phi - c` on :math:`\\phi \\in [0, 1]`
    (movement_primitives' ``ProMP``). Periodic: centres :math:`c_i = i / n` and the wrapped distance
    :math:`d = ((\\phi - c + 1/2) \\bmod 1) - 1/2`, so that :math:`\\psi_i(0) = \\psi_i(1)`.
    """
    phi = as_float_array(phase, "phase", ndim=1)
    if periodic:
        centres = np.arange(n_basis) / n_basis
        diff = (phi[:, None] - centres[None, :] + 0.5) % 1.0 - 0.5
    else:
        centres = np.linspace(0.0, 1.0, n_basis)
        diff = phi[:, None] - centres[None, :]
    h = -1.0 / (8.0 * n_basis**2 * np.log(overlap))
    act = np.exp(-(diff**2) / (2.0 * h))
    return act / act.sum(axis=1, keepdims=True)


def promp_weights(basis: np.ndarray, cycles: np.ndarray, *, ridge: float = 1e-12) -> np.ndarray:
    """Ridge-regression weights of every cycle and channel (movement_primitives' ``ProMP.weights``).

    ``w_m = (Φᵀ Φ + λ I)⁻¹ Φᵀ y_m`` for every cycle :math:`m` and channel.

    Returns
    -------
    array, shape (n_cycles, n_basis, n_dims)
    """
    gram = basis.T @ basis + ridge * np.eye(basis.shape[1])
    rhs = np.einsum("nb,cnd->cbd", basis, cycles)
    return np.linalg.solve(gram[None], rhs)


class ProMPGeneraliser(BaseGeneraliser):
    """A ProMP over the bar phase: a Gaussian over basis-function weights, learned from every cycle.

    Every cycle's weights are fitted by ridge regression on the basis (:func:`promp_weights`); the weight
    distribution is their sample mean and covariance (per channel, across basis functions), the generalised
    gesture the mean trajectory ``Φ μ_w`` (as a dense spline, like the other baselines), and ``variance_`` the
    trajectory variance ``diag(Φ Σ_w Φᵀ)`` per sample and channel. Like the mean and GMR, the cycles are not
    aligned: the ProMP's phase is the bar phase, so timing variation between bars becomes spread.

    Parameters
    ----------
    n_basis : int
        Basis functions per channel (default 20; the benchmark gives it the key-point spline's coefficient count).
    periodic : bool
        Wrapped (periodic) basis and spline, or open ones (LASA).
    ridge : float
        Ridge term λ of the per-cycle regression (movement_primitives' default 1e-12).

    Attributes
    ----------
    weights_ : array, shape (n_cycles, n_basis, n_dims)
    weight_mean_ : array, shape (n_basis, n_dims)
    weight_cov_ : array, shape (n_dims, n_basis, n_basis)
    mean_ : array, shape (n_samples, n_dims)
        ``Φ μ_w`` at the sample times.
    variance_ : array, shape (n_samples, n_dims)
    gesture_ : GeneralisedGesture
        ``method="promp"``.
    """

    method = "promp"
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "n_basis": [Interval(Integral, 2, None, closed="left")],
        "periodic": ["boolean"],
        "ridge": [Interval(Real, 0, None, closed="left")],
    }

    def __init__(
        self, *, n_basis: int = DEFAULT_N_BASIS, periodic: bool = True, ridge: float = 1e-12
    ) -> None:
        self.n_basis = n_basis
        self.periodic = periodic
        self.ridge = ridge

    def _fit(self, gestures: Gestures, progress: Progress) -> None:
        periodic = bool(self.periodic)
        n = int(self.n_basis)
        if n > gestures.n_samples // 2:
            raise ParameterError(f"n_basis={n} is too many for {gestures.n_samples} samples per cycle")
        phase = _phase(gestures, periodic)
        basis = promp_basis(phase, n, periodic=periodic)
        data = np.asarray(gestures.data)
        self.weights_ = promp_weights(basis, data, ridge=float(self.ridge))
        self.weight_mean_ = self.weights_.mean(axis=0)
        centred = self.weights_ - self.weight_mean_
        ddof = 1 if data.shape[0] > 1 else 0
        self.weight_cov_ = np.einsum("cbd,ced->dbe", centred, centred) / (data.shape[0] - ddof)
        self.mean_ = basis @ self.weight_mean_
        self.variance_ = np.einsum("nb,dbe,ne->nd", basis, self.weight_cov_, basis)
        self.gesture_ = spline_gesture(
            gestures,
            self.mean_,
            dense_knots(gestures.t),
            periodic=periodic,
            method=self.method,
            metadata={
                "n_basis": n,
                "n_cycles": gestures.n_cycles,
                "phase": "bar" if periodic else "movement",
            },
        )


def _phase(gestures: Gestures, periodic: bool) -> np.ndarray:
    if periodic:
        return (gestures.t - gestures.t[0]) / gestures.bar_duration
    return (gestures.t - gestures.t[0]) / (gestures.t[-1] - gestures.t[0])
