"""Spline regression: periodic at the seam, least squares over all cycles, non-periodic variant, errors."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import make_lsq_spline

from ictus.errors import DataError, ParameterError
from ictus.learn.gesture import GeneralisedGesture
from ictus.learn.spline import clean_knots, evaluate_spline, fit_periodic_spline, gesture_from_spline

PERIOD = 2.0
T = np.arange(200) * PERIOD / 200


def _cycles(n_cycles=6, seed=0):
    rng = np.random.default_rng(seed)
    phase = 2 * np.pi * T / PERIOD
    base = np.stack([np.sin(phase), np.cos(2 * phase), np.cos(phase), np.sin(3 * phase)], axis=1)
    return base[None] + 0.05 * rng.normal(size=(n_cycles, 200, 4))


def test_periodic_at_the_seam():
    knots, coefs = fit_periodic_spline(T, _cycles(), [0.17, 0.4, 0.55, 0.9, 1.3, 1.42, 1.8], PERIOD)
    assert coefs.shape == (knots.size - 4, 4)
    for nu in range(3):
        start = evaluate_spline(knots, coefs, 0.0, nu=nu)
        end = evaluate_spline(knots, coefs, PERIOD - 1e-9, nu=nu)
        scale = np.abs(evaluate_spline(knots, coefs, T, nu=nu)).max()
        np.testing.assert_allclose(start, end, atol=1e-6 * scale)
    # periodic beyond one bar
    np.testing.assert_allclose(
        evaluate_spline(knots, coefs, T + 3 * PERIOD), evaluate_spline(knots, coefs, T), atol=1e-10
    )


def test_fit_equals_least_squares_on_all_samples():
    cycles = _cycles(n_cycles=4, seed=3)
    inner = [0.3, 0.7, 1.1, 1.6]
    knots, coefs = fit_periodic_spline(T[:180], cycles[:, :180], inner, periodic=False)
    # reference: ordinary least squares on every sample of every cycle (repeated x are fine here)
    x = np.tile(T[:180], 4)
    order = np.argsort(x, kind="stable")
    for dim in range(4):
        y = cycles[:, :180, dim].ravel()[order]
        ref = make_lsq_spline(x[order], y, knots, k=3)
        np.testing.assert_allclose(coefs[:, dim], ref.c, atol=1e-9)


def test_recovers_a_smooth_periodic_signal():
    cycles = _cycles(n_cycles=20)
    knots, coefs = fit_periodic_spline(T, cycles, np.linspace(0, PERIOD, 17)[1:-1], PERIOD)
    truth = _cycles(n_cycles=1)[0] - 0.05 * np.random.default_rng(0).normal(size=(1, 200, 4))[0]
    rmse = np.sqrt(np.mean((evaluate_spline(knots, coefs, T) - truth) ** 2))
    assert rmse < 0.03


def test_non_periodic_variant_and_gesture():
    t = np.linspace(0, 1, 100)
    y = np.c_[t**2, 1 - t, 2 * t, -np.ones_like(t)]
    knots, coefs = fit_periodic_spline(t, y, [0.3, 0.6], periodic=False)
    np.testing.assert_allclose(evaluate_spline(knots, coefs, t, periodic=False), y, atol=1e-10)
    g = gesture_from_spline(knots, coefs, period=1.0, periodic=False, keypoint_times=[0.6, 0.3, 0.3])
    assert isinstance(g, GeneralisedGesture) and not g.periodic
    np.testing.assert_array_equal(g.keypoint_times, [0.3, 0.6])
    np.testing.assert_allclose(g.position(1.5), [1.0, 0.0], atol=1e-10)  # clamped at the end


def test_gesture_from_spline_round_trip(tmp_path):
    knots, coefs = fit_periodic_spline(T, _cycles(), [0.5, 1.0, 1.5], PERIOD)
    g = gesture_from_spline(knots, coefs, period=PERIOD, keypoint_times=[0.5, 1.0, 1.5])
    back = GeneralisedGesture.load(g.save(tmp_path / "g.json"))
    np.testing.assert_array_equal(back.evaluate(T), g.evaluate(T))
    np.testing.assert_allclose(g.evaluate(T), evaluate_spline(knots, coefs, T))


@pytest.mark.parametrize(
    ("knots", "expected"),
    [
        ([0.0, 0.5, 0.505, 1.0, 1.99, 2.0], [0.5, 1.0]),
        ([1.5, 0.5], [0.5, 1.5]),
        ([], []),
    ],
)
def test_clean_knots(knots, expected):
    np.testing.assert_allclose(clean_knots(knots, 0.0, 2.0, min_gap=0.02), expected)


@pytest.mark.parametrize(
    ("args", "kwargs", "error", "match"),
    [
        ((T, np.zeros((3, 200, 4)), [1.0]), {}, ParameterError, "period is required"),
        ((T, np.zeros((3, 199, 4)), [1.0], PERIOD), {}, DataError, "values must have shape"),
        ((T * 2, np.zeros((3, 200, 4)), [1.0], PERIOD), {}, DataError, "one period"),
        ((T[::-1], np.zeros((3, 200, 4)), [1.0], PERIOD), {}, DataError, "strictly increasing"),
        ((T[:5], np.zeros((5, 4)), [], PERIOD), {}, DataError, "at least 8 samples"),
    ],
)
def test_bad_input(args, kwargs, error, match):
    with pytest.raises(error, match=match):
        fit_periodic_spline(*args, **kwargs)


def test_periodic_fit_is_least_squares_on_all_cycles():
    cycles = _cycles(n_cycles=5, seed=4)
    knots, coefs = fit_periodic_spline(T, cycles, [0.2, 0.45, 0.8, 1.1, 1.5, 1.7], PERIOD)
    n_coef = coefs.shape[0]
    m = n_coef - 3  # independent coefficients; the last 3 repeat the first 3
    columns = []
    for j in range(m):
        c = np.zeros(n_coef)
        c[j] = 1.0
        if j < 3:
            c[j + m] = 1.0
        columns.append(evaluate_spline(knots, c[:, None], T)[:, 0])
    design = np.tile(np.stack(columns, axis=1), (5, 1))  # every sample of every cycle
    for dim in range(4):
        solution, *_ = np.linalg.lstsq(design, cycles[..., dim].ravel(), rcond=None)
        np.testing.assert_allclose(coefs[:m, dim], solution, atol=1e-9)
        np.testing.assert_allclose(coefs[m:, dim], coefs[:3, dim], atol=1e-12)


@pytest.mark.parametrize("periodic", [True, False])
def test_smoothing_spline_without_penalty_is_the_least_squares_fit(periodic):
    from ictus.learn.spline import fit_smoothing_spline

    t = np.arange(120) / 120
    rng = np.random.default_rng(3)
    cycles = np.sin(2 * np.pi * t)[None, :, None] + 0.1 * rng.normal(size=(6, 120, 2))
    knots = [0.1, 0.3, 0.45, 0.7, 0.9]
    k1, c1 = fit_periodic_spline(t, cycles, knots, 1.0 if periodic else None, periodic=periodic)
    k2, c2 = fit_smoothing_spline(t, cycles, knots, 1.0 if periodic else None, periodic=periodic, lam=0.0)
    np.testing.assert_allclose(k2, k1, atol=1e-12)
    np.testing.assert_allclose(c2, c1, atol=1e-10)


def test_jerk_penalty_lowers_the_jerk_and_keeps_the_slow_shape():
    from ictus.learn.spline import fit_smoothing_spline, jerk_penalty

    t = np.arange(200) / 100  # 2 s bar at 100 Hz
    rng = np.random.default_rng(5)
    truth = np.sin(2 * np.pi * t / 2.0)
    cycles = truth[None, :, None] + 0.05 * rng.normal(size=(20, 200, 1))
    knots = np.arange(1, 100) * 0.02
    jerk, err = [], []
    for cutoff in (None, 16.0, 8.0, 4.0):  # harmonics per bar
        lam = 0.0 if cutoff is None else jerk_penalty(cutoff / 2.0, 0.01)
        k, c = fit_smoothing_spline(t, cycles, knots, 2.0, lam=lam)
        jerk.append(float(np.mean(evaluate_spline(k, c, t, nu=3) ** 2)))
        err.append(float(np.sqrt(np.mean((evaluate_spline(k, c, t)[:, 0] - truth) ** 2))))
    assert jerk == sorted(jerk, reverse=True)  # more penalty, less jerk
    assert err[-1] < err[0]  # the first harmonic passes: smoothing removes noise, not the shape


def test_smoothing_spline_rejects_a_negative_penalty():
    from ictus.learn.spline import fit_smoothing_spline

    t = np.arange(50) / 50
    with pytest.raises(ParameterError, match="lam"):
        fit_smoothing_spline(t, np.sin(2 * np.pi * t), [0.5], 1.0, lam=-1.0)


def test_smoothing_risk_chooses_the_cut_off_of_least_true_error():
    # Stein's estimate of ||fit - mu||^2 (mu the population mean, never seen by it) has its minimum near the true
    # error's, and chooses more smoothing for the smoother pattern
    from ictus.learn.spline import fit_smoothing_spline, jerk_penalty, smoothing_risk

    t = np.arange(200) / 100  # 2 s bar at 100 Hz
    knots = np.arange(1, 100) * 0.02
    cutoffs = np.arange(2.0, 30.0, 0.5)  # harmonics per bar
    lams = [jerk_penalty(c / 2.0, 0.01) for c in cutoffs]
    rng = np.random.default_rng(7)
    chosen = []
    for harmonics in [(1,), (1, 2, 5, 9)]:  # a smooth and a detailed pattern
        mu = sum(np.sin(2 * np.pi * k * t / 2.0 + k) / k for k in harmonics)[:, None] * np.array([0.1, 0.05])
        cycles = mu[None] + 0.02 * rng.normal(size=(40, 200, 2))
        risk = smoothing_risk(t, cycles, knots, 2.0, lams=lams)
        true = []
        for lam in lams:
            k, c = fit_smoothing_spline(t, cycles, knots, 2.0, lam=lam)
            true.append(float(np.sum((evaluate_spline(k, c, t) - mu) ** 2)))
        i, best = int(np.argmin(risk)), int(np.argmin(true))
        assert abs(cutoffs[i] - cutoffs[best]) <= 2.0
        # what the choice gives away is a small part of what smoothing can gain over the least-penalised fit
        assert true[i] - true[best] < 0.15 * (true[-1] - true[best])
        assert cutoffs[i] > max(harmonics) or len(harmonics) == 1
        one = smoothing_risk(t, cycles, knots, 2.0, lams=lams, channels=[0])
        assert cutoffs[np.argmin(one)] == pytest.approx(cutoffs[i], abs=1.5)
        chosen.append(cutoffs[i])
    assert chosen[0] < chosen[1] / 3


def test_smoothing_risk_needs_two_cycles_and_valid_penalties():
    from ictus.learn.spline import smoothing_risk

    t = np.arange(50) / 50
    y = np.sin(2 * np.pi * t)
    with pytest.raises(DataError, match="at least 2 cycles"):
        smoothing_risk(t, y, [0.5], 1.0, lams=[0.0])
    with pytest.raises(ParameterError, match="lams"):
        smoothing_risk(t, np.stack([y, y]), [0.5], 1.0, lams=[-1.0])


def test_fill_knots_keeps_the_given_knots_and_the_spacing():
    from ictus.learn.generaliser import _fill_knots

    given = np.array([0.1, 0.13, 0.5, 1.2])
    out = _fill_knots(given, 2.0, 0.04)
    assert set(given) <= set(out.round(12)) and out[0] > 0 and out[-1] < 2.0
    gaps = np.diff(np.r_[0.0, out, 2.0])
    assert gaps.max() < 2 * 0.04 + 1e-12  # every gap filled
    added = np.setdiff1d(out.round(12), given)
    assert np.min(np.abs(added[:, None] - np.r_[0.0, given, 2.0][None])) >= 0.04 - 1e-12
