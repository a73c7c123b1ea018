"""ProMP baseline: movement_primitives' basis, per-cycle ridge weights, mean and variance of the trajectory."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.baselines import ProMPGeneraliser, promp_basis, promp_weights
from ictus.errors import ParameterError
from ictus.learn.generaliser import as_gestures


def test_open_basis_is_movement_primitives_formula():
    # movement_primitives 0.9 ProMP._rbfs_1d_sequence, written out: centres linspace(0, 1, n), overlap 0.7
    n, t = 10, np.linspace(0, 1, 50)
    h = -1.0 / (8.0 * n**2 * np.log(0.7))
    act = np.exp(-((t[None, :] - np.linspace(0, 1, n)[:, None]) ** 2) / (2.0 * h))
    np.testing.assert_allclose(promp_basis(t, n, periodic=False), (act / act.sum(axis=0)).T, rtol=1e-12)


def test_periodic_basis_wraps_and_sums_to_one():
    phi = np.linspace(0, 1, 101)
    b = promp_basis(phi, 12, periodic=True)
    np.testing.assert_allclose(b.sum(axis=1), 1.0)
    np.testing.assert_allclose(b[0], b[-1], atol=1e-12)


def test_weights_reproduce_a_trajectory_in_the_span():
    phi = np.arange(200) / 200
    basis = promp_basis(phi, 15, periodic=True)
    w = np.random.default_rng(0).normal(size=(3, 15, 4))
    cycles = np.einsum("nb,cbd->cnd", basis, w)
    np.testing.assert_allclose(promp_weights(basis, cycles), w, atol=1e-6)


def test_mean_and_variance_of_cycles():
    n = 200
    a = 2 * np.pi * np.arange(n) / n
    one = np.column_stack([np.sin(a), np.cos(a), np.cos(a), -np.sin(a)]) * 0.1
    scale = np.array([0.9, 1.0, 1.1, 1.0, 1.05])[:, None, None]
    est = ProMPGeneraliser(n_basis=10).fit(as_gestures(one[None] * scale, bar_duration=2.0))
    np.testing.assert_allclose(est.mean_, one * scale.mean(), atol=2e-3)
    # variance along the gesture: the amplitude spread, zero where every cycle crosses zero
    assert est.variance_.shape == (n, 4) and (est.variance_ >= -1e-15).all()
    assert est.variance_[50, 0] > 10 * est.variance_[0, 0]
    assert est.gesture_.method == "promp" and est.gesture_.periodic


def test_too_many_basis_functions():
    with pytest.raises(ParameterError, match="n_basis"):
        ProMPGeneraliser(n_basis=150).fit(
            np.zeros((3, 200, 4)) + np.arange(200)[None, :, None], bar_duration=2.0
        )
