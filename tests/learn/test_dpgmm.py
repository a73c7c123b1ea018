"""DPGMM, best gesture (Eq. 3), segments and the flicker guard."""

from __future__ import annotations

import numpy as np
import pytest
from _synthetic import ellipse, staircase
from scipy.stats import multivariate_normal

from ictus.errors import DataError, ParameterError
from ictus.learn.dpgmm import best_gesture, fit_dpgmm, gaussian_log_density, merge_flicker, segments_of


def test_gaussian_log_density_matches_scipy():
    rng = np.random.default_rng(0)
    means = rng.normal(size=(3, 4))
    a = rng.normal(size=(3, 4, 4))
    covs = a @ a.transpose(0, 2, 1) + 0.1 * np.eye(4)
    x = rng.normal(size=(2, 5, 4))
    got = gaussian_log_density(x, means, covs)
    assert got.shape == (2, 5, 3)
    for k in range(3):
        np.testing.assert_allclose(got[..., k], multivariate_normal(means[k], covs[k]).logpdf(x), rtol=1e-10)


def test_not_positive_definite():
    with pytest.raises(DataError, match="positive definite"):
        gaussian_log_density(np.zeros((2, 2)), np.zeros((1, 2)), -np.eye(2)[None])


def test_staircase_recovers_the_segment_count():
    g, starts = staircase(n_levels=5, seed=1)
    mix = fit_dpgmm(g.data.reshape(-1, 4), max_components=10, random_state=0)
    assert mix.n_components == 5
    assert mix.weights.sum() == pytest.approx(1.0)
    best, scores = best_gesture(g.data, mix)
    assert scores.shape == (g.n_cycles,) and best == int(np.argmax(scores))
    lp = mix.log_prob(g.data[best])
    seg = segments_of(merge_flicker(np.argmax(lp, axis=1), lp))
    assert seg.n_segments == 5
    assert seg.lengths.sum() == g.n_samples
    assert np.abs(seg.starts[1:] - starts).max() <= 4


def test_best_gesture_is_eq3():
    g, _ = staircase(n_levels=3, seed=2)
    mix = fit_dpgmm(g.data.reshape(-1, 4), max_components=5, random_state=0)
    manual = [
        np.log(
            sum(
                w * multivariate_normal(m, c).pdf(cycle)
                for w, m, c in zip(mix.weights, mix.means, mix.covariances, strict=True)
            )
        ).sum()
        for cycle in g.data
    ]
    best, scores = best_gesture(g.data, mix)
    np.testing.assert_allclose(scores, manual, rtol=1e-9)
    assert best == int(np.argmax(manual))


def test_deterministic_with_seed():
    g, _ = staircase(n_levels=4, seed=3)
    a = fit_dpgmm(g.data.reshape(-1, 4), random_state=7)
    b = fit_dpgmm(g.data.reshape(-1, 4), random_state=7)
    np.testing.assert_array_equal(a.means, b.means)


@pytest.mark.parametrize(
    ("labels", "min_length", "expected"),
    [
        ([0, 0, 0, 1, 0, 0, 0, 2, 2, 2], 2, [0, 0, 0, 0, 0, 0, 0, 2, 2, 2]),  # flicker joins its neighbours
        ([0, 0, 0, 1, 2, 2, 2], 2, None),  # goes to the neighbour with the higher log-probability
        ([0, 0, 1, 1, 1], 2, [0, 0, 1, 1, 1]),  # nothing to do
        ([3, 1, 1, 1], 2, [1, 1, 1, 1]),  # a short first run
        ([0, 1], 5, None),  # everything short: ends with one run
    ],
)
def test_merge_flicker(labels, min_length, expected):
    labels = np.array(labels)
    log_prob = np.zeros((labels.size, 4))
    log_prob[:, 2] = 1.0  # component 2 is always more likely than 0
    out = merge_flicker(labels, log_prob, min_length=min_length)
    if expected is not None:
        np.testing.assert_array_equal(out, expected)
    seg = segments_of(out)
    assert seg.lengths.min() >= min_length or seg.n_segments == 1
    if labels.tolist() == [0, 0, 0, 1, 2, 2, 2]:
        np.testing.assert_array_equal(out, [0, 0, 0, 2, 2, 2, 2])


def test_segments_of():
    seg = segments_of(np.array([4, 4, 1, 1, 1, 4]))
    assert seg.labels.tolist() == [4, 1, 4]  # the bar is not wrapped
    assert seg.starts.tolist() == [0, 2, 5] and seg.lengths.tolist() == [2, 3, 1]


@pytest.mark.parametrize(
    ("samples", "kwargs", "error", "match"),
    [
        (np.ones((100, 4)), {}, DataError, "constant"),
        (np.random.default_rng(0).normal(size=(10, 4)), {}, DataError, "at least 20 samples"),
        (
            np.random.default_rng(0).normal(size=(100, 4)),
            {"weight_threshold": 1.5},
            ParameterError,
            "weight_threshold",
        ),
        (
            np.random.default_rng(0).normal(size=(100, 4)),
            {"max_components": 0},
            ParameterError,
            "max_components",
        ),
    ],
)
def test_fit_dpgmm_errors(samples, kwargs, error, match):
    with pytest.raises(error, match=match):
        fit_dpgmm(samples, **kwargs)


def test_segments_of_empty():
    with pytest.raises(DataError, match="non-empty"):
        segments_of(np.array([]))


def test_noise_free_rank_deficient_samples_fit():
    # a singular data covariance used to reach scikit-learn's Wishart prior unregularised: ValueError
    # ("ill-defined empirical covariance") for seeds 0 here and 1-3 in the generaliser
    x = ellipse().reshape(-1, 4)
    assert np.linalg.matrix_rank(np.cov(x, rowvar=False)) == 2
    for seed in (0, 1):
        mix = fit_dpgmm(x, random_state=seed)
        assert mix.n_components >= 4
        assert (np.linalg.eigvalsh(mix.covariances) > 0).all()


def test_persistent_covariance_collapse_is_a_data_error(monkeypatch):
    from sklearn.mixture import BayesianGaussianMixture

    calls = []

    def collapse(self, x, y=None):
        calls.append(self.reg_covar)
        raise ValueError(
            "Fitting the mixture model failed because some components have ill-defined covariance"
        )

    monkeypatch.setattr(BayesianGaussianMixture, "fit", collapse)
    with pytest.raises(
        DataError, match="collapsed even with reg_covar=1e-2.*lower max_components or pass n_states"
    ):
        fit_dpgmm(np.random.default_rng(0).normal(size=(100, 2)), max_components=3, random_state=0)
    assert calls == [1e-6, 1e-4, 1e-2]  # the regularisation ladder was tried first


def test_non_convergence_is_one_ictus_warning(monkeypatch):
    import warnings

    from ictus.errors import ConvergenceWarning
    from ictus.learn import dpgmm

    monkeypatch.setattr(dpgmm, "_WARNED", set())
    x = np.asarray(staircase(n_cycles=6)[0].data).reshape(-1, 4)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        for seed in range(3):  # shown once per process, not once per fit
            mix = fit_dpgmm(x, max_iter=2, tol=0.0, random_state=seed)
            assert not mix.converged and mix.n_iter == 2
    assert [type(w.message) for w in caught] == [ConvergenceWarning]  # and no scikit-learn warning
    assert "did not converge within max_iter" in str(caught[0].message)


def test_subsample_sees_every_phase_of_the_bar(monkeypatch):
    # 60 cycles x 200 samples with max_samples=120 used to be a stride of 100: two phases of the bar only
    import sklearn.mixture

    class Spy(Exception):
        pass

    seen = {}

    def fake_fit(self, z):
        seen["z"] = z
        raise Spy

    monkeypatch.setattr(sklearn.mixture.BayesianGaussianMixture, "fit", fake_fit)
    n_cycles, n = 60, 200
    angle = 2 * np.pi * np.tile(np.arange(n), n_cycles) / n
    x = np.column_stack([np.cos(angle), np.sin(angle), -np.sin(angle), np.cos(angle)])
    x += 0.01 * np.random.default_rng(0).normal(size=x.shape)
    with pytest.raises(Spy):
        fit_dpgmm(x, max_samples=n_cycles * 2, random_state=0)
    z = seen["z"]
    assert z.shape == (n_cycles * 2, 4)
    quarters = np.floor((np.arctan2(z[:, 1], z[:, 0]) + np.pi) / (np.pi / 2))
    assert np.unique(quarters).size == 4
