"""The compiled kernels (ictus.learn._kernels) against the numpy / pure-Python versions they replace."""

from __future__ import annotations

import numpy as np
import pytest
from _synthetic import make_gestures

from ictus.learn import dtw, hmm
from ictus.learn.dpgmm import best_gesture, fit_dpgmm, merge_flicker, segments_of


@pytest.fixture(scope="module")
def problem():
    g = make_gestures(n_cycles=10, seed=7)
    x = np.array(g.data)
    mix = fit_dpgmm(x.reshape(-1, 4), max_components=8, random_state=1)
    best, _ = best_gesture(x, mix)
    lp = mix.log_prob(x[best])
    seg = segments_of(merge_flicker(np.argmax(lp, axis=1), lp))
    init = hmm.HMMParams(
        startprob=np.eye(seg.n_segments)[0],
        transmat=hmm.bakis_transmat(seg.lengths),
        means=mix.means[seg.labels],
        covars=mix.covariances[seg.labels],
    )
    return x, hmm.baum_welch(x, init, n_iter=3).params


def test_compiled_forward_backward_equals_the_numpy_recursion(problem):
    x, params = problem
    log_b = hmm.emission_log_prob(x, params)
    ll, gamma, xi, bad = hmm._forward_backward_scaled(log_b, params.startprob, params.transmat)
    ref_ll, ref_gamma, ref_xi, ref_bad = hmm._forward_backward_scaled_numpy(
        log_b, params.startprob, params.transmat
    )
    assert not bad.any() and not ref_bad.any()
    np.testing.assert_allclose(ll, ref_ll, rtol=1e-12)
    np.testing.assert_allclose(gamma, ref_gamma, atol=1e-12)
    np.testing.assert_allclose(xi, ref_xi, rtol=1e-10, atol=1e-12)
    assert (xi[params.transmat == 0] == 0).all()  # structural zeros stay zero


def test_compiled_forward_backward_marks_a_sample_no_state_can_emit():
    log_b = np.zeros((2, 6, 2))
    log_b[1, 3] = -np.inf
    *_, bad = hmm._forward_backward_scaled(log_b, np.array([1.0, 0.0]), hmm.bakis_transmat([3, 3]))
    assert bad.tolist() == [False, True]


def test_compiled_viterbi_equals_the_numpy_version(problem):
    x, params = problem
    states, score = hmm._viterbi(x, params)
    ref_states, ref_score = hmm._viterbi_numpy(x, params)
    np.testing.assert_array_equal(states, ref_states)
    np.testing.assert_allclose(score, ref_score, rtol=1e-12)


def test_feature_expansion_equals_the_gaussian_log_density(problem):
    x, params = problem
    offset = x.reshape(-1, 4).mean(axis=0)
    moved = hmm.HMMParams(params.startprob, params.transmat, params.means - offset, params.covars)
    expanded = (hmm.features(x - offset) @ hmm.feature_weights(moved)).reshape(*x.shape[:2], -1)
    np.testing.assert_allclose(expanded, hmm.emission_log_prob(x, params), rtol=1e-9, atol=1e-8)


def test_e_step_statistics_are_the_posterior_weighted_moments(problem):
    x, params = problem
    ll, stats = hmm.e_step(x, params)
    ref_ll, gamma, xi = hmm.forward_backward(
        hmm.emission_log_prob(x, params), params.startprob, params.transmat
    )
    g = gamma.reshape(-1, params.n_states)
    flat = x.reshape(-1, 4)
    np.testing.assert_allclose(ll, ref_ll, rtol=1e-10)
    np.testing.assert_allclose(stats.post, g.sum(axis=0), rtol=1e-9)
    np.testing.assert_allclose(stats.obs, g.T @ flat, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(stats.obs_obs, np.einsum("nk,nd,ne->kde", g, flat, flat), rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(stats.xi_sum, xi, rtol=1e-9)


@pytest.mark.parametrize("penalty", [0.0, 0.3])
@pytest.mark.parametrize("shape", [(7, 7), (12, 5), (3, 9), (1, 4)])
def test_compiled_backtrack_equals_the_python_one(shape, penalty):
    from ictus.learn._kernels import backtrack

    rng = np.random.default_rng(shape[0] * 31 + shape[1])
    x, y = rng.normal(size=(shape[0], 2)), rng.normal(size=(shape[1], 2))
    acc = dtw.warping_paths(x, y, slope=penalty or None)
    np.testing.assert_array_equal(backtrack(acc, penalty), dtw._backtrack(acc, penalty))
    # ties (a constant series) take the same branch in both
    acc = dtw.warping_paths(np.zeros((shape[0], 1)), np.zeros((shape[1], 1)))
    np.testing.assert_array_equal(backtrack(acc, penalty), dtw._backtrack(acc, penalty))


def test_compiled_dtw_matrix_equals_dtaidistances_to_the_bit():
    from dtaidistance import dtw_ndim

    from ictus.learn._kernels import dtw_cost

    rng = np.random.default_rng(11)
    x, y = rng.normal(size=(40, 4)), rng.normal(size=(35, 4))
    for penalty in (0.0, 0.2):
        _, ref = dtw_ndim.warping_paths(x, y, use_c=True, inner_dist="euclidean", penalty=penalty or None)
        np.testing.assert_array_equal(dtw_cost(x, y, penalty), ref)


def test_compiled_warp_equals_the_per_cycle_loop(problem):
    x, _ = problem
    reference = x[2]
    warped, paths = dtw.warp_to_reference(x, reference)
    # a band wider than the cycles constrains nothing but takes the per-cycle dtaidistance loop
    loop_warped, loop_paths = dtw.warp_to_reference(x, reference, window=10 * x.shape[1])
    np.testing.assert_array_equal(warped, loop_warped)
    for a, b in zip(paths, loop_paths, strict=True):
        np.testing.assert_array_equal(a, b)
