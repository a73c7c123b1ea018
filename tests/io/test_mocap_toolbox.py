"""MoCap Toolbox .mat reader and writer: the real dance/walk file, scipy- and MATLAB-style files, bad files."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.io import loadmat, savemat

from ictus.errors import FormatError, ParameterError
from ictus.io.mocap_toolbox import list_takes, read_mocap_toolbox, write_mocap_toolbox
from ictus.io.readers import detect_format, read_take


@pytest.fixture(scope="module")
def real(shared_data):
    return shared_data / "mocap_toolbox" / "mcdemo_dance2_walk2.mat"


@pytest.fixture(scope="module")
def raw(real):
    return loadmat(str(real), squeeze_me=True, struct_as_record=False)


def test_real_file_lists_and_reads_both_takes(real, raw):
    assert detect_format(real) == "mocap_toolbox"
    assert [(t.name, t.n_frames, t.n_markers, t.sample_rate) for t in list_takes(real)] == [
        ("dance2", 1500, 28, 60.0),
        ("walk2", 401, 28, 60.0),
    ]
    for name in ("dance2", "walk2"):
        take = read_take(real, take=name)
        struct = raw[name]
        assert take.marker_names == tuple(struct.markerName)
        assert take.n_frames == struct.nFrames and take.sample_rate == struct.freq
        # data is frames x (x1 y1 z1 x2 …) in mm
        np.testing.assert_allclose(take.positions[:, 3, :] * 1000, struct.data[:, 9:12])
        assert take.unit == "mm" and take.metadata["take"] == name and take.metadata["lab_up"] == "z"


def test_several_takes_need_a_name(real):
    with pytest.raises(ParameterError, match=r"holds 2 recordings; pick one with --take NAME: dance2 \(1500"):
        read_take(real)
    with pytest.raises(ParameterError, match=r"no recording named 'dance3'; it holds: dance2 .*walk2"):
        read_take(real, take="dance3")


def _matlab_style(raw, name):
    """A struct as MATLAB writes it: cellstr markerName, doubles, the 'other' sub-struct."""
    s = raw[name]
    return {
        "type": s.type,
        "filename": s.filename,
        "nFrames": float(s.nFrames),
        "nMarkers": float(s.nMarkers),
        "freq": float(s.freq),
        "markerName": np.array(list(s.markerName), dtype=object).reshape(-1, 1),
        "data": s.data,
        "other": {"descr": s.other.descr},
    }


@pytest.mark.parametrize("compress", [False, True])
@pytest.mark.parametrize("names_as", ["cell", "char"])
def test_scipy_written_copies_read_the_same(tmp_path, raw, real, compress, names_as):
    struct = _matlab_style(raw, "walk2")
    if names_as == "char":  # a char matrix (names padded with blanks), as older MATLAB code writes
        struct["markerName"] = np.array(list(raw["walk2"].markerName))
    data = struct["data"].copy()
    data[10:20, 3:6] = np.nan  # a gap in marker 2
    struct["data"] = data
    path = tmp_path / "copy.mat"
    savemat(str(path), {"walk2": struct, "notes": "other variables are ignored"}, do_compression=compress)
    take = read_take(path)  # one recording: no --take needed
    ref = read_take(real, take="walk2")
    assert take.marker_names == ref.marker_names
    np.testing.assert_array_equal(take.missing()[:, 1], np.isnan(data[:, 3]))
    np.testing.assert_allclose(take.positions[:, 2:], ref.positions[:, 2:])


def test_write_read_round_trip(tmp_path, real):
    walk = read_take(real, take="walk2")
    dance = read_take(real, take="dance2")
    path = write_mocap_toolbox({"walk": walk, "dance": dance}, tmp_path / "both.mat", compress=True)
    assert [t.name for t in list_takes(path)] == ["walk", "dance"]
    back = read_mocap_toolbox(path, take="dance")
    np.testing.assert_allclose(back.positions, dance.positions, atol=1e-12)
    assert back.sample_rate == 60.0 and back.marker_names == dance.marker_names


def test_v73_hdf5_is_refused_with_the_fix(tmp_path):
    header = (
        b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jan  1 00:00:00 2024 HDF5 schema 1.00 ."
    )
    path = tmp_path / "v73.mat"
    path.write_bytes(
        header.ljust(116, b" ") + b"\x00" * 8 + b"\x00\x02IM" + b"\x89HDF\r\n\x1a\n" + b"\x00" * 400
    )
    with pytest.raises(FormatError, match=r"v7.3 \(HDF5\) .* save\(FILE, VARIABLES, '-v7'\)"):
        read_take(path)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda s: s.update(data=s["data"][:, :-1]), r"'data' is 401x83 but 28 markers need frames x 84"),
        (lambda s: s.update(freq=0.0), "freq is 0"),
        (lambda s: s.update(nFrames=400.0), "nFrames is 400 but 'data' holds 401"),
        (lambda s: s.update(data=np.where(np.arange(84) == 5, np.inf, s["data"])), "infinite in frame 1"),
        (lambda s: s.update(markerName=np.array([1.0, 2.0], dtype=object)), "not a marker name"),
    ],
)
def test_inconsistent_structs_are_refused(tmp_path, raw, change, message):
    struct = _matlab_style(raw, "walk2")
    change(struct)
    path = tmp_path / "bad.mat"
    savemat(str(path), {"walk2": struct})
    with pytest.raises(FormatError, match=message):
        read_take(path)


def test_no_recording_and_junk(tmp_path):
    path = tmp_path / "none.mat"
    savemat(str(path), {"x": np.arange(3.0)})
    with pytest.raises(FormatError, match="no MoCap Toolbox recording"):
        read_take(path)
    junk = tmp_path / "junk.mat"
    junk.write_bytes(b"MATLAB 5.0 MAT-file" + b"\x00" * 40)
    with pytest.raises(FormatError, match="junk.mat: (not a MATLAB|corrupt)"):
        read_take(junk)
