"""HSMM: Gaussian durations and the segmental Viterbi, checked against enumerating every segmentation."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from ictus.errors import DataError
from ictus.learn.hsmm import DurationModel, fit_durations, hsmm_segment


def _brute(log_b, dm):
    n_t, k = log_b.shape
    best = (-np.inf, None)
    for cuts in itertools.combinations(range(1, n_t), k - 1):
        edges = (0, *cuts, n_t)
        score = sum(
            log_b[edges[j] : edges[j + 1], j].sum() + dm.log_prob(np.array([edges[j + 1] - edges[j]]))[0, j]
            for j in range(k)
        )
        if score > best[0]:
            best = (score, cuts)
    return best


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_segmental_viterbi_is_the_best_segmentation(seed):
    rng = np.random.default_rng(seed)
    log_b = rng.normal(size=(4, 11, 3))
    dm = DurationModel(mean=np.array([3.0, 2.0, 5.0]), std=np.array([1.0, 1.5, 2.0]))
    bounds, score = hsmm_segment(log_b, dm)
    for c in range(4):
        want, cuts = _brute(log_b[c], dm)
        assert score[c] == pytest.approx(want) and tuple(bounds[c]) == cuts


def test_durations_pull_boundaries_to_the_expected_lengths():
    # flat emissions: the segmentation follows the duration means
    dm = DurationModel(mean=np.array([10.0, 30.0, 20.0]), std=np.array([2.0, 2.0, 2.0]))
    bounds, _ = hsmm_segment(np.zeros((2, 60, 3)), dm)
    np.testing.assert_array_equal(bounds, [[10, 40], [10, 40]])


def test_fit_durations_floors():
    dm = fit_durations(np.array([[0, 10, 190], [0, 12, 188], [0, 11, 189]]))
    assert dm.mean[0] == 1.0 and dm.std[0] == 1.0 and dm.mean[1] == pytest.approx(11.0)
    with pytest.raises(DataError, match="states"):
        hsmm_segment(np.zeros((1, 2, 3)), dm)


def test_generaliser_hsmm_option():
    from ictus.learn.generaliser import KeypointGeneraliser
    from ictus.preprocess import preprocess
    from ictus.simulate import simulate

    g = preprocess(simulate(model=1, n_bars=14, random_state=1).recording)
    hmm = KeypointGeneraliser(method="paper", random_state=0).fit(g)
    est = KeypointGeneraliser(method="paper", duration_model="hsmm", random_state=0).fit(g)
    assert est.n_states_ == hmm.n_states_ and est.keypoints_.shape == hmm.keypoints_.shape
    # every state lasts at least one sample; the time vector is the mean boundary
    assert (np.diff(est.keypoints_, axis=1) >= 1).all()
    np.testing.assert_allclose(est.time_vector_, est.keypoints_.mean(axis=0) * g.bar_duration / g.n_samples)
    # the HSMM moves boundaries, but near the HMM's
    assert np.abs(est.time_vector_ - hmm.time_vector_).max() < 0.1
    assert est.gesture_.method == "keypoint_paper,duration_model=hsmm"
