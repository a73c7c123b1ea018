"""Outlier cycles: robust distance to the median cycle after DTW alignment, MAD threshold, drop on request."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.data import CHANNELS_2D, Gestures
from ictus.errors import DataError, ParameterError
from ictus.preprocess.outliers import cycle_distances, drop_outliers, find_outliers, robust_scores


def _cycles(n_cycles=30, n=100, shift=0.05, noise=0.01, seed=0):
    """Cycles of one 2-s bar: a figure with its velocity, each shifted in time and noisy."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / n * 2.0
    out = []
    for _ in range(n_cycles):
        s = t + rng.uniform(-shift, shift)
        pos = np.stack([np.sin(np.pi * s) * 0.2, np.cos(2 * np.pi * s) * 0.15], axis=-1)
        vel = np.stack([np.pi * np.cos(np.pi * s) * 0.2, -2 * np.pi * np.sin(2 * np.pi * s) * 0.15], axis=-1)
        out.append(np.concatenate([pos, vel], axis=-1) + noise * rng.standard_normal((n, 4)))
    return t, np.array(out)


def _gestures(data, t):
    return Gestures(data=data, t=t, channels=CHANNELS_2D, bars=np.arange(1, len(data) + 1), bar_duration=2.0)


def test_clean_set_has_no_outliers():
    t, data = _cycles()
    report = find_outliers(_gestures(data, t))
    assert report.n_outliers == 0 and report.aligned
    assert report.summary() == "no outlier cycles among 30 (robust z > 3.5, after DTW alignment)"


@pytest.mark.parametrize("damage", ["small", "shape", "spike"])
def test_damaged_cycles_are_found(damage):
    t, data = _cycles()
    bad = [4, 17]
    for c in bad:
        if damage == "small":
            data[c] *= 0.4  # a hesitant, small gesture
        elif damage == "shape":
            data[c, :, 1] = -data[c, :, 1]  # upside down
        else:
            data[c, 40:46] += 0.5  # a marker swap for a few samples
    report = find_outliers(_gestures(data, t))
    assert sorted(report.outliers.tolist()) == bad
    assert sorted(report.bars.tolist()) == [5, 18]
    assert (report.scores[bad] > 3.5).all()
    assert "2 outlier cycle(s) of 30 (after DTW alignment): bar" in report.summary()


def test_alignment_forgives_timing_but_not_shape():
    t, data = _cycles(shift=0.0, noise=0.002)
    late = np.roll(data[3], 12, axis=0)  # the same gesture, 0.24 s late
    data[3] = late
    aligned = cycle_distances(data, align=True)
    plain = cycle_distances(data, align=False)
    assert plain[3] > 10 * np.median(plain)  # Euclidean: far from the median
    assert aligned[3] < 0.5 * plain[3]  # DTW: much closer
    report = find_outliers(_gestures(data, t), align=False)
    assert report.outliers.tolist() == [3] and not report.aligned


def test_robust_scores():
    np.testing.assert_allclose(
        robust_scores(np.array([1.0, 2.0, 3.0, 4.0, 100.0])), [-1.349, -0.6745, 0, 0.6745, 65.4265]
    )
    # more than half identical: only the different one scores
    assert robust_scores(np.array([1.0, 1.0, 1.0, 5.0])).tolist() == [0.0, 0.0, 0.0, np.inf]


def test_drop_outliers_keeps_the_rest_and_records_bars():
    t, data = _cycles()
    data[7] *= 0.3
    kept, report = drop_outliers(_gestures(data, t))
    assert report.bars.tolist() == [8]
    assert kept.n_cycles == 29 and 8 not in kept.bars.tolist()
    assert kept.metadata["outlier_bars"] == [8]
    np.testing.assert_array_equal(kept.data[7], data[8])


def test_errors():
    t, data = _cycles(n_cycles=4)
    data[0] *= 0.1
    data[1] *= 0.1
    g = _gestures(data, t)
    with pytest.raises(ParameterError, match="threshold must be a positive"):
        find_outliers(g, threshold=0)
    report = find_outliers(g, threshold=0.01)
    with pytest.raises(DataError, match=r"dropping 2 outlier cycles would leave 2; at least 3 are needed"):
        drop_outliers(g, report)
    t5, data5 = _cycles(n_cycles=5)
    with pytest.raises(DataError, match="covers 4 cycles but the gestures have 5"):
        drop_outliers(_gestures(data5, t5), report)
    with pytest.raises(ParameterError, match="needs Gestures"):
        find_outliers(data)


@pytest.mark.parametrize("model", [1, 3])
def test_finds_the_simulators_warm_up_and_cool_down_cycles(model):
    from ictus.preprocess import preprocess
    from ictus.simulate import simulate

    rec = simulate(model=model, subject=1, n_bars=20, random_state=0).recording
    report = find_outliers(preprocess(rec, drop_first=0, drop_last=0))
    assert sorted(report.bars[:2].tolist()) == [0, 19]  # the two most outlying
    assert report.n_outliers <= 4


def test_provenance_of_flagged_and_dropped_cycles():
    from ictus.preprocess.outliers import flag_outliers

    t, data = _cycles(n_cycles=10)
    data[3] *= 0.3
    meta = {"preprocess": {"excluded_bars": {"0": "first"}, "cycle_means": np.arange(10.0)[:, None].tolist()}}
    g = _gestures(data, t).replace(metadata=meta)
    flagged, report = flag_outliers(g)
    assert flagged.n_cycles == 10 and flagged.metadata["outliers"]["dropped"] is False
    assert list(flagged.metadata["outliers"]["scores"]) == ["4"]  # bar 4 = cycle 3
    kept, _ = drop_outliers(g, report)
    assert kept.metadata["outliers"]["dropped"] is True and kept.metadata["outlier_bars"] == [4]
    assert kept.metadata["preprocess"]["excluded_bars"] == {"0": "first", "4": "outlier"}
    assert [m[0] for m in kept.metadata["preprocess"]["cycle_means"]] == [0, 1, 2, 4, 5, 6, 7, 8, 9]
    assert g.metadata["preprocess"]["excluded_bars"] == {"0": "first"}  # the input is not changed
    other = _gestures(data[::-1].copy(), t)
    with pytest.raises(DataError, match="find the outliers of these gestures"):
        drop_outliers(other.replace(bars=other.bars + 100), report)
