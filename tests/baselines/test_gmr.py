"""Gaussian Mixture Regression: conditioning formula and the periodic GMR baseline."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import multivariate_normal

from ictus.baselines import GMRGeneraliser, gmr_condition, time_features
from ictus.data import Gestures
from ictus.errors import DataError, ParameterError
from ictus.learn.generaliser import as_gestures


def gestures_of(data: np.ndarray, bar: float = 2.0) -> Gestures:
    return as_gestures(data, bar_duration=bar)


def noisy_cycles(n_cycles: int = 8, n: int = 100, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    a = 2 * np.pi * np.arange(n) / n
    clean = np.column_stack([np.sin(a), np.cos(a), np.cos(a), -np.sin(a)])
    return clean[None] + 0.02 * rng.standard_normal((n_cycles, n, 4)), clean


def brute_force_gmr(weights, means, covs, q, n_in):
    out = []
    for x in q:
        h = np.array(
            [
                w * multivariate_normal(m[:n_in], c[:n_in, :n_in]).pdf(x)
                for w, m, c in zip(weights, means, covs, strict=True)
            ]
        )
        h /= h.sum()
        comps = [
            m[n_in:] + c[n_in:, :n_in] @ np.linalg.solve(c[:n_in, :n_in], x - m[:n_in])
            for m, c in zip(means, covs, strict=True)
        ]
        out.append(np.sum(h[:, None] * np.array(comps), axis=0))
    return np.array(out)


def test_condition_single_gaussian_is_linear_regression():
    cov = np.array([[[2.0, 1.0, 0.0], [1.0, 3.0, 0.5], [0.0, 0.5, 1.0]]])
    got = gmr_condition([1.0], [[1.0, 0.0, 5.0]], cov, [[3.0]], n_inputs=1)
    np.testing.assert_allclose(got, [[0.0 + 1.0 / 2.0 * 2.0, 5.0]])


def test_condition_matches_brute_force():
    rng = np.random.default_rng(1)
    k, d, n_in = 3, 5, 2
    a = rng.standard_normal((k, d, d))
    covs = a @ np.swapaxes(a, 1, 2) + 0.5 * np.eye(d)
    means = rng.standard_normal((k, d))
    weights = np.array([0.2, 0.5, 0.3])
    q = rng.standard_normal((7, n_in))
    np.testing.assert_allclose(
        gmr_condition(weights, means, covs, q, n_inputs=n_in),
        brute_force_gmr(weights, means, covs, q, n_in),
        rtol=1e-10,
        atol=1e-12,
    )


def test_condition_rejects_inconsistent_shapes():
    with pytest.raises(DataError, match="inconsistent GMR shapes"):
        gmr_condition([1.0], [[0.0, 1.0]], np.eye(2)[None], [[1.0, 2.0]], n_inputs=1)


def test_time_features():
    np.testing.assert_allclose(
        time_features([0.0, 0.25], periodic=True), [[1.0, 0.0], [0.0, 1.0]], atol=1e-15
    )
    np.testing.assert_allclose(time_features([0.0, 1.0], periodic=False), [[0.0], [1.0]])


def test_gmr_recovers_a_noisy_cycle_and_is_periodic():
    data, clean = noisy_cycles()
    g = gestures_of(data)
    est = GMRGeneraliser(n_components=6, random_state=0).fit(g)
    assert est.gesture_.method == "gmr"
    assert est.gesture_.metadata["n_components"] == 6
    assert np.sqrt(np.mean((est.mean_ - clean) ** 2)) < 0.05
    # circular time: the regression joins itself at the bar line
    np.testing.assert_allclose(est.gesture_.evaluate(0.0), est.gesture_.evaluate(g.bar_duration), atol=1e-9)
    assert est.fit_seconds_ > 0


def test_gmr_is_deterministic_under_a_seed():
    g = gestures_of(noisy_cycles()[0])
    a = GMRGeneraliser(n_components=4, random_state=3).fit(g).mean_
    b = GMRGeneraliser(n_components=4, random_state=3).fit(g).mean_
    np.testing.assert_array_equal(a, b)


def test_gmr_open_mode():
    data, clean = noisy_cycles()
    est = GMRGeneraliser(n_components=6, periodic=False).fit(gestures_of(data))
    assert not est.gesture_.periodic
    assert est.gesture_.metadata["time_input"] == "linear"
    assert np.sqrt(np.mean((est.mean_ - clean) ** 2)) < 0.08


@pytest.mark.parametrize("bad", [0, 2.0, "three", 10_000])
def test_gmr_bad_component_counts(bad):
    with pytest.raises(ParameterError, match="n_components"):
        GMRGeneraliser(n_components=bad).fit(gestures_of(noisy_cycles()[0]))


def test_gmr_takes_its_size_from_a_dpgmm_by_default():
    est = GMRGeneraliser(random_state=0).fit(gestures_of(noisy_cycles()[0]))
    assert 1 <= est.gesture_.metadata["n_components"] <= 10
