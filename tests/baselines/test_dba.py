"""DTW barycenter averaging and the DBA baseline."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.baselines import DBAGeneraliser, dba, interior_knot_count
from ictus.data import Gestures
from ictus.errors import ConvergenceWarning, ParameterError
from ictus.learn.generaliser import as_gestures


def gestures_of(data: np.ndarray, bar: float = 2.0) -> Gestures:
    return as_gestures(data, bar_duration=bar)


def shifted_bumps(centres, n: int = 100, width: float = 0.04) -> np.ndarray:
    phase = np.arange(n) / n
    out = []
    for c in centres:
        b = np.exp(-(((phase - c) / width) ** 2))
        out.append(np.column_stack([b, 0.5 * b, np.zeros(n), np.zeros(n)]))
    return np.array(out)


def test_identical_series_are_their_own_barycenter():
    x = shifted_bumps([0.5, 0.5, 0.5])
    r = dba(x, max_iter=3)
    np.testing.assert_allclose(r.average, x[0], atol=1e-12)
    assert r.converged


def test_dba_keeps_the_peak_that_the_mean_flattens():
    x = shifted_bumps([0.4, 0.45, 0.5, 0.55, 0.6])
    assert x.mean(axis=0)[:, 0].max() < 0.6
    r = dba(x, max_iter=10)
    assert r.average[:, 0].max() > 0.95
    # the inertia goes down
    assert r.costs[-1] < r.costs[0]


@pytest.mark.parametrize("init", [None, 2, "mean"])
def test_inits(init):
    r = dba(shifted_bumps([0.45, 0.5, 0.55]), init=init, max_iter=5)
    assert r.init_index == {None: 1, 2: 2, "mean": -1}[init]


@pytest.mark.parametrize(
    ("kwargs", "match"), [({"init": 7}, "init"), ({"init": "median"}, "init"), ({"max_iter": 0}, "max_iter")]
)
def test_bad_parameters(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        dba(shifted_bumps([0.5, 0.5, 0.5]), **kwargs)


def test_unconverged_with_tolerance_warns():
    with pytest.warns(ConvergenceWarning, match="did not converge"):
        r = dba(shifted_bumps([0.3, 0.5, 0.7]), max_iter=1, tol=1e-12)
    assert not r.converged


def test_dba_generaliser_spline():
    data = shifted_bumps([0.45, 0.5, 0.55], width=0.1)
    g = gestures_of(data)
    est = DBAGeneraliser(n_knots=10).fit(g)
    assert est.gesture_.method == "dba"
    assert interior_knot_count(est.gesture_) == 10
    np.testing.assert_allclose(est.gesture_.evaluate(0.0), est.gesture_.evaluate(g.bar_duration), atol=1e-9)
    assert est.fit_seconds_ > 0
    dense = DBAGeneraliser(n_knots=None).fit(g).gesture_
    assert interior_knot_count(dense) > 40
    assert not DBAGeneraliser(periodic=False).fit(g).gesture_.periodic
