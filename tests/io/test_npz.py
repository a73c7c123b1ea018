import numpy as np
import pytest

from ictus.data import CHANNELS_2D, Gestures, Recording
from ictus.errors import FormatError
from ictus.io.npz import load_any, load_gestures, load_recording, save_gestures, save_recording


@pytest.fixture
def recording():
    rng = np.random.default_rng(1)
    hand = rng.normal(size=(600, 3, 3))
    hand[5:9, 1] = np.nan
    return Recording(
        hand=hand,
        chest=rng.normal(size=(600, 3, 3)),
        sample_rate=100,
        beat_times=np.arange(13) * 0.5,
        metadata={"subject": 1, "note": "x"},
    )


def test_recording_round_trip(tmp_path, recording):
    path = save_recording(recording, tmp_path / "rec.npz")
    back = load_recording(path)
    np.testing.assert_array_equal(back.hand, recording.hand)
    np.testing.assert_array_equal(back.beat_times, recording.beat_times)
    assert back.metadata == {"subject": 1, "note": "x"}
    assert isinstance(load_any(path), Recording)


def test_gestures_round_trip(tmp_path):
    g = Gestures(
        data=np.random.default_rng(2).normal(size=(4, 50, 4)),
        t=np.arange(50) / 25,
        channels=CHANNELS_2D,
        bars=np.arange(1, 5),
        bar_duration=2.0,
        metadata={"model": 3},
    )
    back = load_gestures(save_gestures(g, tmp_path / "g.npz"))
    np.testing.assert_array_equal(back.data, g.data)
    assert back.channels == CHANNELS_2D
    assert back.metadata["model"] == 3
    with pytest.raises(FormatError, match="expected ictus.recording"):
        load_recording(tmp_path / "g.npz")


def test_rejects_garbage_and_newer_versions(tmp_path, recording):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(FormatError, match="not a readable"):
        load_any(bad)
    path = save_recording(recording, tmp_path / "rec.npz")
    with np.load(path) as npz:
        arrays = dict(npz)
    arrays["version"] = np.array(99)
    newer = tmp_path / "newer.npz"
    np.savez(newer, **arrays)
    with pytest.raises(FormatError, match="newer"):
        load_recording(newer)
    with pytest.raises(FormatError, match="no such file"):
        load_any(tmp_path / "missing.npz")


def test_refuses_pickled_objects(tmp_path):
    path = tmp_path / "pickled.npz"
    np.savez(
        path, format=np.array("ictus.recording"), version=np.array(1), hand=np.array([{"a": 1}], dtype=object)
    )
    with pytest.raises(FormatError, match="pickled"):
        load_any(path)


def test_failed_save_leaves_no_file(tmp_path):
    rec_path = tmp_path / "x.npz"
    bad = Recording(
        hand=np.zeros((600, 1, 3)),
        chest=np.ones((600, 3, 3)),
        sample_rate=100,
        beat_times=np.arange(13) * 0.5,
        metadata={"bad": object()},
    )
    with pytest.raises(Exception, match="JSON"):
        save_recording(bad, rec_path)
    assert list(tmp_path.iterdir()) == []
