"""DTW: equals a brute-force dynamic programme; warping onto a reference."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.errors import DataError, ParameterError
from ictus.learn.dtw import dtw_brute_force, dtw_path, feature_weights, warp_to_reference


def _path_cost(x, y, path, slope=0.0):
    local = np.linalg.norm(x[path[:, 0]] - y[path[:, 1]], axis=1).sum()
    steps = np.diff(path, axis=0)
    return local + slope * int((steps.sum(axis=1) == 1).sum())


@pytest.mark.parametrize(
    ("n", "m", "d", "window", "slope"),
    [
        (12, 12, 4, None, None),
        (9, 14, 2, None, 0.3),
        (15, 10, 3, 2, None),
        (13, 13, 4, 3, 0.5),
        (7, 7, 1, 0, None),
    ],
)
def test_dtw_matches_brute_force(n, m, d, window, slope):
    rng = np.random.default_rng(n * 100 + m)
    x, y = rng.normal(size=(n, d)), rng.normal(size=(m, d))
    path, cost = dtw_path(x, y, window=window, slope=slope)
    bpath, bcost = dtw_brute_force(x, y, window=window, slope=slope)
    assert cost == pytest.approx(bcost, rel=1e-12)
    assert _path_cost(x, y, path, slope or 0.0) == pytest.approx(cost, rel=1e-12)
    np.testing.assert_array_equal(path, bpath)
    # a valid path: starts and ends at the corners, monotone unit steps
    assert tuple(path[0]) == (0, 0) and tuple(path[-1]) == (n - 1, m - 1)
    steps = np.diff(path, axis=0)
    assert ((steps == 0) | (steps == 1)).all() and (steps.sum(axis=1) >= 1).all()
    if window is not None:
        assert (path[:, 1] - path[:, 0] <= window + max(0, m - n)).all()
        assert (path[:, 0] - path[:, 1] <= window + max(0, n - m)).all()


def test_window_zero_equal_lengths_is_diagonal():
    rng = np.random.default_rng(1)
    x, y = rng.normal(size=(10, 2)), rng.normal(size=(10, 2))
    path, cost = dtw_path(x, y, window=0)
    np.testing.assert_array_equal(path, np.c_[np.arange(10), np.arange(10)])
    assert cost == pytest.approx(np.linalg.norm(x - y, axis=1).sum())


def test_a_window_wider_than_both_sequences_is_no_window():
    # --dtw-window 1e20 became a band beyond a C ssize_t (OverflowError, found by the bad-input sweep)
    rng = np.random.default_rng(2)
    x, y = rng.normal(size=(11, 2)), rng.normal(size=(14, 2))
    free_path, free_cost = dtw_path(x, y)
    for window in (14, 10**20):
        path, cost = dtw_path(x, y, window=window)
        np.testing.assert_array_equal(path, free_path)
        assert cost == pytest.approx(free_cost, rel=1e-12)


def test_slope_penalty_reduces_warping():
    t = np.linspace(0, 1, 60)
    x = np.sin(2 * np.pi * t**1.5)[:, None]
    y = np.sin(2 * np.pi * t)[:, None]
    free, _ = dtw_path(x, y)
    stiff, _ = dtw_path(x, y, slope=5.0)
    assert len(stiff) < len(free)


def test_warp_to_reference_recovers_a_time_warp():
    t = np.arange(100) / 100
    ref = np.c_[np.sin(2 * np.pi * t), np.cos(2 * np.pi * t)]
    warp = t + 0.05 * np.sin(2 * np.pi * t)  # monotone time warp
    cycles = np.stack([np.c_[np.sin(2 * np.pi * warp), np.cos(2 * np.pi * warp)], ref])
    warped, paths = warp_to_reference(cycles, ref)
    assert warped.shape == (2, 100, 2) and len(paths) == 2
    np.testing.assert_allclose(warped[1], ref)
    before = np.sqrt(np.mean((cycles[0] - ref) ** 2))
    after = np.sqrt(np.mean((warped[0] - ref) ** 2))
    assert after < 0.2 * before


def test_warp_identity_each_reference_index_is_mean_of_mapped_samples():
    x = np.array([[0.0], [1.0], [1.0], [2.0]])
    ref = np.array([[0.0], [1.0], [2.0]])
    warped, (path,) = warp_to_reference(x[None], ref)
    np.testing.assert_allclose(warped[0, :, 0], [0.0, 1.0, 2.0])
    assert path.tolist() == [[0, 0], [1, 1], [2, 1], [3, 2]]


@pytest.mark.parametrize(
    ("x", "y", "kwargs", "error", "match"),
    [
        (np.zeros((5, 2)), np.zeros((5, 3)), {}, DataError, "same number of channels"),
        (np.zeros((5, 2)), np.zeros((5, 2)), {"window": -1}, ParameterError, "window"),
        (np.zeros((5, 2)), np.zeros((5, 2)), {"slope": -0.1}, ParameterError, "slope"),
        (np.full((5, 2), np.nan), np.zeros((5, 2)), {}, DataError, "NaN"),
    ],
)
def test_dtw_bad_input(x, y, kwargs, error, match):
    with pytest.raises(error, match=match):
        dtw_path(x, y, **kwargs)


def test_warp_channel_mismatch():
    with pytest.raises(DataError, match="channels"):
        warp_to_reference(np.zeros((3, 5, 2)), np.zeros((5, 4)))


def test_mean_path_time_and_retime():
    from ictus.learn.dtw import mean_path_time, retime

    t = np.arange(100) / 100
    ref = np.sin(2 * np.pi * t)[:, None]
    early = np.sin(2 * np.pi * (t + 0.04 * np.sin(2 * np.pi * t)))[:, None]
    late = np.sin(2 * np.pi * (t - 0.04 * np.sin(2 * np.pi * t)))[:, None]
    warped, paths = warp_to_reference(np.stack([early, late]), ref)
    mean_time = mean_path_time(paths, 100)
    assert (np.diff(mean_time) >= 0).all() and mean_time[0] <= 1 and mean_time[-1] >= 97
    # symmetric warps around the reference: the mean timing is the reference's own
    assert np.abs(mean_time - np.arange(100)).max() < 2.5
    np.testing.assert_allclose(retime(warped, np.arange(100.0)), warped)
    # a population that is uniformly 'late' by 5 samples shifts the retimed curve by 5 samples
    shifted = retime(ref[None], np.clip(np.arange(100.0) + 5, 0, 99))
    np.testing.assert_allclose(shifted[0, 10:90, 0], ref[5:85, 0], atol=1e-12)
    with pytest.raises(DataError, match="non-decreasing"):
        retime(warped, np.arange(100.0)[::-1])
    with pytest.raises(DataError, match="at least one"):
        mean_path_time([], 10)


def test_read_only_and_strided_inputs_are_accepted():
    # Gestures.data is read-only and dtaidistance's C code refuses read-only buffers: dtw copies internally
    from ictus.data import CHANNELS_2D, Gestures
    from ictus.learn.dtw import warping_paths

    rng = np.random.default_rng(3)
    data = np.cumsum(rng.normal(size=(3, 40, 4)), axis=1)
    g = Gestures(data=data, t=np.arange(40) * 0.05, channels=CHANNELS_2D, bars=np.arange(3), bar_duration=2.0)
    assert not g.data.flags.writeable
    path, cost = dtw_path(g.data[0], g.data[1])
    expected = dtw_brute_force(data[0], data[1])
    np.testing.assert_array_equal(path, expected[0])
    assert cost == pytest.approx(expected[1])
    # a non-contiguous (strided) view, e.g. every other sample
    acc = warping_paths(g.data[0, ::2], g.data[1, ::2])
    assert acc.shape == (21, 21) and acc[-1, -1] == pytest.approx(
        dtw_brute_force(data[0, ::2], data[1, ::2])[1]
    )
    warped, _ = warp_to_reference(g.data, g.data[0])
    np.testing.assert_allclose(warped[0], data[0])
    assert not g.data.flags.writeable  # the caller's array is left alone


def test_mean_path_time_by_hand():
    from ictus.learn.dtw import mean_path_time

    # cycle A is one sample late on reference sample 1, cycle B one early on reference sample 2
    a = np.array([[0, 0], [1, 0], [2, 1], [3, 2], [3, 3]])
    b = np.array([[0, 0], [1, 1], [1, 2], [2, 3], [3, 3]])
    # per cycle, the mean cycle index paired with each reference sample, then the mean over cycles:
    # j=0: (0.5 + 0) / 2; j=1: (2 + 1) / 2; j=2: (3 + 1) / 2; j=3: (3 + 2.5) / 2
    np.testing.assert_allclose(mean_path_time([a, b], 4), [0.25, 1.5, 2.0, 2.75])
    identity = np.column_stack([np.arange(6), np.arange(6)])
    np.testing.assert_allclose(mean_path_time([identity, identity], 6), np.arange(6.0))


def test_mean_path_time_bias_correction_recovers_the_inverse_of_the_mean_warp():
    # cycles x(w_c(t)) with w_c(t) = t + a_c s(t), s = T sin(2 pi t / T) / (2 pi), a_c = ±0.15 in pairs: the mean
    # warp is the identity, so every reference sample's true population time is its own index; the mean of the
    # inverse warps is off by about var(a) s s' (Jensen), which the correction removes (docs/method.md)
    from ictus.learn.dtw import mean_path_time

    n = 200
    t = np.arange(n, dtype=np.float64)

    def signal(phase):
        u = 2 * np.pi * phase / n
        return np.column_stack([np.sin(u) + 0.3 * np.sin(3 * u), np.cos(2 * u) + 0.2 * np.cos(5 * u)])

    amplitudes = np.repeat([0.05, 0.1, 0.15, 0.2], 2) * np.tile([1.0, -1.0], 4)
    cycles = np.stack([signal(t + a * n * np.sin(2 * np.pi * t / n) / (2 * np.pi)) for a in amplitudes])
    _, paths = warp_to_reference(cycles, signal(t))
    plain = mean_path_time(paths, n)
    corrected = mean_path_time(paths, n, bias_harmonics=2)
    # the bias predicted, var(a) s s' = var(a) T sin(4 pi t / T) / (4 pi): its sin(4 pi t / T) component
    predicted = np.mean(amplitudes**2) * n / (4 * np.pi)
    basis = np.sin(4 * np.pi * t / n)
    assert 2 * np.mean((plain - t) * basis) == pytest.approx(predicted, rel=0.2)
    assert abs(2 * np.mean((corrected - t) * basis)) < 0.1 * predicted
    inner = slice(10, n - 10)
    assert np.sqrt(np.mean((corrected - t)[inner] ** 2)) < 0.5 * np.sqrt(np.mean((plain - t)[inner] ** 2))
    assert (np.diff(corrected) >= 0).all() and corrected[0] >= 0 and corrected[-1] <= n - 1


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2"])
def test_mean_path_time_bad_bias_harmonics(bad):
    from ictus.learn.dtw import mean_path_time

    identity = np.column_stack([np.arange(6), np.arange(6)])
    with pytest.raises(ParameterError, match="bias_harmonics"):
        mean_path_time([identity], 6, bias_harmonics=bad)


def test_feature_weights_give_each_group_unit_total_variance():
    rng = np.random.default_rng(4)
    x = np.concatenate([rng.normal(0, 0.05, (6, 40, 2)), rng.normal(0, 1.5, (6, 40, 2))], axis=2)
    w = feature_weights(x, 2)
    assert w[0] == w[1] and w[2] == w[3] and w[2] < w[0]  # one weight per group: the geometry is kept
    var = (x * w).reshape(-1, 4).var(axis=0)
    assert var[:2].sum() == pytest.approx(1.0) and var[2:].sum() == pytest.approx(1.0)
    # rotating the positions in their plane changes nothing (one weight for both position channels)
    c, s = np.cos(0.7), np.sin(0.7)
    rot = x.copy()
    rot[..., :2] = x[..., :2] @ np.array([[c, -s], [s, c]])
    np.testing.assert_allclose(feature_weights(rot, 2), w, rtol=1e-12)
    np.testing.assert_array_equal(feature_weights(x[..., :2], 2), w[:2])  # positions only: one group
    np.testing.assert_array_equal(feature_weights(np.zeros((2, 5, 2)), 1), [1.0, 1.0])  # no variance
    with pytest.raises(DataError, match="n_spatial=5"):
        feature_weights(x, 5)


def test_weighted_warp_aligns_the_weighted_channels_and_returns_the_originals():
    rng = np.random.default_rng(5)
    cycles = np.cumsum(rng.normal(size=(3, 30, 3)), axis=1)
    reference = np.cumsum(rng.normal(size=(30, 3)), axis=0)
    w = np.array([1.0, 0.2, 5.0])
    warped, paths = warp_to_reference(cycles, reference, weights=w)
    for c, path in enumerate(paths):
        expected, _ = dtw_path(cycles[c] * w, reference * w)
        np.testing.assert_array_equal(path, expected)
        means = np.array([cycles[c][path[path[:, 1] == j, 0]].mean(axis=0) for j in range(30)])
        np.testing.assert_allclose(warped[c], means, rtol=1e-12, atol=1e-12)  # in the cycles' own units
    uniform, upaths = warp_to_reference(cycles, reference, weights=np.full(3, 2.5))
    plain, ppaths = warp_to_reference(cycles, reference)
    np.testing.assert_allclose(uniform, plain, rtol=1e-12)
    for a, b in zip(upaths, ppaths, strict=True):
        np.testing.assert_array_equal(a, b)
    with pytest.raises(ParameterError, match="positive"):
        warp_to_reference(cycles, reference, weights=np.array([1.0, 0.0, 1.0]))
    with pytest.raises(DataError, match="weights"):
        warp_to_reference(cycles, reference, weights=np.ones(2))
