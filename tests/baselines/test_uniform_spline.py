"""UniformSplineGeneraliser: equidistant-knot periodic spline fitted to the unwarped cycles."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.baselines import UniformSplineGeneraliser, interior_knot_count
from ictus.data import Gestures
from ictus.errors import ParameterError
from ictus.learn.generaliser import as_gestures


def gestures_of(data: np.ndarray, bar: float = 2.0) -> Gestures:
    return as_gestures(data, bar_duration=bar)


def smooth_cycles(n_cycles: int = 4, n: int = 100) -> np.ndarray:
    a = 2 * np.pi * np.arange(n) / n
    one = np.column_stack([np.sin(a), np.cos(a), 0.5 * np.sin(2 * a), np.cos(2 * a)])
    return np.repeat(one[None], n_cycles, axis=0)


@pytest.mark.parametrize("n_knots", [6, 8, 12])
def test_knot_count_and_equidistance(n_knots):
    g = gestures_of(smooth_cycles())
    est = UniformSplineGeneraliser(n_knots=n_knots).fit(g)
    assert interior_knot_count(est.gesture_) == n_knots
    np.testing.assert_allclose(np.diff(est.knot_times_), g.bar_duration / (n_knots + 1))
    assert est.gesture_.method == "uniform_spline"
    assert est.fit_seconds_ > 0


def test_recovers_a_smooth_cycle_and_joins_at_the_bar_line():
    data = smooth_cycles()
    g = gestures_of(data)
    gesture = UniformSplineGeneraliser(n_knots=12).fit(g).gesture_
    np.testing.assert_allclose(gesture.evaluate(g.t), data[0], atol=5e-3)
    for nu in (0, 1, 2):
        np.testing.assert_allclose(
            gesture.evaluate(0.0, nu=nu), gesture.evaluate(g.bar_duration, nu=nu), atol=1e-9
        )


def test_few_knots_flatten_a_sharp_extremum():
    n = 200
    phase = np.arange(n) / n
    peak = np.exp(-(((phase - 0.5) / 0.03) ** 2))
    data = np.repeat(np.column_stack([peak, peak, peak, peak])[None], 3, axis=0)
    gesture = UniformSplineGeneraliser(n_knots=6).fit(gestures_of(data)).gesture_
    assert gesture.evaluate(1.0)[0] < 0.9


def test_open_mode_is_not_periodic():
    g = gestures_of(smooth_cycles())
    gesture = UniformSplineGeneraliser(periodic=False).fit(g).gesture_
    assert not gesture.periodic
    assert gesture.period == pytest.approx(g.t[-1])


@pytest.mark.parametrize("bad", [0, -1, 2.5, True])
def test_bad_knot_counts(bad):
    with pytest.raises(ParameterError, match="n_knots"):
        UniformSplineGeneraliser(n_knots=bad).fit(gestures_of(smooth_cycles()))


def test_array_needs_bar_duration():
    with pytest.raises(ParameterError, match="bar_duration"):
        UniformSplineGeneraliser().fit(smooth_cycles())
