import numpy as np
import pytest

from ictus.data import CHANNELS_2D, Gestures, Recording
from ictus.errors import DataError, ParameterError


def _recording(**changes):
    n = 1000
    fields = {
        "hand": np.zeros((n, 3, 3)),
        "chest": np.random.default_rng(0).normal(size=(n, 3, 3)),
        "sample_rate": 100.0,
        "beat_times": np.arange(17) * 0.5,
        "meter": 4,
    }
    fields.update(changes)
    return Recording(**fields)


def test_recording_properties():
    rec = _recording()
    assert rec.n_frames == 1000
    assert rec.duration == pytest.approx(10.0)
    assert rec.n_bars == 4
    np.testing.assert_allclose(rec.bar_lines, [0, 2, 4, 6, 8])
    assert not rec.hand.flags.writeable


@pytest.mark.parametrize(
    ("changes", "error", "match"),
    [
        ({"hand": np.zeros((1000, 3))}, DataError, "3 dimensions"),
        ({"hand": np.zeros((1000, 3, 2))}, DataError, "length 3 on axis 2"),
        ({"chest": np.zeros((999, 3, 3))}, DataError, "same number of frames"),
        ({"chest": np.zeros((1000, 2, 3))}, DataError, "at least 3 markers"),
        ({"hand": np.full((1000, 3, 3), np.inf)}, DataError, "infinite"),
        ({"beat_times": np.array([0.0, 0.5, 0.4, 1.0] * 4)}, DataError, "strictly increasing"),
        ({"beat_times": np.array([0.0, 0.5, np.nan, *list(np.arange(3, 20) * 0.5)])}, DataError, "NaN"),
        ({"beat_times": np.arange(12) * 0.5}, DataError, "at least 3 whole bars"),
        ({"sample_rate": 0.0}, ParameterError, "sample_rate"),
        ({"sample_rate": -100}, ParameterError, "sample_rate"),
        ({"meter": 0}, ParameterError, "meter"),
    ],
)
def test_recording_rejects_bad_input(changes, error, match):
    with pytest.raises(error, match=match):
        _recording(**changes)


def test_recording_allows_nan_markers():
    hand = np.zeros((1000, 3, 3))
    hand[10:20] = np.nan
    assert np.isnan(_recording(hand=hand).hand).sum() == 90


def _gestures(**changes):
    fields = {
        "data": np.zeros((5, 200, 4)),
        "t": np.arange(200) / 100.0,
        "channels": CHANNELS_2D,
        "bars": np.arange(1, 6),
        "bar_duration": 2.0,
    }
    fields.update(changes)
    return Gestures(**fields)


def test_gestures_properties():
    g = _gestures()
    assert g.shape == (5, 200, 4)
    assert g.positions.shape == (5, 200, 2)
    assert g.sample_rate == pytest.approx(100.0)
    np.testing.assert_allclose(g.goal_times, [0, 0.5, 1.0, 1.5])
    assert g.replace(normalisation="none").normalisation == "none"


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"data": np.zeros((2, 200, 4)), "bars": np.arange(2)}, "at least 3 cycles"),
        ({"channels": ("a", "b", "c", "d")}, "channels must be"),
        ({"data": np.zeros((5, 200, 6))}, "channel names"),
        ({"t": np.arange(200) / 50.0}, r"t must lie in"),
        ({"bars": np.arange(4)}, "bars must be"),
        ({"data": np.full((5, 200, 4), np.nan)}, "NaN"),
    ],
)
def test_gestures_rejects_bad_input(changes, match):
    with pytest.raises(DataError, match=match):
        _gestures(**changes)
