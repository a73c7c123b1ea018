"""Key points, time vector, reference stretching and DTW key points."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.errors import DataError
from ictus.learn.keypoints import (
    dtw_keypoints,
    state_boundaries,
    state_durations,
    stretch_reference,
    time_vector,
)

STATES = np.array(
    [
        [0, 0, 1, 1, 1, 2, 2, 2],
        [0, 0, 0, 0, 2, 2, 2, 2],  # skips state 1
        [0, 1, 1, 1, 1, 1, 1, 1],  # never reaches state 2
    ]
)


def test_durations_and_boundaries():
    np.testing.assert_array_equal(state_durations(STATES, 3), [[2, 3, 3], [4, 0, 4], [1, 7, 0]])
    np.testing.assert_array_equal(state_boundaries(STATES, 3), [[2, 5], [4, 4], [1, 8]])


def test_time_vector_is_cumulated_mean_duration():
    tv = time_vector(STATES, 3, 0.25)
    np.testing.assert_allclose(tv, np.cumsum([7 / 3, 10 / 3]) * 0.25)
    assert tv[-1] < STATES.shape[1] * 0.25


@pytest.mark.parametrize(
    ("states", "match"),
    [
        (np.array([[0, 1, 0]]), "non-decreasing"),
        (np.array([[0, 3]]), r"lie in \[0, 3\)"),
        (np.array([0, 1]), "2-D integer"),
        (np.array([[0.0, 1.0]]), "2-D integer"),
    ],
)
def test_bad_states(states, match):
    with pytest.raises(DataError, match=match):
        state_durations(states, 3)


def test_stretch_identity_when_key_points_match():
    cycle = np.random.default_rng(0).normal(size=(50, 3))
    out = stretch_reference(cycle, np.array([10.0, 30.0]), np.array([10.0, 30.0]))
    np.testing.assert_allclose(out, cycle)


@pytest.mark.parametrize("periodic", [True, False])
def test_stretch_moves_key_points_onto_the_time_vector(periodic):
    n = 100
    cycle = np.zeros((n, 1))
    cycle[20, 0] = cycle[60, 0] = 1.0  # features at the cycle's key points
    out = stretch_reference(cycle, np.array([20.0, 60.0]), np.array([30.0, 70.0]), periodic=periodic)
    assert out[30, 0] == pytest.approx(1.0) and out[70, 0] == pytest.approx(1.0)
    assert out.shape == (n, 1)


def test_stretch_errors():
    with pytest.raises(DataError, match="same length"):
        stretch_reference(np.zeros((10, 2)), np.array([3.0]), np.array([3.0, 5.0]))
    with pytest.raises(DataError, match="non-decreasing"):
        stretch_reference(np.zeros((10, 2)), np.array([5.0, 3.0]), np.array([3.0, 5.0]))


def test_dtw_keypoints_interpolate():
    warped = np.arange(10.0)[None, :, None] * np.array([1.0, 2.0])[:, None, None]  # (2, 10, 1)
    kp = dtw_keypoints(warped, np.array([2.5, 7.0]))
    np.testing.assert_allclose(kp[..., 0], [[2.5, 7.0], [5.0, 14.0]])
