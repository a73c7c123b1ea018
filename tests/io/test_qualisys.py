"""Qualisys QTM TSV reader and writer: the real export, older layouts, gaps, round trip, bad files."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.errors import FormatError
from ictus.io.qualisys import read_qualisys, write_qualisys
from ictus.io.take import Take


@pytest.fixture(scope="module")
def real(shared_data):
    return shared_data / "mocap_qualisys_tsv" / "Measurement1.tsv"


def test_real_export(real):
    take = read_qualisys(real)
    assert take.n_frames == 2000 and take.n_markers == 15
    assert take.sample_rate == 100.0 and take.unit == "mm" and take.first_frame == 1
    assert take.marker_names[:2] == ("New 0000", "New 0002")
    np.testing.assert_allclose(take.positions[0, 0], [0.819834, 0.277770, 0.022421])
    assert take.metadata["no_of_cameras"] == "10"
    assert take.metadata["trajectory_types"] == ["Measured"] * 15
    assert not take.missing().any()
    # a person stands up: every marker lies within a few metres of the origin
    assert np.nanmax(np.abs(take.positions)) < 3.0


def _lines(n=4, *, header=True, keys=None, values=None):
    keys = keys or [
        "NO_OF_FRAMES\t{n}",
        "NO_OF_CAMERAS\t8",
        "NO_OF_MARKERS\t2",
        "FREQUENCY\t200",
        "NO_OF_ANALOG\t0",
        "ANALOG_FREQUENCY\t0",
        "DESCRIPTION\t--",
        "TIME_STAMP\t2020-01-01, 10:00:00",
        "DATA_INCLUDED\t3D",
        "MARKER_NAMES\tRHand\tChest 1",
    ]
    out = [k.format(n=n) for k in keys]
    if header:
        out.append("Frame\tTime\tRHand X\tRHand Y\tRHand Z\tChest 1 X\tChest 1 Y\tChest 1 Z\t")
    for i in range(n):
        row = values[i] if values else f"{1000 + i}.0\t20.0\t30.0\t1.0\t2.0\t3.0"
        out.append((f"{i + 1}\t{i / 200:.5f}\t" if header else "") + row + "\t")
    return out


def _write(tmp_path, lines, name="take.tsv"):
    path = tmp_path / name
    path.write_text("\r\n".join(lines) + "\r\n", encoding="utf-8")
    return path


def test_synthetic_with_gaps(tmp_path):
    values = [
        "1000\t20\t30\t1\t2\t3",
        "0.000\t0.000\t0.000\t1\t2\t3",  # QTM writes a missing marker as zeros
        "1002\t20\t30\t\t\t",  # or as empty cells
        "1003\t20\t30\t1\t2\t3",
    ]
    take = read_qualisys(_write(tmp_path, _lines(values=values)))
    assert take.sample_rate == 200 and take.marker_names == ("RHand", "Chest 1")
    assert np.isnan(take.positions[1, 0]).all() and np.isnan(take.positions[2, 1]).all()
    np.testing.assert_allclose(take.positions[3, 0], [1.003, 0.02, 0.03])
    assert [(g.start, g.n_frames) for g in take.gaps()["RHand"]] == [(1, 1)]


def test_older_export_without_column_row_and_some_keys(tmp_path):
    keys = ["NO_OF_FRAMES\t{n}", "NO_OF_MARKERS\t2", "FREQUENCY\t60", "MARKER_NAMES\tRHand\tChest 1"]
    take = read_qualisys(_write(tmp_path, _lines(3, header=False, keys=keys)))
    assert take.n_frames == 3 and take.sample_rate == 60 and take.first_frame == 1
    np.testing.assert_allclose(take.positions[2, 0], [1.002, 0.02, 0.03])


def test_unit_override(tmp_path):
    take = read_qualisys(_write(tmp_path, _lines()), unit="cm")
    np.testing.assert_allclose(take.positions[0, 0], [10.0, 0.2, 0.3])


def test_write_read_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    pos = rng.uniform(-2, 2, size=(30, 3, 3))
    pos[5:9, 2] = np.nan
    take = Take(marker_names=("a", "b c", "d"), positions=pos, sample_rate=120.0, first_frame=1)
    path = write_qualisys(take, tmp_path / "out.tsv")
    text = path.read_bytes().decode()
    assert text.startswith("NO_OF_FRAMES\t30\r\n") and "\r\nMARKER_NAMES\ta\tb c\td\r\n" in text
    back = read_qualisys(path)
    assert back.marker_names == take.marker_names and back.sample_rate == 120.0
    np.testing.assert_allclose(back.positions, pos, atol=1e-6, equal_nan=True)


GOOD = _lines()
BAD = {
    "no frequency": ([k for k in GOOD if not k.startswith("FREQUENCY")], r"no FREQUENCY line"),
    "bad frequency": (
        [k.replace("FREQUENCY\t200", "FREQUENCY\tfast") for k in GOOD],
        r"line 4: FREQUENCY is 'fast'",
    ),
    "no names": ([k for k in GOOD if not k.startswith("MARKER_NAMES")], r"no MARKER_NAMES line"),
    "marker count": (
        [k.replace("NO_OF_MARKERS\t2", "NO_OF_MARKERS\t3") for k in GOOD],
        r"line 10: 2 MARKER_NAMES but",
    ),
    "column names": (
        [k.replace("Chest 1 Y", "Chest 2 Y") for k in GOOD],
        r"line 11: column names do not match",
    ),
    "truncated row": ([*GOOD[:-1], GOOD[-1][:12]], r"line 15: .* values where 8 are expected"),
    "missing frames": (GOOD[:-1], r"NO_OF_FRAMES says 4 but only 3 frames follow"),
    "header only": (GOOD[:11], r"no frames follow"),
    "not numbers": ([*GOOD[:12], GOOD[12].replace("20.0", "x"), *GOOD[13:]], r"line 13: RHand Y holds 'x'"),
    "time backwards": (
        [*GOOD[:12], GOOD[13], GOOD[12], *GOOD[14:]],
        r"line 14: the frame number 2 goes backwards",
    ),
    "commas": ([k.replace("\t", ",") for k in GOOD], r"line 1: not tab-separated"),
    "no header": (GOOD[11:], r"line 1: not a Qualisys TSV export"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_files(tmp_path, case):
    lines, message = BAD[case]
    path = _write(tmp_path, lines)
    with pytest.raises(FormatError, match=message) as info:
        read_qualisys(path)
    assert str(info.value).startswith(str(path))


def test_smpte_column_and_events(tmp_path):
    lines = _lines(3)
    lines.insert(10, "EVENT\tstart\t1\t0.000")
    lines[11] = lines[11].replace("Frame\tTime\t", "Frame\tTime\tSMPTE\t")
    for k in range(12, 15):
        frame, time, rest = lines[k].split("\t", 2)
        lines[k] = f"{frame}\t{time}\t10:00:00:0{k}\t{rest}"
    take = read_qualisys(_write(tmp_path, lines))
    assert take.n_frames == 3 and take.metadata["events"] == [["start", "1", "0.000"]]
    np.testing.assert_allclose(take.positions[1, 0], [1.001, 0.02, 0.03])
