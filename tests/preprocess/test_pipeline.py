import numpy as np
import pytest

from ictus.data import CHANNELS_3D, Recording
from ictus.errors import DataError, ParameterError
from ictus.preprocess import extract_cycles, preprocess
from ictus.simulate import simulate


@pytest.fixture(scope="module")
def take():
    return simulate(model=1, subject=1, n_bars=40, random_state=0).recording


def test_forty_bars_give_38_cycles(take):
    g = preprocess(take)
    assert g.shape == (38, 200, 4)
    assert g.bars.tolist() == list(range(1, 39))
    np.testing.assert_allclose(g.t[:3], [0.0, 0.01, 0.02])
    assert g.bar_duration == pytest.approx(2.0)
    assert g.metadata["model"] == 1 and g.metadata["preprocess"]["excluded_bars"] == {
        "0": "first",
        "39": "last",
    }
    np.testing.assert_allclose(g.data.mean(axis=1), 0, atol=1e-12)
    means = np.asarray(g.metadata["preprocess"]["cycle_means"])
    assert means.shape == (38, 4)


def test_options(take):
    g3 = preprocess(take, three_d=True, drop_first=0, n_samples=100, normalisation="detrend-scale")
    assert g3.shape == (39, 100, 6) and g3.channels == CHANNELS_3D and g3.normalisation == "detrend_scale"
    assert g3.bars[0] == 0
    depth = preprocess(take, three_d=True, normalisation="none").positions[..., 2]
    assert 0.2 < depth.mean() < 0.6  # the hand is in front of the chest


def test_raw_cycles_are_in_the_chest_frame(take):
    cyc = extract_cycles(take)
    assert cyc.data.shape == (38, 200, 4)
    assert 0.15 < cyc.data[..., 0].mean() < 0.45  # right hand: to the subject's right of the chest centre


def _rec(**changes):
    base = {
        "hand": np.zeros((700, 3, 3)),
        "chest": np.tile(np.array([[-0.1, 0, 0], [0.1, 0, 0], [0, 0, -0.1]]), (700, 1, 1)),
        "sample_rate": 100.0,
        "beat_times": np.arange(13) * 0.5,
    }
    base.update(changes)
    return Recording(**base)


@pytest.mark.parametrize(
    ("changes", "error", "match"),
    [
        ({"hand": np.zeros((700, 3))}, DataError, "hand markers must have 3 dimensions"),
        ({"chest": np.zeros((600, 3, 3))}, DataError, "same number of frames"),
        ({"beat_times": np.r_[np.arange(12) * 0.5, np.nan]}, DataError, "beat_times contains 1 NaN"),
        ({"beat_times": np.arange(12) * 0.5}, DataError, "at least 3 whole bars"),
        ({"beat_times": np.r_[0.0, 1.0, 0.5, np.arange(3, 13) * 0.5]}, DataError, "strictly increasing"),
        ({"sample_rate": 0.0}, ParameterError, "sample_rate must be a positive"),
    ],
)
def test_bad_recordings(changes, error, match):
    with pytest.raises(error, match=match):
        _rec(**changes)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"n_samples": 4}, ParameterError, "n_samples must be >= 8"),
        ({"normalisation": "zscore"}, ParameterError, "normalisation must be one of"),
        ({"window": 0.0}, ParameterError, "window must be a positive"),
        ({"drop_first": -1}, ParameterError, "drop_first must be >= 0"),
        ({"drop_first": 2, "drop_last": 1}, DataError, "only 0 of 3 bars are usable"),
    ],
)
def test_bad_parameters(kwargs, error, match):
    with pytest.raises(error, match=match):
        preprocess(_rec(), **kwargs)


def test_not_a_recording():
    with pytest.raises(ParameterError, match="must be an ictus.data.Recording"):
        preprocess(np.zeros((10, 3, 3)))


def test_lab_up_from_metadata_undoes_a_swapped_chest_marker_order(take):
    swapped = Recording(
        hand=take.hand,
        chest=take.chest[:, [1, 0, 2]],
        sample_rate=take.sample_rate,
        beat_times=take.beat_times,
        metadata=take.metadata,  # lab_up = "z"
    )
    np.testing.assert_allclose(preprocess(swapped).data, preprocess(take).data, atol=1e-9)
    mirrored = preprocess(swapped, up=None)  # trusting the marker order: a half turn in the plane
    np.testing.assert_allclose(mirrored.data, -preprocess(take).data, atol=1e-9)


def test_first_and_last_are_counted_among_recorded_bars(take):
    # beats running two bars past the end of the take (as a --bpm metronome would)
    beats = np.r_[take.beat_times, take.beat_times[-1] + 0.5 * np.arange(1, 9)]
    longer = Recording(hand=take.hand, chest=take.chest, sample_rate=take.sample_rate, beat_times=beats)
    g = preprocess(longer)
    assert g.bars.tolist() == list(range(1, 39))
    reasons = g.metadata["preprocess"]["excluded_bars"]
    assert reasons == {"0": "first", "39": "last", "40": "outside recording", "41": "outside recording"}


def _rotated_y_up(take, *, swap=True, metadata=None):
    z_to_y = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])  # (X, Y, Z) → (X, Z, -Y)
    chest = take.chest[:, [1, 0, 2]] if swap else take.chest
    return Recording(
        hand=take.hand @ z_to_y.T,
        chest=chest @ z_to_y.T,
        sample_rate=take.sample_rate,
        beat_times=take.beat_times,
        metadata={} if metadata is None else metadata,
    )


def test_auto_up_is_robust_to_a_wrong_or_missing_declaration(take):
    from ictus.errors import QualityWarning

    reference = preprocess(take).data
    # declared right: used as is
    g = preprocess(_rotated_y_up(take, metadata={"lab_up": "y", "lab_up_source": "test"}))
    info = g.metadata["preprocess"]["lab_up"]
    assert info["used"] == "y" and info["source"] == "metadata: test" and info["alignment"] > 0.95
    np.testing.assert_allclose(g.data, reference, atol=1e-9)
    # declared wrong (a Motive export in the Z-up convention, or a mislabelled file): warned, then detected
    wrong = _rotated_y_up(take, metadata={"lab_up": "z", "lab_up_source": "Qualisys default"})
    with pytest.warns(
        QualityWarning, match=r"says the lab's up axis is z \(Qualisys default\) but the chest's"
    ):
        g = preprocess(wrong)
    assert g.metadata["preprocess"]["lab_up"]["used"] == "y"
    assert g.metadata["preprocess"]["lab_up"]["doubted"] == "z"
    np.testing.assert_allclose(g.data, reference, atol=1e-9)
    # not declared: the lab axis closest to the chest's vertical, taken positive
    g = preprocess(_rotated_y_up(take))
    assert g.metadata["preprocess"]["lab_up"]["source"].startswith("detected")
    np.testing.assert_allclose(g.data, reference, atol=1e-9)
    # a given axis wins, with a warning when the chest disagrees with it
    with pytest.warns(QualityWarning, match=r"the chest's vertical is 9\d° from the given up axis x"):
        preprocess(take, up="x")
    g = preprocess(_rotated_y_up(take), up="-y")  # a deliberate "-y" turns the pattern upside down
    assert g.metadata["preprocess"]["lab_up"] == {
        "used": "-y", "source": "given", "alignment": pytest.approx(1.0, abs=0.05), "flipped": False
    }  # fmt: skip
    np.testing.assert_allclose(g.data, -reference, atol=1e-9)


def test_auto_up_without_a_clear_vertical_trusts_the_marker_order(take):
    from ictus.preprocess.pipeline import resolve_up

    tilted = np.tile([0.5, 0.5, np.sqrt(0.5)], (5, 1))  # 45° from z, 60° from x and y: no clear vertical
    vec, info = resolve_up("auto", {}, tilted)
    assert vec is None and info["source"].startswith("none")
    vec, info = resolve_up("auto", {}, tilted * [1, 1, 1.6])  # 28° from z: detected
    assert vec.tolist() == [0, 0, 1] and info["used"] == "z"
    vec, info = resolve_up("auto", {}, np.full((4, 3), np.nan))  # no valid chest frame
    assert vec is None and info["used"] is None
    vec, info = resolve_up(None, {"lab_up": "z"}, tilted)
    assert vec is None and info["source"].startswith("none: chest marker order")


@pytest.mark.parametrize("n", [10**20, 10_001])
def test_samples_per_bar_are_bounded(n):
    # `preprocess --samples 99999999999999999999` reached numpy's "Maximum allowed size exceeded" (bad-input sweep)
    rec = simulate(model=1, n_bars=6, random_state=0).recording
    with pytest.raises(ParameterError, match=r"^n_samples must be at most 10000"):
        preprocess(rec, n_samples=n)


def test_too_many_samples_per_bar_is_one_line_and_writes_nothing(tmp_path, capsys):
    from ictus.cli.main import main
    from ictus.io.npz import save_recording

    save_recording(simulate(model=1, n_bars=6, random_state=0).recording, tmp_path / "rec.npz")
    out = tmp_path / "out.npz"
    code = main(
        ["preprocess", str(tmp_path / "rec.npz"), "--out", str(out), "--samples", "99999999999999999999"]
    )
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("error: n_samples must be at most") and err.count("\n") == 1
    assert not out.exists()
