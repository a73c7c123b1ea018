"""Every generaliser is a scikit-learn estimator: clone, get_params(deep), check_is_fitted, GridSearchCV, checks."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import sklearn.exceptions
from sklearn.base import clone
from sklearn.model_selection import GridSearchCV, KFold
from sklearn.utils import estimator_checks
from sklearn.utils.validation import check_is_fitted

from ictus.baselines import (
    DBAGeneraliser,
    DMPGeneraliser,
    GMRGeneraliser,
    MeanGeneraliser,
    ProMPGeneraliser,
    UniformSplineGeneraliser,
)
from ictus.errors import DataError, IctusError, NotFittedError, ParameterError
from ictus.learn.base import BaseGeneraliser, trajectory_scorer
from ictus.learn.generaliser import KeypointGeneraliser

ESTIMATORS = [
    KeypointGeneraliser(random_state=0),
    UniformSplineGeneraliser(),
    GMRGeneraliser(n_components=4),
    DBAGeneraliser(),
    MeanGeneraliser(),
    ProMPGeneraliser(),
    DMPGeneraliser(),
]
IDS = [type(e).__name__ for e in ESTIMATORS]

#: scikit-learn's data-independent API checks: they all apply to trajectory learners and all must pass
API_CHECKS = (
    "check_estimator_cloneable",
    "check_no_attributes_set_in_init",
    "check_parameters_default_constructible",
    "check_get_params_invariance",
    "check_set_params",
    "check_estimator_repr",
    "check_do_not_raise_errors_in_init_or_set_params",
    "check_valid_tag_types",
    "check_estimator_tags_renamed",
    "check_mixin_order",
)

#: checks that cannot apply, and why (docs/method.md): each feeds a 2-D table (n_samples, n_features) where a
#: generaliser learns from a 3-D set of cycles (n_cycles, n_samples, positions then velocities) on a bar's time axis
NOT_APPLICABLE = {
    "check_fit_check_is_fitted": "fits a 2-D table; ictus's own test below fits cycles and calls check_is_fitted",
    "check_estimators_overwrite_params": "fits a 2-D table; test_fit_keeps_parameters below does it on cycles",
    "check_dont_overwrite_parameters": "fits a 2-D table; test_fit_keeps_parameters below does it on cycles",
    "check_estimator_sparse_tag": "fits a sparse 2-D matrix; cycles are dense 3-D arrays",
}


@pytest.fixture(scope="module")
def cycles():
    from ictus.preprocess import preprocess
    from ictus.simulate import simulate

    return preprocess(simulate(model=1, n_bars=14, random_state=5).recording)


@pytest.mark.parametrize("est", ESTIMATORS, ids=IDS)
def test_sklearn_api_checks(est):
    assert isinstance(est, BaseGeneraliser)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sklearn.exceptions.SkipTestWarning)
        estimator_checks.check_estimator(est)  # runs what the 3-D input tag allows
    for name in API_CHECKS:
        getattr(estimator_checks, name)(type(est).__name__, est)


@pytest.mark.parametrize("name", sorted(NOT_APPLICABLE))
def test_checks_that_cannot_apply_fail_on_the_table_input(name):
    # the documented reason is true: they fail because the input is a 2-D table, nothing else
    with pytest.raises((DataError, AssertionError), match="3 dimensions|sparse"):
        getattr(estimator_checks, name)("MeanGeneraliser", MeanGeneraliser())


@pytest.mark.parametrize("est", ESTIMATORS, ids=IDS)
def test_clone_params_fitted(est, cycles):
    twin = clone(est)
    assert twin is not est and twin.get_params(deep=True) == est.get_params(deep=True)
    with pytest.raises(NotFittedError) as info:
        twin.predict([0.0])
    assert isinstance(info.value, sklearn.exceptions.NotFittedError) and isinstance(info.value, IctusError)
    with pytest.raises(sklearn.exceptions.NotFittedError):
        check_is_fitted(twin)
    assert twin.fit(cycles) is twin
    check_is_fitted(twin)
    assert twin.predict(cycles.t).shape == (cycles.n_samples, cycles.n_dims)
    assert twin.fit_seconds_ > 0 and twin.n_cycles_ == cycles.n_cycles
    assert np.isfinite(twin.score(cycles)) and twin.score(cycles) < 0


@pytest.mark.parametrize("est", ESTIMATORS, ids=IDS)
def test_fit_keeps_parameters(est, cycles):
    before = clone(est).get_params(deep=False)
    fitted = clone(est).fit(cycles)
    assert fitted.get_params(deep=False) == before


def test_parameters_checked_at_the_top_of_fit(cycles):
    for est in (
        KeypointGeneraliser(max_components=0),
        DBAGeneraliser(max_iter=True),
        GMRGeneraliser(reg_covar=-1),
    ):
        with pytest.raises(ParameterError):
            est.fit(cycles)
        assert not hasattr(est, "gesture_")
    with pytest.raises(ParameterError, match="unknown parameter 'colour'"):
        MeanGeneraliser().set_params(colour="red")


def test_grid_search_over_cycles(cycles):
    search = GridSearchCV(
        KeypointGeneraliser(random_state=0),
        {"retime": [False, True]},
        cv=KFold(3),
        scoring=trajectory_scorer("shape_rmse"),
    ).fit(cycles)
    assert search.best_params_["retime"] in (False, True)
    assert np.isfinite(search.cv_results_["mean_test_score"]).all()
    # the scorer is minus the metric of ictus.metrics over the held-out cycles
    from ictus import metrics

    est = KeypointGeneraliser(random_state=0).fit(cycles[np.arange(8)])
    held = cycles[np.arange(8, cycles.n_cycles)]
    expect = -np.mean([metrics.shape_rmse(est.gesture_.position(held.t), c) for c in held.positions])
    assert trajectory_scorer("shape_rmse")(est, held) == pytest.approx(expect)
    with pytest.raises(ParameterError, match="metric"):
        trajectory_scorer("jerk")


def test_gestures_index_like_arrays(cycles):
    part = cycles[np.array([0, 2, 4])]
    assert len(part) == 3 and part.bars.tolist() == cycles.bars[[0, 2, 4]].tolist()
    with pytest.raises(DataError, match="one cycle"):
        cycles[0]
