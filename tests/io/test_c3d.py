"""C3D reader and writer (ezc3d): the real Optotrak file, units, first frame, missing points, bad files."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.errors import DataError, FormatError
from ictus.io.c3d import read_c3d, write_c3d
from ictus.io.take import Take


@pytest.fixture(scope="module")
def real(shared_data):
    return shared_data / "mocap_c3d" / "Optotrak.c3d"


def test_real_file(real):
    take = read_c3d(real)
    # the header announces 1149 frames (as the data README says) but the file holds exactly 29 whole frames
    # (0.97 s at 30 Hz): read with a note, as ezc3d does, rather than refused
    assert take.n_markers == 54 and take.n_frames == 29
    assert take.metadata["truncated"] == (
        "truncated at a frame boundary: the header announces 1149 frames, the file holds 29"
    )
    assert take.sample_rate == 30.0 and take.unit == "mm" and take.first_frame == 1
    assert take.marker_names[0] == "Marker_1" and take.marker_names[-1] == "Marker_54"
    missing = take.missing().sum(axis=0)
    assert missing[51] == missing[52] == 29 and missing[53] == 1 and missing[:51].sum() == 0
    assert 0.1 < np.nanmax(np.abs(take.positions)) < 3.0  # metres, not millimetres


@pytest.mark.parametrize("unit", ["mm", "m", "cm"])
def test_write_read_round_trip(tmp_path, unit):
    rng = np.random.default_rng(2)
    pos = rng.uniform(-1.5, 1.5, size=(40, 4, 3))
    pos[3:7, 1] = np.nan
    pos[:, 3] = np.nan  # a point never seen
    take = Take(marker_names=("a", "b", "c", "d"), positions=pos, sample_rate=250.0, first_frame=101)
    back = read_c3d(write_c3d(take, tmp_path / "out.c3d", unit=unit))
    assert back.marker_names == take.marker_names
    assert back.sample_rate == 250.0 and back.first_frame == 101 and back.unit == unit
    np.testing.assert_array_equal(back.missing(), take.missing())
    np.testing.assert_allclose(back.positions, pos, atol=1e-6, equal_nan=True)  # float32 in the file


def test_unit_override(real):
    take = read_c3d(real, unit="cm")
    assert take.unit == "cm" and 1.0 < np.nanmax(np.abs(take.positions)) < 30.0
    with pytest.raises(DataError, match=r"Marker_\d+' is 1.\d+e\+03 m from the origin .* length unit \(m\)"):
        read_c3d(real, unit="m")  # millimetres read as metres: over a kilometre away
    with pytest.raises(FormatError, match="unknown length unit 'furlong'"):
        read_c3d(real, unit="furlong")


@pytest.mark.parametrize(("size", "frame"), [(3000, 1), (3584 + 864 * 10 + 100, 11)])
def test_copy_cut_inside_a_frame(tmp_path, real, size, frame):
    path = tmp_path / "cut.c3d"
    path.write_bytes(real.read_bytes()[:size])
    with pytest.raises(
        FormatError,
        match=rf"cut.c3d: truncated C3D file: the header announces 1149 frames of "
        rf"864 bytes but the data stop inside frame {frame}$",
    ):
        read_c3d(path)


def test_corrupt_parameter_section(tmp_path, real):
    data = bytearray(real.read_bytes())
    data[512:3584] = b"\xff" * 3072
    path = tmp_path / "garbled.c3d"
    path.write_bytes(bytes(data))
    with pytest.raises(FormatError, match=r"garbled.c3d: "):
        read_c3d(path)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"", "not a C3D file"),
        (b"hello, this is text" * 40, "not a C3D file"),
        (b"\x02\x50" + b"\x00" * 100, "not a C3D"),
    ],
)
def test_not_c3d(tmp_path, content, message):
    path = tmp_path / "bad.c3d"
    path.write_bytes(content)
    with pytest.raises(FormatError, match=message):
        read_c3d(path)
