"""Known-answer tests of the benchmark metrics."""

from __future__ import annotations

import numpy as np
import pytest

from ictus import metrics
from ictus.errors import DataError, NotFittedError, ParameterError

N = 400
T = np.arange(N) / N  # one period of 1 s


def circle(radius: float, n: int = N, phase: float = 0.0) -> np.ndarray:
    a = 2 * np.pi * np.arange(n) / n + phase
    return radius * np.column_stack([np.cos(a), np.sin(a)])


@pytest.mark.parametrize(
    ("est", "ref", "expected"),
    [
        (np.zeros((4, 2)), np.tile([3.0, 4.0], (4, 1)), 5.0),
        (np.zeros((5, 1)), np.array([[1.0], [1.0], [1.0], [1.0], [1.0]]), 1.0),
        (np.ones((6, 3)), np.ones((6, 3)), 0.0),
    ],
)
def test_shape_rmse_known(est, ref, expected):
    assert metrics.shape_rmse(est, ref) == pytest.approx(expected)


def test_shape_rmse_rejects_mismatched_shapes():
    with pytest.raises(DataError, match="sampled alike"):
        metrics.shape_rmse(np.zeros((10, 2)), np.zeros((11, 2)))


def test_tw_rmse_forgives_timing_but_not_shape():
    y = np.column_stack([np.sin(2 * np.pi * T), np.cos(2 * np.pi * T)])
    # a smooth monotone re-timing of the same curve
    warp = T + 0.05 * np.sin(2 * np.pi * T)
    x = np.column_stack([np.sin(2 * np.pi * warp), np.cos(2 * np.pi * warp)])
    assert metrics.shape_rmse(x, y) > 0.1
    assert metrics.tw_rmse(x, y) < 0.02
    assert metrics.tw_rmse(y, y) == 0.0
    assert metrics.tw_rmse(1.5 * y, y) == pytest.approx(0.5, rel=0.05)


def test_area_of_concentric_circles_is_the_annulus():
    r1, r2 = 1.0, 0.8
    assert metrics.area(circle(r1), circle(r2), n_points=2000) == pytest.approx(
        np.pi * (r1**2 - r2**2), rel=1e-3
    )


def test_area_ignores_timing():
    # same circle, sampled with a different speed profile: area ~ 0, shape RMSE large
    a = 2 * np.pi * (T + 0.08 * np.sin(2 * np.pi * T))
    retimed = np.column_stack([np.cos(a), np.sin(a)])
    assert metrics.area(retimed, circle(1.0)) < 1e-3
    assert metrics.shape_rmse(retimed, circle(1.0)) > 0.2


def test_area_rejects_tiny_resolution():
    with pytest.raises(ParameterError, match="n_points"):
        metrics.area(circle(1.0), circle(1.0), n_points=2)


def test_extrema_amplitude_and_timing_known():
    y = np.column_stack([np.sin(2 * np.pi * T), 0.3 + np.cos(4 * np.pi * T)])
    match = metrics.match_extrema(y, y, period=1.0)
    # sin: one max one min; cos(4 pi t): two max two min
    assert sorted(zip(match.coordinate.tolist(), match.kind.tolist(), strict=True)) == [
        (0, -1),
        (0, 1),
        (1, -1),
        (1, -1),
        (1, 1),
        (1, 1),
    ]
    assert metrics.extrema_amplitude_ratio(y, y, period=1.0) == pytest.approx(1.0)
    # flattened to 60 % around a shifted mean: ratio 0.6 whatever the offset
    assert metrics.extrema_amplitude_ratio(0.6 * y + 2.0, y, period=1.0) == pytest.approx(0.6)
    # delayed by 8 samples of 2.5 ms: 20 ms
    assert metrics.extrema_timing_ms(np.roll(y, 8, axis=0), y, period=1.0) == pytest.approx(20.0)
    # timing wraps around the bar line
    assert metrics.extrema_timing_ms(np.roll(y, -8, axis=0), y, period=1.0) == pytest.approx(20.0)


def test_extrema_non_periodic():
    t = np.linspace(0, 1, N)
    y = np.sin(3 * np.pi * t)[:, None]  # max at 1/6, min at 1/2, max at 5/6
    match = metrics.match_extrema(y, y, period=1.0, periodic=False)
    assert match.kind.tolist() == [1, -1, 1]


def test_extrema_of_constant_truth_is_an_error():
    with pytest.raises(DataError, match="no prominent extremum"):
        metrics.match_extrema(np.zeros((50, 2)), np.ones((50, 2)), period=1.0)


def test_extrema_bad_parameters():
    y = np.sin(2 * np.pi * T)[:, None]
    with pytest.raises(ParameterError, match="prominence"):
        metrics.match_extrema(y, y, period=1.0, prominence=2.0)


def test_goal_point_error_known():
    y = np.column_stack([T, np.zeros(N)])
    x = y + np.array([0.0, 0.1])
    assert metrics.goal_point_error(x, y, period=1.0, goal_times=[0.0, 0.25, 0.5, 0.75]) == pytest.approx(0.1)
    # only the beats count: an error between the beats is invisible
    x2 = y.copy()
    x2[(T > 0.05) & (T < 0.2), 1] = 1.0
    assert metrics.goal_point_error(x2, y, period=1.0, goal_times=[0.0, 0.25, 0.5, 0.75]) == pytest.approx(
        0.0
    )


def test_jerk_of_a_sinusoid():
    w = 2 * np.pi * 2.0  # 2 Hz
    x = np.sin(w * T)
    assert metrics.jerk_ms(x, dt=1 / N) == pytest.approx(w**6 / 2, rel=2e-3)
    assert metrics.jerk_peak(x, dt=1 / N) == pytest.approx(w**3, rel=2e-3)
    t = np.linspace(0, 1, N)
    assert metrics.jerk_ms(t**3, dt=t[1], periodic=False) == pytest.approx(36.0, rel=0.05)


@pytest.mark.parametrize(("scale", "expected"), [(1.0, 0.0), (0.5, 0.75), (2.0, 3.0), (0.0, 1.0)])
def test_jerk_relative_to_the_truth(scale, expected):
    # smoother than the truth is as wrong as jerkier: no jerk at all is 100 % off, like twice the truth's
    y = np.column_stack([np.sin(2 * np.pi * T), np.cos(4 * np.pi * T)])
    assert metrics.jerk_rel_error(scale * y, y, dt=1 / N) == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize(("scale", "expected"), [(1.0, 0.0), (0.5, 0.5), (2.0, 1.0), (0.0, 1.0)])
def test_peak_jerk_relative_to_the_truth(scale, expected):
    # the peak scales linearly: a flat estimate is 100 % off, as is one with twice the truth's peak
    y = np.column_stack([np.sin(2 * np.pi * T), np.cos(4 * np.pi * T)])
    assert metrics.jerk_peak_rel_error(scale * y, y, dt=1 / N) == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize("fn", [metrics.jerk_rel_error, metrics.jerk_peak_rel_error])
def test_jerk_relative_needs_a_truth_with_jerk(fn):
    with pytest.raises(DataError, match="no jerk"):
        fn(np.sin(2 * np.pi * T), np.ones(N), dt=1 / N)
    y = np.column_stack([np.sin(2 * np.pi * T), np.cos(4 * np.pi * T)])
    with pytest.raises(DataError, match="sampled alike"):
        fn(y[::2], y, dt=1 / N)


def test_jerk_relative_needs_the_two_sampled_alike():
    # like every other metric of two trajectories: an estimate on another grid is an error, not a number
    y = np.column_stack([np.sin(2 * np.pi * T), np.cos(4 * np.pi * T)])
    with pytest.raises(DataError, match="sampled alike"):
        metrics.jerk_rel_error(y[::2], y, dt=1 / N)
    with pytest.raises(DataError, match="sampled alike"):
        metrics.jerk_rel_error(y[:, :1], y, dt=1 / N)


def test_jerk_rejects_short_input():
    with pytest.raises(DataError, match="n_samples >= 5"):
        metrics.jerk_ms(np.zeros(3), dt=0.1)


def test_fit_seconds():
    class Fitted:
        fit_seconds_ = 0.25

    assert metrics.fit_seconds(Fitted()) == 0.25
    with pytest.raises(NotFittedError, match="not fitted"):
        metrics.fit_seconds(object())


def test_amplitude_error_does_not_let_errors_cancel():
    y = np.column_stack([np.sin(2 * np.pi * T), np.cos(2 * np.pi * T)])
    x = y * np.array([1.2, 0.8])  # one coordinate overshoots, the other flattens
    assert metrics.extrema_amplitude_ratio(x, y, period=1.0) == pytest.approx(1.0)
    assert metrics.extrema_amplitude_error(x, y, period=1.0) == pytest.approx(0.2)
