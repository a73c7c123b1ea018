"""Stiffness schedule from the gesture's spread: low variance → stiff; tracking with it."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.errors import DataError, ParameterError
from ictus.learn.generaliser import KeypointGeneraliser
from ictus.robot.pd import simulate_pd
from ictus.robot.stiffness import StiffnessSchedule, stiffness_schedule, track_with_schedule


@pytest.fixture(scope="module")
def gesture():
    from ictus.preprocess import preprocess
    from ictus.simulate import simulate

    return (
        KeypointGeneraliser(random_state=0).fit(preprocess(simulate(model=1, n_bars=12).recording)).gesture_
    )


def test_low_variance_is_stiff(gesture):
    t = np.arange(200) * gesture.period / 200
    sched = stiffness_schedule(gesture, t, kappa_p_min=100.0, kappa_p_max=2500.0)
    sigma = np.sqrt(np.sum(gesture.std(t)[:, : gesture.n_spatial] ** 2, axis=1))
    assert sched.kappa_p[np.argmin(sigma)] == pytest.approx(2500.0)
    assert sched.kappa_p[np.argmax(sigma)] == pytest.approx(100.0)
    # monotone: more spread, less stiffness
    order = np.argsort(sigma)
    assert (np.diff(sched.kappa_p[order]) <= 1e-9).all()
    np.testing.assert_allclose(sched.kappa_v, 2 * np.sqrt(sched.kappa_p))


def test_constant_schedule_is_the_pd_simulation(gesture):
    t = np.arange(400) * gesture.period / 400
    x, v = gesture.position(t), gesture.velocity(t)
    ref = simulate_pd(t, x, v, kappa_p=400.0, kappa_v=40.0)
    sched = StiffnessSchedule(t=t, kappa_p=np.full(t.size, 400.0), kappa_v=np.full(t.size, 40.0))
    pos, vel = track_with_schedule(x, v, sched)
    np.testing.assert_allclose(pos, ref.position, atol=1e-9)
    np.testing.assert_allclose(vel, ref.velocity, atol=1e-7)


def test_errors(gesture):
    from ictus.learn.gesture import GeneralisedGesture

    with pytest.raises(ParameterError, match="exceeds"):
        stiffness_schedule(gesture, [0.0, 0.1], kappa_p_min=10.0, kappa_p_max=1.0)
    bare = GeneralisedGesture(**{**gesture._fields(), "spread": None})
    with pytest.raises(DataError, match="no spread"):
        stiffness_schedule(bare, [0.0, 0.1])
