"""Format detection, read_take / read_recording dispatch, and the simulator round trip through every writer."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.errors import DataError, FormatError, ParameterError
from ictus.io.npz import save_gestures, save_recording
from ictus.io.readers import detect_format, read_recording, read_take, take_from_recording, write_take
from ictus.simulate import simulate

WRITERS = [("take.csv", "motive"), ("take.tsv", "qualisys"), ("take.c3d", "c3d"), ("plain.csv", "plain_csv")]


@pytest.fixture(scope="module")
def sim():
    # marker drop-outs (NaN gaps) must survive every writer and reader
    return simulate(model=1, subject=1, n_bars=8, random_state=0, dropout_rate=0.03)


@pytest.fixture(scope="module")
def written(sim, tmp_path_factory):
    folder = tmp_path_factory.mktemp("takes")
    take = take_from_recording(sim.recording)
    paths = {fmt: write_take(take, folder / name, format=fmt) for name, fmt in WRITERS}
    paths["npz"] = save_recording(sim.recording, folder / "rec.npz")
    beats = folder / "beats.txt"
    beats.write_text("\n".join(f"{t:.9f}" for t in sim.recording.beat_times))
    return paths, beats


def test_detect_format_by_content(written, tmp_path):
    paths, _beats = written
    assert {fmt: detect_format(p) for fmt, p in paths.items()} == {
        "motive": "motive",
        "qualisys": "qualisys",
        "c3d": "c3d",
        "plain_csv": "plain_csv",
        "npz": "npz",
    }
    # content beats extension: a Qualisys export saved as .txt, a C3D without extension
    odd = tmp_path / "export.txt"
    odd.write_bytes(paths["qualisys"].read_bytes())
    assert detect_format(odd) == "qualisys"
    bare = tmp_path / "capture"
    bare.write_bytes(paths["c3d"].read_bytes())
    assert detect_format(bare) == "c3d"


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("x.fbx", b"Kaydara FBX Binary\n", r"x.fbx: unrecognised recording format '.fbx'"),
        ("empty.csv", b"", r"empty.csv: the file is empty"),
        ("blank.tsv", b"  \n\n", r"blank.tsv: the file is empty"),
    ],
)
def test_detect_format_refuses(tmp_path, name, content, message):
    path = tmp_path / name
    path.write_bytes(content)
    with pytest.raises(FormatError, match=message):
        detect_format(path)
    with pytest.raises(FormatError, match="no such file"):
        detect_format(tmp_path / "missing.c3d")


@pytest.mark.parametrize("fmt", ["motive", "qualisys", "c3d", "plain_csv", "npz"])
def test_every_writer_round_trips_the_markers(sim, written, fmt):
    paths, beats = written
    rec = read_recording(paths[fmt], beats=beats) if fmt != "npz" else read_recording(paths[fmt])
    assert rec.n_frames == sim.recording.n_frames and rec.sample_rate == sim.recording.sample_rate
    np.testing.assert_array_equal(np.isnan(rec.hand), np.isnan(sim.recording.hand))
    assert np.isnan(rec.hand).any()
    np.testing.assert_allclose(
        rec.hand, sim.recording.hand, atol=2e-6, equal_nan=True
    )  # 0.001 mm text / float32
    np.testing.assert_allclose(rec.chest, sim.recording.chest, atol=2e-6, equal_nan=True)
    np.testing.assert_allclose(rec.beat_times, sim.recording.beat_times, atol=1e-9)
    if fmt != "npz":
        assert rec.metadata["hand_markers"] == ["Hand:Marker1", "Hand:Marker2", "Hand:Marker3"]
        assert rec.metadata["format"] == fmt


@pytest.mark.parametrize("fmt", ["motive", "qualisys", "c3d", "plain_csv"])
def test_every_writer_gives_the_same_gestures(sim, written, fmt):
    import warnings

    from ictus.errors import QualityWarning
    from ictus.preprocess import preprocess

    paths, beats = written
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", QualityWarning)
        reference = preprocess(sim.recording)
        gestures = preprocess(read_recording(paths[fmt], beats=beats))
    assert [str(w.message) for w in caught[: len(caught) // 2]] == [
        str(w.message) for w in caught[len(caught) // 2 :]
    ]
    assert gestures.shape == reference.shape and gestures.n_cycles >= 4
    np.testing.assert_array_equal(gestures.bars, reference.bars)
    # 0.001 mm text precision, amplified by the derivative filter: 3e-5 m/s at most
    np.testing.assert_allclose(gestures.data, reference.data, atol=1e-4)


def test_npz_beats_override(written, sim):
    paths, _ = written
    rec = read_recording(paths["npz"], bpm=60, first_beat=1.0)
    np.testing.assert_allclose(rec.beat_times[:3], [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(rec.hand, sim.recording.hand)
    assert rec.metadata["model"] == 1 and rec.metadata["beats"] == "60 BPM from 1 s"  # metadata kept
    with pytest.raises(
        ParameterError, match=r"rec.npz is in 4/4 but meter 3 was asked; pass --meter 4, or give"
    ):
        read_recording(paths["npz"], meter=3)
    with pytest.raises(ParameterError, match="--first-beat needs --bpm"):
        read_recording(paths["npz"], first_beat=0.5)
    assert read_recording(paths["npz"], bpm=90, meter=3).meter == 3
    with pytest.raises(ParameterError, match="always in metres"):
        read_take(paths["npz"], unit="mm")


@pytest.mark.filterwarnings("ignore::ictus.errors.QualityWarning")
def test_npz_of_gestures_is_not_a_recording(tmp_path, sim):
    from ictus.preprocess import preprocess

    path = save_gestures(preprocess(sim.recording), tmp_path / "g.npz")
    with pytest.raises(FormatError, match="holds ictus.gestures, expected ictus.recording"):
        read_recording(path)


def test_real_qualisys_into_a_recording(shared_data):
    path = shared_data / "mocap_qualisys_tsv" / "Measurement1.tsv"
    rec = read_recording(path, hand="New 0000", chest="New 0002,New 0003,New 0004", bpm=120)
    assert rec.n_frames == 2000 and rec.n_bars == 9 and rec.hand.shape == (2000, 1, 3)
    assert rec.metadata["chest_markers"] == ["New 0002", "New 0003", "New 0004"]
    with pytest.raises(ParameterError, match=r"cannot tell which markers are the hand .* pass --hand NAME"):
        read_recording(path, bpm=120)


def test_real_c3d_into_a_recording(shared_data):
    path = shared_data / "mocap_c3d" / "Optotrak.c3d"
    with pytest.raises(DataError, match=r"only 2 beat\(s\) .* fall inside the take's 0.93 s"):
        read_recording(path, hand="Marker_1", chest="Marker_2,Marker_3,Marker_4", bpm=120)
    with pytest.raises(DataError, match=r"hand marker\(s\) Marker_52 have no data in any frame"):
        read_recording(path, hand="Marker_52", chest="Marker_2,Marker_3,Marker_4", bpm=1000)
    rec = read_recording(path, hand="Marker_1", chest="Marker_2,Marker_3,Marker_4", bpm=1000)
    assert rec.n_frames == 29 and rec.n_bars == 3


def test_take_from_recording_names(sim):
    take = take_from_recording(sim.recording)
    assert take.rigid_bodies["Hand"] == ("Hand:Marker1", "Hand:Marker2", "Hand:Marker3")
    assert take.n_markers == 6 and take.unit == "m"


def test_write_take_refuses_unknown_extension(sim, tmp_path):
    with pytest.raises(ParameterError, match="cannot write a take as '.npz'"):
        write_take(take_from_recording(sim.recording), tmp_path / "x.npz")


def test_wrong_unit_is_caught(sim, tmp_path):
    from ictus.io.plain_csv import write_plain_csv

    path = write_plain_csv(take_from_recording(sim.recording), tmp_path / "metres.csv", unit="m")
    text = path.read_text().replace("# unit: m", "# unit: mm")  # metres declared as millimetres
    path.write_text(text)
    with pytest.raises(
        DataError,
        match=r"metres.csv: the hand .* moves only 0.\d+ mm over the take; .* length unit "
        r"\(mm\) is probably wrong \(pass --unit\)",
    ):
        read_recording(path, bpm=120)
    assert read_recording(path, bpm=120, unit="m").n_frames == sim.recording.n_frames


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"marker_names": ("a", "a")}, r"take.csv: duplicate marker names a"),
        ({"rigid_bodies": {"Hand": ("a", "z")}}, r"rigid body 'Hand' names unknown markers z"),
        ({"sample_rate": 0.0}, r"take.csv: sample rate must be a positive .* frame rate is missing or wrong"),
        ({"positions": np.zeros((0, 2, 3))}, r"take.csv: marker positions is empty"),
        ({"positions": np.full((2, 2, 3), np.inf)}, r"take.csv: marker positions contains infinite"),
        ({"unit": "parsec"}, r"take.csv: unknown length unit 'parsec'"),
    ],
)
def test_take_validation(kwargs, message):
    from ictus.io.take import Take

    fields = {
        "marker_names": ("a", "b"),
        "positions": np.zeros((2, 2, 3)),
        "sample_rate": 100.0,
        "source": "take.csv",
    } | kwargs
    with pytest.raises((DataError, FormatError), match=message):
        Take(**fields)


@pytest.mark.parametrize("meter", [np.array([1.0, 2.0]), "3", 3.0, 0, True])
@pytest.mark.parametrize("fmt", ["npz", "qualisys"])
def test_meter_is_checked_before_it_is_compared_with_the_file(written, fmt, meter):
    # an array meter reached `meter == recording.meter` and numpy's "ambiguous truth value" (bad-input sweep, seed 6)
    paths, beats = written
    with pytest.raises(ParameterError, match="meter must be"):
        read_recording(paths[fmt], beats=None if fmt == "npz" else beats, meter=meter)


@pytest.mark.parametrize("fmt", [fmt for _, fmt in WRITERS])
@pytest.mark.parametrize("unit", [np.array([1.0, 2.0]), 1000, ("mm",)])
def test_unit_override_that_is_not_a_name_is_refused_by_name(written, fmt, unit):
    # found by the bad-input sweep (seed 9): an array reached `unit or default` and raised numpy's
    # "ambiguous truth value" instead of a ParameterError
    paths, _ = written
    with pytest.raises(ParameterError, match=r"unit must be a length unit name \(mm, cm, m, inch\), not "):
        read_take(paths[fmt], unit=unit)
