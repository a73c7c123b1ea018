import numpy as np
import pytest

from ictus.errors import DataError, ParameterError
from ictus.preprocess.segment import bar_lines, segment


def test_non_integer_frames_per_bar():
    fs = 100.0
    t = np.arange(1200) / fs
    signal = np.column_stack([np.sin(1.3 * t), np.cos(0.7 * t) * t])
    lines = 0.537 + np.arange(5) * 2.3713  # 237.13 frames per bar, not on a frame
    cycles, inside = segment(signal, sample_rate=fs, lines=lines, n_samples=200)
    assert cycles.shape == (4, 200, 2) and inside.all()
    ts = lines[:-1, None] + np.arange(200)[None, :] * 2.3713 / 200
    np.testing.assert_allclose(cycles[..., 0], np.sin(1.3 * ts), atol=2e-7)
    np.testing.assert_allclose(cycles[..., 1], np.cos(0.7 * ts) * ts, atol=2e-6)


def test_bars_outside_the_take_are_flagged():
    signal = np.zeros((300, 1))
    cycles, inside = segment(signal, sample_rate=100.0, lines=np.array([0.5, 1.5, 2.5, 3.5]), n_samples=10)
    assert inside.tolist() == [True, True, False]
    assert np.isnan(cycles[2]).all() and not np.isnan(cycles[:2]).any()


def test_bar_lines_take_every_meter_th_beat():
    beats = np.arange(14) * 0.5  # 13 beats make 3 bars of 4; the 14th starts an incomplete bar
    np.testing.assert_allclose(bar_lines(beats, 4), [0.0, 2.0, 4.0, 6.0])


@pytest.mark.parametrize(
    ("beats", "error", "match"),
    [
        (np.arange(12) * 0.5, DataError, "at least 3 whole bars"),
        (np.r_[0.0, 0.5, 0.4, np.arange(3, 16) * 0.5], DataError, "strictly increasing"),
        (np.r_[np.arange(12) * 0.5, np.nan], DataError, "NaN"),
    ],
)
def test_bad_beats(beats, error, match):
    with pytest.raises(error, match=match):
        bar_lines(beats, 4)


def test_bad_segment_input():
    with pytest.raises(DataError, match="NaN"):
        segment(np.full((50, 2), np.nan), sample_rate=100.0, lines=np.array([0.0, 0.2]))
    with pytest.raises(ParameterError, match="sample_rate"):
        segment(np.zeros((50, 2)), sample_rate=0.0, lines=np.array([0.0, 0.2]))
    with pytest.raises(DataError, match="2 dimensions"):
        segment(np.zeros(50), sample_rate=100.0, lines=np.array([0.0, 0.2]))
