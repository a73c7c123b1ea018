"""OptiTrack Motive CSV reader and writer: header rows, rigid bodies, units, gaps, round trip, bad files."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.errors import FormatError
from ictus.io.motive import _quaternions, read_motive, write_motive
from ictus.io.take import Take

SETTINGS = (
    "Format Version,1.23,Take Name,Take 001,Take Notes,,Capture Frame Rate,120.000000,"
    "Export Frame Rate,100.000000,Capture Start Time,2026-01-01 10.00.00.000 AM,"
    "Total Frames in Take,4,Total Exported Frames,4,Rotation Type,Quaternion,"
    "Length Units,Millimeters,Coordinate Space,Global"
)
# one rigid body (rotation, position, error), its solved markers, and measured markers: Hand:Marker1 twice
HEADER = [
    SETTINGS,
    "",
    ",Type,,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,"
    "Rigid Body Marker,Rigid Body Marker,Rigid Body Marker,Rigid Body Marker,Rigid Body Marker,Rigid Body Marker,"
    "Marker,Marker,Marker,Marker,Marker,Marker",
    ",Name,,Hand,Hand,Hand,Hand,Hand,Hand,Hand,Hand,Hand:Marker1,Hand:Marker1,Hand:Marker1,Hand:Marker2,"
    "Hand:Marker2,Hand:Marker2,Hand:Marker1,Hand:Marker1,Hand:Marker1,Unlabeled 1000,Unlabeled 1000,Unlabeled 1000",
    ",ID,,1,1,1,1,1,1,1,1,1:1,1:1,1:1,1:2,1:2,1:2,9F:1,9F:1,9F:1,9F:2,9F:2,9F:2",
    ",Parent,,,,,,,,,,,,,,,,,,,,,",
    ",,,Rotation,Rotation,Rotation,Rotation,Position,Position,Position,Mean Marker Error,"
    "Position,Position,Position,Position,Position,Position,Position,Position,Position,Position,Position,Position",
    "Frame,Time (Seconds),TimeCode,X,Y,Z,W,X,Y,Z,,X,Y,Z,X,Y,Z,X,Y,Z,X,Y,Z",
]


def _row(frame: int, *, hand2: str = "20,21,22", unl: str = "30,31,32") -> str:
    t = frame / 100
    return (
        f"{frame},{t:.6f},10:00:00:{frame:02d},0,0,0,1,1,2,3,0.1,1.5,2.5,3.5,{hand2},{10 + frame},11,12,{unl}"
    )


def _write(tmp_path, lines, name="take.csv"):
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


@pytest.fixture
def motive_file(tmp_path):
    rows = [_row(0), _row(1, hand2=",,"), _row(2), _row(3, unl=",,")]
    return _write(tmp_path, [*HEADER, *rows])


def test_reads_names_groups_units_and_gaps(motive_file):
    take = read_motive(motive_file)
    # measured Hand:Marker1 wins over its solved copy; Hand:Marker2 is only solved; the pivot is dropped
    assert take.marker_names == ("Hand:Marker1", "Hand:Marker2", "Unlabeled 1000")
    assert take.rigid_bodies == {"Hand": ("Hand:Marker1", "Hand:Marker2")}
    assert take.sample_rate == 100.0  # Export Frame Rate, not Capture Frame Rate
    assert take.unit == "mm"
    assert take.first_frame == 0
    assert take.n_frames == 4
    np.testing.assert_allclose(take.positions[2, 0], [0.012, 0.011, 0.012])
    np.testing.assert_allclose(take.positions[0, 1], [0.020, 0.021, 0.022])
    assert np.isnan(take.positions[1, 1]).all() and np.isnan(take.positions[3, 2]).all()
    gaps = take.gaps()
    assert [(g.start, g.n_frames) for g in gaps["Hand:Marker2"]] == [(1, 1)]
    assert gaps["Hand:Marker1"] == []
    assert take.metadata["take_name"] == "Take 001"


def test_unit_override(motive_file):
    take = read_motive(motive_file, unit="m")
    np.testing.assert_allclose(take.positions[2, 0], [12.0, 11.0, 12.0])


def test_rigid_body_without_markers_becomes_its_pivot(tmp_path):
    lines = [
        "Format Version,1.21,Take Name,t,Export Frame Rate,120,Length Units,Meters",
        "",
        ",Type,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body",
        ",Name,Baton,Baton,Baton,Baton,Baton,Baton,Baton",
        ",ID,1,1,1,1,1,1,1",
        ",,Rotation,Rotation,Rotation,Rotation,Position,Position,Position",
        "Frame,Time (Seconds),X,Y,Z,W,X,Y,Z",
        "5,0.000000,0,0,0,1,0.1,0.2,0.3",
        "6,0.008333,0,0,0,1,0.1,0.2,0.4",
    ]
    take = read_motive(_write(tmp_path, lines))
    assert take.marker_names == ("Baton",)
    assert take.rigid_bodies == {"Baton": ("Baton",)}
    assert take.first_frame == 5 and take.unit == "m"
    np.testing.assert_allclose(take.positions[1, 0], [0.1, 0.2, 0.4])


def _take(n=50, rate=100.0):
    rng = np.random.default_rng(1)
    t = np.arange(n) / rate
    hand = np.array([[0, 0, 0], [0.05, 0, 0], [0, 0.04, 0.01]])
    chest = np.array([[0, 0, 0], [0.2, 0, 0], [0.1, 0.15, 0], [0.05, 0.05, 0.1]])
    angle = 0.5 * np.sin(2 * np.pi * t)
    rot = np.zeros((n, 3, 3))
    rot[:, 0, 0] = rot[:, 1, 1] = np.cos(angle)
    rot[:, 0, 1], rot[:, 1, 0] = -np.sin(angle), np.sin(angle)
    rot[:, 2, 2] = 1
    h = np.einsum("fij,mj->fmi", rot, hand) + np.array([0.3, 1.2, 0.5]) + 0.1 * t[:, None, None]
    c = chest[None] + np.array([0.0, 1.0, 0.0]) + 0.001 * rng.standard_normal((n, 4, 3))
    pos = np.concatenate([h, c], axis=1)
    pos[10:13, 1] = np.nan
    names = ("Hand:Marker1", "Hand:Marker2", "Hand:Marker3", "C1", "C2", "C3", "C4")
    return Take(
        marker_names=names, positions=pos, sample_rate=rate, rigid_bodies={"Hand": names[:3]}, first_frame=3
    ), rot


@pytest.mark.parametrize("unit", ["m", "mm", "cm"])
def test_write_read_round_trip(tmp_path, unit):
    take, _ = _take()
    path = write_motive(take, tmp_path / "out.csv", unit=unit)
    back = read_motive(path)
    assert back.marker_names == take.marker_names
    assert back.rigid_bodies == take.rigid_bodies
    assert back.unit == unit and back.first_frame == 3 and back.sample_rate == take.sample_rate
    np.testing.assert_array_equal(np.isnan(back.positions), np.isnan(take.positions))
    np.testing.assert_allclose(back.positions, take.positions, atol=1e-5, equal_nan=True)
    assert not list(tmp_path.glob(".out.csv.*"))  # atomic: no temporary left


def test_quaternion_recovers_known_rotation():
    take, rot = _take()
    hand = take.positions[:, :3]
    q = _quaternions(hand)
    ok = ~np.isnan(q).any(axis=1)
    np.testing.assert_allclose(np.linalg.norm(q[ok], axis=1), 1.0, atol=1e-9)
    # rotation about z by angle a: q = (0, 0, sin(a/2), cos(a/2)) relative to frame 0 (angle 0)
    angle = np.arctan2(rot[:, 1, 0], rot[:, 0, 0])
    expected = np.stack([0 * angle, 0 * angle, np.sin(angle / 2), np.cos(angle / 2)], axis=1)
    np.testing.assert_allclose(q[ok], expected[ok], atol=1e-9)
    assert np.isnan(q[10:13]).all()


def _replace(lines, index, new):
    out = list(lines)
    out[index] = new
    return out


ROWS = [_row(0), _row(1), _row(2), _row(3)]
BAD = {
    "not motive": (["Frame Version,1.23", *HEADER[1:], *ROWS], r"line 1: not an OptiTrack Motive CSV"),
    "too old": ([SETTINGS.replace("1.23", "1.1", 1), *HEADER[1:], *ROWS], r"line 1: .*too old"),
    "no rate": (
        [SETTINGS.replace("Export Frame Rate", "X").replace("Capture Frame Rate", "Y"), *HEADER[1:], *ROWS],
        r"no Export Frame Rate",
    ),
    "unit": (
        [SETTINGS.replace("Millimeters", "Furlongs"), *HEADER[1:], *ROWS],
        r"unknown length unit 'Furlongs'",
    ),
    "no name row": ([*HEADER[:3], *HEADER[4:], *ROWS], r"missing the ,Name,… header row"),
    "no frame row": ([*HEADER[:-1], *ROWS], r"line 8: expected a header row"),
    "header only": (HEADER, r"no frames follow"),
    "truncated row": ([*HEADER, *ROWS[:3], ROWS[3][:20]], r"line 12: .* values where the header has"),
    "text cell": (
        [*HEADER, *ROWS[:2], ROWS[2].replace(",1.5,", ",abc,"), ROWS[3]],
        r"line 11: Hand:Marker1 X holds 'abc'",
    ),
    "inf cell": ([*HEADER, ROWS[0].replace(",1.5,", ",inf,"), *ROWS[1:]], r"line 9: .* is infinite"),
    "time backwards": (
        [*HEADER, ROWS[0], ROWS[2], ROWS[1], ROWS[3]],
        r"line 11: the frame number 1 goes backwards",
    ),
    "duplicate frame": (
        [*HEADER, ROWS[0], ROWS[1], ROWS[1], ROWS[3]],
        r"line 11: the frame number 1 repeats",
    ),
    "wrong rate": (
        [SETTINGS.replace("Export Frame Rate,100", "Export Frame Rate,50"), *HEADER[1:], *ROWS],
        r"line 10: time 0.01 s does not match the frame rate 50 Hz",
    ),
    "missing frames": ([*HEADER, *ROWS[:3]], r"promises 4 exported frames but only 3 follow"),
    "semicolons": ([*HEADER, *(r.replace(",", ";") for r in ROWS)], r"line 9: 1 values where the header has"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_files_raise_format_error_naming_file_and_line(tmp_path, case):
    lines, message = BAD[case]
    path = _write(tmp_path, lines)
    with pytest.raises(FormatError, match=message) as info:
        read_motive(path)
    assert str(info.value).startswith(str(path))
    assert "\n" not in str(info.value)


def test_empty_file(tmp_path):
    path = tmp_path / "empty.csv"
    path.write_text("")
    with pytest.raises(FormatError, match="the file is empty"):
        read_motive(path)


def test_windows_line_ends_bom_and_quoted_names(tmp_path):
    lines = [*HEADER, *ROWS]
    lines[3] = lines[3].replace(
        "Unlabeled 1000,Unlabeled 1000,Unlabeled 1000", '"Wand, tip","Wand, tip","Wand, tip"'
    )
    path = tmp_path / "windows.csv"
    path.write_bytes(("\ufeff" + "\r\n".join(lines) + "\r\n").encode("utf-8"))
    take = read_motive(path)
    assert take.marker_names[-1] == "Wand, tip" and take.n_frames == 4
