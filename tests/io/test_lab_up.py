"""The lab's vertical: what each reader records (``lab_up``), what the writers keep, and how preprocess uses it."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from ictus.data import Recording
from ictus.errors import FormatError
from ictus.io.readers import read_recording, read_take, take_from_recording, write_take
from ictus.io.take import Take, parse_up
from ictus.simulate import simulate

# lab Z-up (simulator) → lab Y-up (Motive): (X, Y, Z) → (X, Z, -Y), a proper rotation
Z_TO_Y = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
HAND = "Hand:Marker1,Hand:Marker2,Hand:Marker3"
CHEST = "Chest:Marker1,Chest:Marker2,Chest:Marker3"


@pytest.fixture(scope="module")
def rec():
    return simulate(model=1, subject=1, n_bars=8, random_state=0).recording


def _y_up(rec: Recording, *, swap: bool = False, metadata: dict | None = None) -> Recording:
    """The same take in a Y-up lab, the chest markers optionally defined right → left."""
    chest = rec.chest[:, [1, 0, 2]] if swap else rec.chest
    return Recording(
        hand=rec.hand @ Z_TO_Y.T,
        chest=chest @ Z_TO_Y.T,
        sample_rate=rec.sample_rate,
        beat_times=rec.beat_times,
        metadata={} if metadata is None else metadata,
    )


@pytest.mark.parametrize(
    ("text", "axis"), [("+Z", "z"), ("Y", "y"), (" -y ", "-y"), ("x", "x"), ("+ X", "x"), ("-Z", "-z")]
)
def test_parse_up(text, axis):
    assert parse_up(text) == axis


@pytest.mark.parametrize("text", ["w", "", "+-z", "zz", "--y"])
def test_parse_up_refuses_non_axes(text):
    with pytest.raises(FormatError, match="is not one of"):
        parse_up(text, source="f.c3d")


def test_each_reader_records_the_lab_vertical(rec, tmp_path):
    take = take_from_recording(rec)  # carries the simulator's lab_up = "z"
    assert take.metadata["lab_up"] == "z"
    expected = {
        "take.csv": ("z", "Motive header 'Up Axis'"),
        "take.tsv": ("z", "Qualisys default"),
        "take.c3d": ("z", "C3D POINT:Y_SCREEN"),
        "plain.csv": ("z", "plain CSV '# up' line"),
    }
    for name, (axis, how) in expected.items():
        path = write_take(take, tmp_path / name, format="plain_csv" if name == "plain.csv" else None)
        got = read_take(path)
        assert got.metadata["lab_up"] == axis and got.metadata["lab_up_source"].startswith(how), name
        r = read_recording(path, hand=HAND, chest=CHEST, bpm=120, first_beat=1.0)
        assert r.metadata["lab_up"] == axis and r.metadata["lab_up_source"].startswith(how), name
    # a Motive export without the (ictus) Up Axis pair is Motive's default Y-up lab
    ytake = take_from_recording(_y_up(rec, metadata={"lab_up": "y"}))
    path = write_take(ytake, tmp_path / "y.csv")
    assert "Up Axis" not in path.read_text().splitlines()[0]
    got = read_take(path).metadata
    assert got["lab_up"] == "y" and got["lab_up_source"].startswith("Motive default (Y up")
    # C3D: Y_SCREEN is the up axis, X_SCREEN across it
    c3d = write_take(ytake, tmp_path / "y.c3d")
    meta = read_take(c3d).metadata
    assert meta["lab_up"] == "y" and meta["lab_x_screen"] == "x"
    # no lab_up known: the C3D has no SCREEN parameters and the plain CSV no '# up' line
    bare = Take(marker_names=take.marker_names, positions=take.positions, sample_rate=take.sample_rate)
    assert "lab_up" not in read_take(write_take(bare, tmp_path / "bare.c3d")).metadata
    plain = write_take(bare, tmp_path / "bare.csv", format="plain_csv")
    assert "# up" not in plain.read_text() and "lab_up" not in read_take(plain).metadata


def test_real_files(shared_data):
    q = read_take(shared_data / "mocap_qualisys_tsv" / "Measurement1.tsv")
    assert q.metadata["lab_up"] == "z"
    c = read_take(shared_data / "mocap_c3d" / "Optotrak.c3d")  # no POINT:X_SCREEN / Y_SCREEN
    assert "lab_up" not in c.metadata


def test_bad_up_declarations(rec, tmp_path, caplog):
    take = take_from_recording(rec)
    motive = write_take(take, tmp_path / "take.csv")
    lines = motive.read_text().splitlines()
    lines[0] = lines[0].replace("Up Axis,Z", "Up Axis,sideways")
    motive.write_text("\n".join(lines) + "\n")
    with pytest.raises(FormatError, match=r"take.csv, line 1: the lab's up axis 'sideways' is not one of"):
        read_take(motive)
    plain = write_take(take, tmp_path / "p.csv", format="plain_csv")
    plain.write_text(plain.read_text().replace("# up: z", "# up: q"))
    with pytest.raises(FormatError, match=r"p.csv: the lab's up axis 'q' is not one of"):
        read_take(plain)
    # a C3D with an unreadable Y_SCREEN is still read; the parameter is ignored with a logged warning
    import ezc3d

    path = write_take(take, tmp_path / "t.c3d")
    c = ezc3d.c3d(str(path))
    c["parameters"]["POINT"]["Y_SCREEN"]["value"] = ["up"]
    c.write(str(path))
    with caplog.at_level(logging.WARNING, logger="ictus.io.c3d"):
        meta = read_take(path).metadata
    assert "lab_up" not in meta and "POINT:Y_SCREEN" in caplog.text


def test_motive_y_up_lab_gives_the_same_gestures(rec, tmp_path):
    """A real Motive export (Y up, no Up Axis pair), chest defined right → left: the reader's Y-up default
    orients the coronal plane, so the gestures equal the Z-up original's."""
    from ictus.preprocess import preprocess

    reference = preprocess(rec)
    path = write_take(take_from_recording(_y_up(rec, swap=True)), tmp_path / "motive.csv")
    r = read_recording(path, hand=HAND, chest=CHEST, bpm=120, first_beat=1.0)
    assert r.metadata["lab_up"] == "y"
    g = preprocess(r)
    assert g.metadata["preprocess"]["lab_up"]["used"] == "y"
    assert g.metadata["preprocess"]["lab_up"]["flipped"] is True
    np.testing.assert_allclose(g.data, reference.data, atol=2e-4)
    mirrored = preprocess(r, up=None)  # trusting the marker order: a half turn
    np.testing.assert_allclose(mirrored.data, -reference.data, atol=2e-4)


def test_simulated_motive_lab_round_trip(tmp_path):
    from ictus.preprocess import preprocess

    sim = simulate(model=2, n_bars=6, random_state=1, lab_up="y")
    path = write_take(take_from_recording(sim.recording), tmp_path / "motive.csv")
    assert "Up Axis" not in path.read_text().splitlines()[0]  # Motive's own default: nothing to add
    r = read_recording(path, hand=HAND, chest=CHEST, bpm=120, first_beat=1.0)
    assert r.metadata["lab_up"] == "y" and r.metadata["lab_up_source"].startswith("Motive default")
    np.testing.assert_allclose(preprocess(r).data, preprocess(sim.recording).data, atol=2e-4)
