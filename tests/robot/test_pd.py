"""PD tracking (Eq. 1): exact against an ODE solver, converges onto the target, jerk helpers."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ictus.errors import DataError, ParameterError
from ictus.robot.pd import jerk, peak_jerk_near, simulate_pd


def circle(rate: float = 1000.0, duration: float = 3.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.arange(int(duration * rate)) / rate
    w = 2 * np.pi
    x = np.column_stack([0.3 * np.cos(w * t), 0.3 * np.sin(w * t)])
    v = np.column_stack([-0.3 * w * np.sin(w * t), 0.3 * w * np.cos(w * t)])
    return t, x, v


def test_matches_ode_solver() -> None:
    t, x, v = circle(duration=1.0)
    kp, kv = 400.0, 25.0
    res = simulate_pd(t, x, v, kappa_p=kp, kappa_v=kv, initial="rest")

    def rhs(tt: float, s: np.ndarray) -> list[float]:
        xh = np.interp(tt, t, x[:, 0])
        vh = np.interp(tt, t, v[:, 0])
        return [s[1], kv * (vh - s[1]) + kp * (xh - s[0])]

    sol = solve_ivp(rhs, (t[0], t[-1]), [x[0, 0], 0.0], t_eval=t, rtol=1e-10, atol=1e-12, max_step=1e-3)
    assert np.abs(sol.y[0] - res.position[:, 0]).max() < 1e-6
    assert np.abs(sol.y[1] - res.velocity[:, 0]).max() < 1e-5


def test_tracks_consistent_targets_and_reports_errors() -> None:
    t, x, v = circle()
    on = simulate_pd(t, x, v)  # starts on the target
    rest = simulate_pd(t, x, v, initial="rest")  # starts still: a transient
    # Eq. 1 has no acceleration feed-forward: e = x̂ - x obeys ë + κv ė + κp e = x̂̈, so on a circle of
    # radius r at ω the steady error is r ω² / |κp - ω² + j ω κv|
    w, kp, kv = 2 * np.pi, on.kappa_p, on.kappa_v
    steady = 0.3 * w**2 / abs(kp - w**2 + 1j * w * kv)
    assert on.error[-1000:] == pytest.approx(steady, rel=1e-3)
    assert on.rmse == pytest.approx(steady, rel=0.05) and on.max_error < 1.1 * steady
    assert rest.max_error > 1.5 * on.max_error
    assert rest.error[-100:] == pytest.approx(steady, rel=1e-3)  # the transient dies out
    assert rest.peak_jerk > on.peak_jerk > 0
    # a velocity target that lags the position makes a tracking error
    lag = simulate_pd(t, x, np.zeros_like(v))
    assert lag.rmse > 1e-3


def test_jerk_of_cubic_and_peak_near() -> None:
    t = np.linspace(0, 1, 1001)
    x = (t**3)[:, None]
    j = jerk(t, x)
    assert np.allclose(j[5:-5], 6.0, atol=1e-6)
    peaks = peak_jerk_near(t, j, np.array([0.5, 5.0]), window=0.01)
    assert peaks[0] == pytest.approx(6.0, abs=1e-6) and np.isnan(peaks[1])


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"kappa_p": -1.0}, ParameterError, "kappa_p must be a positive"),
        ({"kappa_v": 0.0}, ParameterError, "kappa_v must be a positive"),
        ({"initial": "moving"}, DataError, "initial must be"),
    ],
)
def test_bad_gains(kwargs: dict, error: type, match: str) -> None:
    t, x, v = circle(duration=0.1)
    with pytest.raises(error, match=match):
        simulate_pd(t, x, v, **kwargs)


def test_bad_time_axis() -> None:
    t, x, v = circle(duration=0.1)
    t2 = t.copy()
    t2[10] += 3e-4
    with pytest.raises(DataError, match="uniformly spaced"):
        simulate_pd(t2, x, v)
    with pytest.raises(DataError, match=">= 3 samples"):
        simulate_pd(t[:2], x[:2], v[:2])
