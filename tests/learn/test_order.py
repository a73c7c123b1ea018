"""Model order by cross-validation over cycles (GridSearchCV on Gestures), the DPGMM's answer kept beside it."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.errors import ParameterError
from ictus.learn.order import select_n_states


def test_select_n_states_cross_validates_over_cycles():
    from ictus.preprocess import preprocess
    from ictus.simulate import simulate

    g = preprocess(simulate(model=1, n_bars=14, random_state=3).recording)
    sel = select_n_states(g, candidates=(3, None), cv=3, metric="shape_rmse")
    assert sel.candidates == [3, None] and sel.scores.shape == (2,) and (sel.scores < 0).all()
    assert sel.n_states == [3, None][int(np.argmax(sel.scores))]
    with pytest.raises(ParameterError, match="cv"):
        select_n_states(g, cv=7)
