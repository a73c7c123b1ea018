import numpy as np
import pytest

from ictus.errors import DataError, ParameterError, QualityWarning
from ictus.preprocess import preprocess
from ictus.preprocess.gaps import fill_gaps, nan_runs
from ictus.simulate import simulate


def test_nan_runs():
    starts, stops = nan_runs(np.array([1, 1, 0, 0, 1, 0, 1, 1, 1], dtype=bool))
    assert starts.tolist() == [0, 4, 6] and stops.tolist() == [2, 5, 9]


def test_fills_short_gaps_and_leaves_long_ones():
    fs = 100.0
    t = np.arange(600) / fs
    x = np.column_stack([np.sin(2 * np.pi * t), np.cos(2 * np.pi * 0.5 * t)])
    holes = x.copy()
    holes[100:115, 0] = np.nan  # 0.15 s: filled
    holes[300:360, 1] = np.nan  # 0.6 s: too long
    holes[:5, 1] = np.nan  # at the start: never filled
    filled, unfilled = fill_gaps(holes, sample_rate=fs, max_gap=0.2)
    np.testing.assert_allclose(filled[100:115, 0], x[100:115, 0], atol=2e-3)
    assert np.isnan(filled[300:360, 1]).all() and np.isnan(filled[:5, 1]).all()
    assert unfilled.sum() == 65 and unfilled[300:360].all()


def test_max_gap_zero_fills_nothing_and_bad_values_raise():
    x = np.arange(20.0)
    x[5] = np.nan
    filled, unfilled = fill_gaps(x, sample_rate=10.0, max_gap=0.0)
    assert np.isnan(filled[5]) and unfilled[5]
    with pytest.raises(ParameterError, match="max_gap"):
        fill_gaps(x, sample_rate=10.0, max_gap=-1)
    with pytest.raises(DataError, match="infinite"):
        fill_gaps(np.r_[x, np.inf], sample_rate=10.0)
    sparse = np.full(20, np.nan)
    sparse[[0, 10, 19]] = 1.0
    with pytest.raises(DataError, match="only 3 valid samples"):
        fill_gaps(sparse, sample_rate=100.0)


def test_preprocess_fills_short_gaps_and_excludes_bars_with_long_ones():
    sim = simulate(model=1, n_bars=8, random_state=0, noise=0.0)
    rec = sim.recording
    clean = preprocess(rec)
    hand = np.array(rec.hand)
    fs = rec.sample_rate
    bar3 = round((rec.bar_lines[3] + 0.7) * fs)
    bar5 = round((rec.bar_lines[5] + 0.7) * fs)
    hand[bar3 : bar3 + 12, 0] = np.nan  # 0.12 s in bar 3: filled
    hand[bar5 : bar5 + 50, 1] = np.nan  # 0.5 s in bar 5: bar excluded
    holed = type(rec)(
        hand=hand, chest=rec.chest, sample_rate=fs, beat_times=rec.beat_times, metadata=rec.metadata
    )
    with pytest.warns(QualityWarning, match=r"1 bar\(s\) excluded.*\[5\]"):
        g = preprocess(holed)
    assert g.bars.tolist() == [1, 2, 3, 4, 6]
    assert g.metadata["preprocess"]["excluded_bars"]["5"] == "gap"
    i3 = list(clean.bars).index(3)
    np.testing.assert_allclose(g.positions[2], clean.positions[i3], atol=1e-3)  # metres
    np.testing.assert_allclose(g.velocities[2], clean.velocities[i3], atol=0.01)  # m/s
