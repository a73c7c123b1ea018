"""The re-timed key-point variant tried in the benchmark."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.compare.variants import mean_warp_times
from ictus.errors import DataError


def test_identity_paths_give_the_reference_time():
    n = 10
    path = np.column_stack([np.arange(n), np.arange(n)])
    np.testing.assert_allclose(mean_warp_times([path, path], n, 0.1), np.arange(n) * 0.1, atol=1e-8)


def test_average_of_a_late_and_an_early_cycle():
    # cycle A is one sample late on reference sample 1, cycle B one early on sample 2
    a = np.array([[0, 0], [1, 0], [2, 1], [3, 2], [3, 3]])
    b = np.array([[0, 0], [1, 1], [1, 2], [2, 3], [3, 3]])
    tau = mean_warp_times([a, b], 4, 1.0)
    # sample 0: (0 + 1 + 0) / 3; 1: (2 + 1) / 2; 2: (3 + 1) / 2 -> 2 after the running maximum; 3: (3 + 2 + 3) / 3
    np.testing.assert_allclose(tau, [1 / 3, 1.5, 2.0, 8 / 3], atol=1e-8)
    assert np.all(np.diff(tau) > 0)


def test_uncovered_reference_sample_is_an_error():
    with pytest.raises(DataError, match="every reference sample"):
        mean_warp_times([np.array([[0, 0], [1, 2]])], 3, 1.0)
