"""ictus's HSMM durations against pbdlib-python's formulas (HSMM.compute_duration, forward_variable's Pd).

The reference functions below restate, in our own code, what pbdlib-python's ``hsmm.py`` computes (read from its
source, docs/method.md): durations of the runs of each state in the Viterbi sequences, ``Mu_Pd`` their mean,
``Sigma_Pd`` their population standard deviation plus ``dur_reg = 2`` samples, used as the *variance* of a Gaussian
evaluated on the integer durations ``0 … nbD - 1`` and normalised over them.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from ictus.learn.hsmm import DurationModel, fit_durations, hsmm_segment
from ictus.learn.keypoints import state_durations


def _pbdlib_durations(states: np.ndarray, n_states: int, dur_reg: float = 2.0):
    runs = [[] for _ in range(n_states)]
    for seq in states:
        values, starts = np.unique(seq, return_index=True)
        ends = np.r_[np.sort(starts)[1:], seq.size]
        for v, s, e in zip(values[np.argsort(starts)], np.sort(starts), ends, strict=True):
            runs[v].append(e - s)
    mu = np.array([np.mean(r) for r in runs])
    sigma = np.array([np.std(r) + dur_reg if len(r) > 1 else dur_reg for r in runs])
    return mu, sigma


def _pbdlib_pd(mu, sigma, nb_d):
    d = np.arange(nb_d)[:, None]
    p = np.exp(-0.5 * (d - mu) ** 2 / sigma) / np.sqrt(2 * np.pi * sigma)
    return p / p.sum(axis=0)  # (nbD, K)


def _left_to_right(rng, n_cycles, lengths):
    seqs = []
    for _ in range(n_cycles):
        d = np.maximum(1, np.round(np.asarray(lengths) + rng.normal(scale=2.0, size=len(lengths)))).astype(
            int
        )
        seqs.append(np.repeat(np.arange(len(lengths)), d))
    n = min(s.size for s in seqs)
    return np.stack([s[:n] for s in seqs])


def test_duration_means_equal_pbdlibs_and_the_spread_is_documented_apart():
    rng = np.random.default_rng(0)
    states = _left_to_right(rng, 12, [9, 14, 7, 20])
    ours = fit_durations(state_durations(states, 4))
    mu, sigma = _pbdlib_durations(states, 4)
    np.testing.assert_allclose(
        ours.mean, mu
    )  # every state visited once per cycle: runs = per-cycle durations
    # pbdlib's spread is sqrt(std + 2) (std + dur_reg used as a variance); ours is the sample std (>= 1 sample)
    d = state_durations(states, 4)
    np.testing.assert_allclose(ours.std, np.maximum(d.std(axis=0, ddof=1), 1.0))
    assert not np.allclose(ours.std, np.sqrt(sigma))


@pytest.mark.parametrize("seed", [0, 1])
def test_normalising_the_durations_over_integers_as_pbdlib_does_leaves_the_segmentation(seed):
    # pbdlib normalises its duration pmf over 0 … nbD - 1; every segmentation visits each state once, so that
    # adds the same constant to every segmentation's score and the best one (ictus's key points) is unchanged
    rng = np.random.default_rng(seed)
    log_b = rng.normal(size=(3, 12, 3))
    mu, var = np.array([3.0, 4.0, 5.0]), np.array([1.5, 3.0, 2.0])
    bounds, _ = hsmm_segment(log_b, DurationModel(mean=mu, std=np.sqrt(var)))
    log_pd = np.log(_pbdlib_pd(mu, var, nb_d=13))
    for c in range(3):
        best, cuts_best = -np.inf, None
        for cuts in itertools.combinations(range(1, 12), 2):
            edges = (0, *cuts, 12)
            score = sum(
                log_b[c, edges[j] : edges[j + 1], j].sum() + log_pd[edges[j + 1] - edges[j], j]
                for j in range(3)
            )
            if score > best:
                best, cuts_best = score, cuts
        assert tuple(bounds[c]) == cuts_best
