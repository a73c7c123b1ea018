"""Model order by a measured criterion: the number of HMM states that generalises best to held-out cycles.

The DPGMM tiles a continuous conducting path, so its state count follows ``max_components`` (``docs/method.md``);
:func:`select_n_states` instead cross-validates ``n_states`` over cycles with scikit-learn's ``GridSearchCV``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ictus.errors import ParameterError
from ictus.learn.base import as_gestures, trajectory_scorer

__all__ = ["OrderSelection", "select_n_states"]

DEFAULT_CANDIDATES = (4, 6, 8, 10, 12, 16, None)


@dataclass(frozen=True)
class OrderSelection:
    """Outcome of :func:`select_n_states`.

    Attributes
    ----------
    n_states : int or None
        The chosen candidate (``None``: the DPGMM's own answer won).
    candidates : list
        What was tried, in order; ``scores`` (mean over folds, higher is better) and ``stds`` alongside.
    metric : str
    """

    n_states: int | None
    candidates: list[Any]
    scores: np.ndarray
    stds: np.ndarray
    metric: str


def select_n_states(
    gestures: Any,
    *,
    candidates: Sequence[int | None] = DEFAULT_CANDIDATES,
    cv: int = 3,
    metric: str = "tw_rmse",
    estimator: Any = None,
    bar_duration: float | None = None,
) -> OrderSelection:
    """Choose the number of HMM states by ``cv``-fold cross-validation over cycles.

    Every candidate is fitted on the training folds' cycles and scored by minus the mean ``metric``
    (:mod:`ictus.metrics`) between its learned positions and each held-out cycle
    (:meth:`~ictus.learn.base.BaseGeneraliser.score`); folds are contiguous blocks of cycles (no shuffling: bars
    next to each other are alike). ``None`` in ``candidates`` is the DPGMM's own count (Eq. 3), kept visible for
    comparison.

    Parameters
    ----------
    gestures : Gestures or array
    candidates : sequence of int or None
    cv : int
        Number of folds (>= 2; each training set keeps >= 3 cycles).
    metric : {"tw_rmse", "shape_rmse", "area"}
    estimator : KeypointGeneraliser, optional
        The learner to tune (default ``KeypointGeneraliser(random_state=0)``); its other parameters are kept.
    """
    from sklearn.model_selection import GridSearchCV, KFold

    from ictus.learn.generaliser import KeypointGeneraliser

    g = as_gestures(gestures, bar_duration=bar_duration)
    if isinstance(cv, bool) or not isinstance(cv, int) or cv < 2 or g.n_cycles // cv < 3:
        raise ParameterError(
            f"cv must be an int >= 2 leaving >= 3 cycles per fold, got {cv!r} for {g.n_cycles}"
        )
    cands = list(candidates)
    if not cands:
        raise ParameterError("candidates must not be empty")
    est = KeypointGeneraliser(random_state=0) if estimator is None else estimator
    search = GridSearchCV(
        est, {"n_states": cands}, cv=KFold(cv), scoring=trajectory_scorer(metric), refit=False
    )
    search.fit(g)
    scores = np.asarray(search.cv_results_["mean_test_score"], dtype=np.float64)
    stds = np.asarray(search.cv_results_["std_test_score"], dtype=np.float64)
    best = cands[int(np.argmax(scores))]
    return OrderSelection(n_states=best, candidates=cands, scores=scores, stds=stds, metric=metric)
