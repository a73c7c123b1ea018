"""MeanGeneraliser: the plain mean of the cycles as a gesture."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.baselines import MeanGeneraliser
from ictus.data import Gestures
from ictus.errors import ParameterError
from ictus.learn.generaliser import as_gestures


def gestures_of(data: np.ndarray, bar: float = 2.0) -> Gestures:
    return as_gestures(data, bar_duration=bar)


def sine_cycles(shifts: np.ndarray, n: int = 100) -> np.ndarray:
    phase = np.arange(n) / n
    out = []
    for s in shifts:
        a = 2 * np.pi * (phase - s)
        out.append(np.column_stack([np.sin(a), np.cos(2 * a), np.cos(a), -np.sin(2 * a)]))
    return np.array(out)


def test_mean_reproduces_the_sample_mean_and_is_periodic():
    data = sine_cycles(np.array([-0.03, 0.0, 0.02, 0.05]))
    g = gestures_of(data)
    est = MeanGeneraliser().fit(g)
    assert est.gesture_.method == "mean"
    assert est.fit_seconds_ > 0
    np.testing.assert_allclose(est.mean_, data.mean(axis=0))
    np.testing.assert_allclose(est.gesture_.evaluate(g.t), data.mean(axis=0), atol=2e-3)
    np.testing.assert_allclose(est.gesture_.evaluate(0.0), est.gesture_.evaluate(g.bar_duration), atol=1e-12)


def test_mean_flattens_time_shifted_cycles():
    data = sine_cycles(np.linspace(-0.1, 0.1, 7))
    est = MeanGeneraliser().fit(gestures_of(data))
    # averaging shifted sines shrinks the amplitude: the floor every aligned method must beat
    assert np.abs(est.mean_[:, 0]).max() < 0.95


def test_mean_open_mode():
    data = sine_cycles(np.zeros(3))
    est = MeanGeneraliser(periodic=False).fit(gestures_of(data))
    assert not est.gesture_.periodic
    g = gestures_of(data)
    np.testing.assert_allclose(est.gesture_.evaluate(g.t), data[0], atol=2e-3)


def test_mean_takes_arrays_with_their_bar_duration():
    with pytest.raises(ParameterError, match="bar_duration"):
        MeanGeneraliser().fit(np.zeros((3, 50, 4)))
    data = np.random.default_rng(0).normal(size=(3, 50, 4))
    est = MeanGeneraliser().fit(data, bar_duration=2.0)
    np.testing.assert_allclose(est.mean_, data.mean(axis=0))
