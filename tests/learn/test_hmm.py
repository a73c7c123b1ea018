"""Bakis HMM: Eq. 4, forward–backward and Baum–Welch against hmmlearn, invariants, Viterbi."""

from __future__ import annotations

import numpy as np
import pytest
from _synthetic import make_gestures

from ictus.errors import DataError, ParameterError
from ictus.learn.dpgmm import best_gesture, fit_dpgmm, merge_flicker, segments_of
from ictus.learn.hmm import (
    HMMParams,
    bakis_transmat,
    baum_welch,
    emission_log_prob,
    forward_backward,
    to_hmmlearn,
    viterbi,
)


@pytest.fixture(scope="module")
def problem():
    g = make_gestures(n_cycles=12, seed=4)
    x = np.array(g.data)
    mix = fit_dpgmm(x.reshape(-1, 4), max_components=8, random_state=0)
    best, _ = best_gesture(x, mix)
    lp = mix.log_prob(x[best])
    seg = segments_of(merge_flicker(np.argmax(lp, axis=1), lp))
    k = seg.n_segments
    init = HMMParams(
        startprob=np.eye(k)[0],
        transmat=bakis_transmat(seg.lengths),
        means=mix.means[seg.labels],
        covars=mix.covariances[seg.labels],
    )
    return x, init


@pytest.mark.parametrize(
    ("tau", "expected"),
    [
        ([2, 4, 5], [[4 / 9, 4 / 9, 1 / 9], [0, 0.75, 0.25], [0, 0, 1]]),
        ([1, 1], [[0, 1], [0, 1]]),  # tau = 1: never stays; last row absorbing
        ([10], [[1.0]]),
    ],
)
def test_bakis_transmat_eq4(tau, expected):
    a = bakis_transmat(tau)
    np.testing.assert_allclose(a, expected, atol=1e-12)
    np.testing.assert_allclose(a.sum(axis=1), 1.0)
    assert (np.tril(a, -1) == 0).all() and (np.triu(a, 3) == 0).all()


def test_bakis_transmat_rejects_zero_duration():
    with pytest.raises(DataError, match=">= 1 sample"):
        bakis_transmat([3, 0.5])


def test_forward_backward_matches_hmmlearn(problem):
    x, init = problem
    ll, gamma, _ = forward_backward(emission_log_prob(x, init), init.startprob, init.transmat)
    model = to_hmmlearn(init)
    ref_ll, ref_post = model.score_samples(x.reshape(-1, 4), [x.shape[1]] * x.shape[0])
    assert ll.sum() == pytest.approx(ref_ll, rel=1e-10)
    np.testing.assert_allclose(gamma.reshape(-1, init.n_states), ref_post, atol=1e-8)


def test_baum_welch_matches_hmmlearn(problem):
    x, init = problem
    ours = baum_welch(x, init, n_iter=5, tol=-np.inf, covars_prior=1e-2)
    ref = baum_welch(x, init, n_iter=5, tol=-np.inf, covars_prior=1e-2, backend="hmmlearn")
    np.testing.assert_allclose(ours.log_likelihood[:5], ref.log_likelihood, rtol=1e-10)
    for name in ("transmat", "means", "covars"):
        np.testing.assert_allclose(
            getattr(ours.params, name), getattr(ref.params, name), rtol=1e-8, atol=1e-12
        )


@pytest.mark.parametrize("covars_prior", [None, 0.0])
def test_em_never_decreases_and_zeros_stay_zero(problem, covars_prior):
    x, init = problem
    fit = baum_welch(x, init, n_iter=15, tol=-np.inf, covars_prior=covars_prior)
    assert fit.n_iter == 15
    steps = np.diff(fit.objective)
    assert (steps >= -1e-8 * np.abs(fit.objective[1:])).all()
    if covars_prior == 0.0:  # pure maximum likelihood: the likelihood itself
        np.testing.assert_array_equal(fit.objective, fit.log_likelihood)
    forbidden = init.transmat == 0
    assert (fit.params.transmat[forbidden] == 0).all()
    np.testing.assert_array_equal(fit.params.startprob, init.startprob)
    np.testing.assert_allclose(fit.params.transmat.sum(axis=1), 1.0)
    assert fit.objective[-1] > fit.objective[0]
    assert (np.linalg.eigvalsh(fit.params.covars) > 0).all()


def test_regularisation_keeps_a_state_with_one_value_positive_definite():
    # every cycle constant in state 1: its scatter is zero, the prior keeps it invertible
    x = np.zeros((4, 20, 2))
    x[:, :10] = np.random.default_rng(0).normal(size=(4, 10, 2))
    x[:, 10:] = [3.0, 3.0]
    init = HMMParams(
        startprob=[1.0, 0.0],
        transmat=bakis_transmat([10, 10]),
        means=[[0.0, 0.0], [3.0, 3.0]],
        covars=np.stack([np.eye(2), np.eye(2)]),
    )
    fit = baum_welch(x, init, n_iter=5)
    assert (np.linalg.eigvalsh(fit.params.covars) > 0).all()


def test_viterbi_matches_hmmlearn(problem):
    x, init = problem
    params = baum_welch(x, init, n_iter=5).params
    states, log_prob = viterbi(x, params)
    ref_lp, ref_states = to_hmmlearn(params).decode(x.reshape(-1, 4), [x.shape[1]] * x.shape[0])
    np.testing.assert_array_equal(states.ravel(), ref_states)
    assert log_prob.sum() == pytest.approx(ref_lp, rel=1e-10)
    assert (np.diff(states, axis=1) >= 0).all() and (states[:, 0] == 0).all()


def test_bad_backend_and_shapes(problem):
    x, init = problem
    with pytest.raises(ParameterError, match="backend"):
        baum_welch(x, init, backend="torch")
    with pytest.raises(DataError, match="transmat must have shape"):
        HMMParams(
            startprob=[1, 0], transmat=np.eye(3), means=np.zeros((2, 2)), covars=np.stack([np.eye(2)] * 2)
        )


def test_log_space_fallback_agrees_with_the_scaled_recursion(problem):
    from ictus.learn.hmm import _forward_backward_log, _forward_backward_scaled

    x, init = problem
    log_b = emission_log_prob(x, init)
    fast = _forward_backward_scaled(log_b, init.startprob, init.transmat)
    slow = _forward_backward_log(log_b, init.startprob, init.transmat)
    np.testing.assert_allclose(fast[0], slow[0], rtol=1e-10)
    np.testing.assert_allclose(fast[1], slow[1], atol=1e-9)
    np.testing.assert_allclose(fast[2], slow[2], rtol=1e-8, atol=1e-9)


def test_underflow_falls_back_to_log_space():
    # the data start on state 1's mean, unreachable at t = 0: state 0's density is ~1e5 nats lower
    x = np.zeros((2, 30, 1))
    x[:, :3] = 10.0
    x[:, 3:] = 0.0
    x += np.random.default_rng(0).normal(scale=0.01, size=x.shape)
    init = HMMParams(
        startprob=[1.0, 0.0],
        transmat=bakis_transmat([3, 27]),
        means=[[100.0], [0.0]],
        covars=np.full((2, 1, 1), 0.01),
    )
    ll, gamma, xi = forward_backward(emission_log_prob(x, init), init.startprob, init.transmat)
    reference = to_hmmlearn(init, implementation="log")  # hmmlearn's scaled version fails on this input
    ref_ll, ref_post = reference.score_samples(x.reshape(-1, 1), [30, 30])
    assert ll.sum() == pytest.approx(ref_ll, rel=1e-10)
    np.testing.assert_allclose(gamma.reshape(-1, 2), ref_post, atol=1e-8)
    assert np.isfinite(xi).all() and xi[1, 0] == 0


def _underflow_problem():
    x = np.zeros((2, 30, 1))
    x[:, :3] = 10.0
    x += np.random.default_rng(0).normal(scale=0.01, size=x.shape)
    init = HMMParams(
        startprob=[1.0, 0.0],
        transmat=bakis_transmat([3, 27]),
        means=[[100.0], [0.0]],
        covars=np.full((2, 1, 1), 0.01),
    )
    return emission_log_prob(x, init), init


def test_scaled_pass_detects_underflow_without_floating_point_errors():
    # the scaled pass must notice the underflow by its checks, not by dividing 0 / 0 under a silenced errstate
    from ictus.learn.hmm import _forward_backward_scaled

    log_b, init = _underflow_problem()
    with np.errstate(divide="raise", over="raise", invalid="raise"):
        *_, bad = _forward_backward_scaled(log_b, init.startprob, init.transmat)
    assert bad.tolist() == [True, True]
    # and the public entry point gets there through the log-space pass
    with np.errstate(divide="raise", over="raise", invalid="raise"):
        ll, gamma, _ = forward_backward(log_b, init.startprob, init.transmat)
    assert np.isfinite(ll).all() and np.allclose(gamma.sum(axis=2), 1.0)


def test_only_the_underflowing_cycle_is_redone_in_log_space():
    log_b, init = _underflow_problem()  # two cycles that underflow in the scaled pass
    good = np.zeros((3, 30, 2))
    good[..., 1] = -1.0  # ordinary cycles: both states plausible
    mixed = np.concatenate([good[:1], log_b[:1], good[1:]])
    ll, gamma, xi = forward_backward(mixed, init.startprob, init.transmat)
    ref = [forward_backward(mixed[i : i + 1], init.startprob, init.transmat) for i in range(4)]
    np.testing.assert_allclose(ll, [r[0][0] for r in ref], rtol=1e-12)
    np.testing.assert_allclose(gamma, np.concatenate([r[1] for r in ref]), atol=1e-12)
    np.testing.assert_allclose(xi, sum(r[2] for r in ref), rtol=1e-10)


def test_forward_backward_and_viterbi_raise_no_floating_point_error(problem):
    x, init = problem[:2]
    with np.errstate(divide="raise", over="raise", invalid="raise"):
        ll, _, xi = forward_backward(emission_log_prob(x, init), init.startprob, init.transmat)
        states, _ = viterbi(x, init)
    assert np.isfinite(ll).all() and np.isfinite(xi).all() and (states[:, 0] == 0).all()


def test_impossible_cycle_is_a_data_error():
    init = HMMParams(
        startprob=[1.0, 0.0], transmat=np.eye(2), means=[[0.0], [1.0]], covars=np.full((2, 1, 1), 1.0)
    )
    log_b = np.zeros((1, 5, 2))
    log_b[:, :, 0] = -np.inf  # state 0 cannot emit, and the chain can never leave it
    with pytest.raises(DataError, match="zero probability"):
        forward_backward(log_b, init.startprob, init.transmat)


def test_blocks_of_cycles_give_the_same_statistics(problem, monkeypatch):
    # streaming over cycles (bounded memory at archive scale) changes nothing but the memory
    from ictus.learn import hmm

    x, init = problem
    ll, stats = hmm.e_step(x, init)
    ll5, stats5 = hmm.e_step(x, init, chunk=5)
    np.testing.assert_allclose(ll5, ll, rtol=1e-12)
    for a, b in ((stats5.post, stats.post), (stats5.obs_obs, stats.obs_obs), (stats5.xi_sum, stats.xi_sum)):
        np.testing.assert_allclose(a, b, rtol=1e-10)
    states, log_prob = viterbi(x, init)
    monkeypatch.setattr(hmm, "CHUNK_CYCLES", 5)
    s5, lp5 = viterbi(x, init)
    np.testing.assert_array_equal(s5, states)
    np.testing.assert_allclose(lp5, log_prob)
    np.testing.assert_allclose(hmm.cycle_log_likelihood(x, init), ll)
