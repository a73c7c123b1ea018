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


def _rewrite(path, **arrays):
    import zipfile

    with np.load(path) as npz:
        content = {k: npz[k] for k in npz.files}
    content.update(arrays)
    np.savez_compressed(path, **content)
    assert zipfile.is_zipfile(path)
    return path


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("sample_rate", np.array([100.0, 200.0]), "'sample_rate' must be a single value"),
        ("meter", np.array("four"), "'meter' must be a number"),
        ("meter", np.array(np.nan), "'meter' must be finite"),
        ("meter", np.array(2.5), "'meter' must be an integer"),
        ("meter", np.array(2**40), "meter must be at most 16"),
        ("hand", np.ones((600, 3, 3)) * (1 + 1j), "must be real numbers"),
        ("version", np.array("1"), "missing or invalid version"),
    ],
)
def test_scalar_fields_of_the_wrong_shape_or_type(tmp_path, recording, field, value, match):
    path = _rewrite(save_recording(recording, tmp_path / "rec.npz"), **{field: value})
    with pytest.raises(FormatError, match=match):
        load_recording(path)


def test_gestures_bar_duration_as_a_vector(tmp_path):
    rng = np.random.default_rng(0)
    g = Gestures(
        data=rng.normal(size=(5, 20, 4)),
        t=np.arange(20) / 10,
        channels=CHANNELS_2D,
        bars=np.arange(5),
        bar_duration=2.0,
    )
    path = _rewrite(save_gestures(g, tmp_path / "g.npz"), bar_duration=np.array([2.0, 2.0]))
    with pytest.raises(FormatError, match="'bar_duration' must be a single value"):
        load_gestures(path)


def test_corrupt_deflate_stream_and_absurd_header(tmp_path, recording):
    path = save_recording(recording, tmp_path / "rec.npz")
    data = bytearray(path.read_bytes())
    middle = len(data) // 2
    data[middle : middle + 64] = bytes(64)  # zeroes inside the compressed hand array
    path.write_bytes(bytes(data))
    with pytest.raises(FormatError, match="not a readable .npz file"):
        load_recording(path)
    big = tmp_path / "big.npz"
    import io
    import zipfile

    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": (9 * 10**11,)}
    )
    with zipfile.ZipFile(big, "w") as zf:
        zf.writestr("hand.npy", header.getvalue())
        zf.writestr("format.npy", b"")
    with pytest.raises(FormatError, match="declares 6.71e\\+03 GiB"):
        load_recording(big)
