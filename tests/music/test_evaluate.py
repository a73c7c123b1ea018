"""Beat evaluation matches mir_eval's own numbers on its fixtures; octave-error helpers."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ictus.errors import DataError
from ictus.music.beatfile import read_beats
from ictus.music.evaluate import METRIC_NAMES, evaluate_beats, is_octave_error, octave_ratio


@pytest.mark.parametrize("i", range(10))
def test_matches_mir_eval_fixtures(shared_data, i):
    folder = shared_data / "beats_mir_eval"
    ref = read_beats(folder / f"ref{i:02d}.txt")
    est = read_beats(folder / f"est{i:02d}.txt")
    expected = json.loads((folder / f"output{i:02d}.json").read_text())
    scores = evaluate_beats(ref.times, est)
    for key, name in METRIC_NAMES.items():
        assert scores[key] == pytest.approx(expected[name], abs=1e-9), key


def test_perfect_and_empty():
    ref = np.arange(0.0, 30.0, 0.5)
    perfect = evaluate_beats(ref, ref)
    assert perfect["f_measure"] == 1.0 and perfect["cmlt"] == 1.0 and perfect["amlt"] == 1.0
    assert set(evaluate_beats(ref, np.zeros(0)).values()) == {0.0}
    assert set(evaluate_beats(ref, np.array([1.0, 2.0])).values()) == {0.0}  # all trimmed (< 5 s)


def test_double_tempo_is_any_level_only():
    ref = np.arange(0.0, 30.0, 0.6)
    double = np.arange(0.0, 30.0, 0.3)
    scores = evaluate_beats(ref, double)
    assert scores["cmlt"] < 0.1 and scores["amlt"] > 0.9
    assert octave_ratio(ref, double) == pytest.approx(2.0)
    assert is_octave_error(ref, double) and not is_octave_error(ref, ref + 0.01)


@pytest.mark.parametrize(
    ("ref", "est", "match"),
    [
        ([6.0, 5.0], [6.0, 7.0], "reference beat times must be strictly increasing"),
        ([6.0, 7.0], [[6.0, 7.0]], "estimated beat times must have 1 dimensions"),
        ([6.0, np.nan], [6.0, 7.0], "NaN"),
        ([-1.0, 7.0], [6.0, 7.0], "negative times"),
    ],
)
def test_bad_lists(ref, est, match):
    with pytest.raises(DataError, match=match):
        evaluate_beats(ref, est)


@pytest.mark.parametrize("seed", range(4))
def test_fast_p_score_equals_mir_eval(seed):
    import mir_eval

    from ictus.music.evaluate import _p_score

    rng = np.random.default_rng(seed)
    ref = np.cumsum(rng.uniform(0.3, 0.7, 60)) + 5.0
    kept = ref[rng.random(60) < 0.8]
    est = np.unique(np.round(kept + rng.normal(0, 0.03, kept.size), 3))
    est = np.concatenate([est, est[-1] + np.cumsum(rng.uniform(0.2, 0.4, 5))])
    assert _p_score(ref, est) == pytest.approx(mir_eval.beat.p_score(ref, est), abs=1e-12)
