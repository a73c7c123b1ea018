"""DMP baseline: pydmps' rhythmic and discrete formulas, roll-out to the limit cycle, goal reached."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.baselines import DMPGeneraliser, discrete_dmp, rhythmic_dmp
from ictus.baselines.dmp import _weights
from ictus.learn.generaliser import as_gestures


def _signal(n=200):
    a = 2 * np.pi * np.arange(n) / n
    return np.column_stack([np.sin(a) + 0.3 * np.sin(3 * a), np.cos(a), 0.5 * np.cos(2 * a)])


def test_lwr_weights_are_pydmps_gen_weights():
    # pydmps DMPs_rhythmic.gen_weights, its double loop written out
    rng = np.random.default_rng(1)
    psi, f = rng.random((200, 8)), rng.normal(size=(200, 3))
    expect = np.empty((8, 3))
    for d in range(3):
        for b in range(8):
            expect[b, d] = np.dot(psi[:, b], f[:, d]) / (np.sum(psi[:, b]) + 1e-10)
    np.testing.assert_allclose(_weights(psi, f, "lwr"), expect)


def test_rhythmic_rollout_imitates_and_is_periodic():
    y = _signal()
    pos, vel = rhythmic_dmp(y, 20, regression="least_squares")
    assert np.sqrt(np.mean((pos - y) ** 2)) < 0.01 * np.abs(y).max()
    # the roll-out has reached its limit cycle: one more period changes nothing
    pos5, _ = rhythmic_dmp(y, 20, regression="least_squares", n_periods=5)
    np.testing.assert_allclose(pos5, pos, atol=1e-6)
    # pydmps' locally weighted regression smooths the forcing term: the same basis imitates far worse
    lwr, _ = rhythmic_dmp(y, 20, regression="lwr")
    assert np.sqrt(np.mean((lwr - y) ** 2)) > 5 * np.sqrt(np.mean((pos - y) ** 2))
    np.testing.assert_allclose(vel[1:-1], np.gradient(pos, 2 * np.pi / 200, axis=0)[1:-1], atol=0.02)


@pytest.mark.parametrize("regression", ["lwr", "least_squares"])
def test_discrete_reaches_goal(regression):
    s = np.linspace(0, 1, 200)[:, None]
    y = np.hstack([s**2, np.sin(np.pi * s) + s, 1 - s])
    pos, _ = discrete_dmp(y, 30, regression=regression)
    assert np.abs(pos[0] - y[0]).max() < 1e-12
    # at the demonstration's end the canonical phase is still e^-1: the goal is approached, not reached
    assert np.abs(pos[-1] - y[-1]).max() < (0.1 if regression == "lwr" else 0.05)
    if regression == "least_squares":
        assert np.sqrt(np.mean((pos - y) ** 2)) < 0.03  # starts at rest (pydmps), the demo does not


def test_generaliser_fits_the_mean_cycle():
    y = np.hstack([_signal(), _signal()[:, :1]]) * 0.1
    cycles = y[None] * np.array([0.9, 1.0, 1.1])[:, None, None]
    est = DMPGeneraliser().fit(as_gestures(cycles, bar_duration=2.0))
    assert est.gesture_.method == "rhythmic_dmp"
    got = est.gesture_.evaluate(np.arange(200) * 0.01)
    assert np.sqrt(np.mean((got - y) ** 2)) < 0.01 * np.abs(y).max()
    assert (
        DMPGeneraliser(periodic=False).fit(as_gestures(cycles, bar_duration=2.0)).gesture_.method
        == "discrete_dmp"
    )
