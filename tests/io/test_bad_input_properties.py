"""Property-based bad input: every damaged file either loads correctly or fails with one clean ictus error.

Truncation, wrong delimiters, deleted header lines, NaN/inf/absurd cells, duplicated or swapped rows, random
bytes, zero-length files, unknown units, odd tempo options, tampered gesture JSON — over every reader, the
recording pipeline and the command line (exit code 2, no traceback, no partial output).
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ictus.cli.main import main
from ictus.data import Gestures, Recording
from ictus.errors import DataError, FormatError, ParameterError
from ictus.io.readers import read_recording, read_take, write_take
from ictus.io.take import Take
from ictus.learn.gesture import SCHEMA_VERSION
from ictus.simulate import simulate

# capsys is function-scoped, but every example reads it out before it checks anything
FAST = settings(
    max_examples=30,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
TEXT_FORMATS = {"motive": "take.csv", "qualisys": "take.tsv", "plain_csv": "plain.csv"}
DELIMITER = {"motive": ",", "qualisys": "\t", "plain_csv": ","}
FIRST_DATA_LINE = {"motive": 7, "qualisys": 12, "plain_csv": 7}  # 0-based index of the first frame's line


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("bad")


@pytest.fixture(scope="module")
def sources(folder):
    rec = simulate(model=2, subject=1, n_bars=4, random_state=1).recording
    names = [f"Hand:Marker{i}" for i in (1, 2, 3)] + [f"Chest:Marker{i}" for i in (1, 2, 3)]
    take = Take(
        marker_names=tuple(names),
        positions=np.concatenate([rec.hand, rec.chest], axis=1)[:1000],
        sample_rate=rec.sample_rate,
        rigid_bodies={"Hand": tuple(names[:3]), "Chest": tuple(names[3:])},
    )
    paths = {fmt: write_take(take, folder / f"src_{name}", format=fmt) for fmt, name in TEXT_FORMATS.items()}
    paths["c3d"] = write_take(take, folder / "src.c3d", format="c3d")
    return take, paths


def _check(path, reader=read_take):
    """Load ``path``; on failure require one clean FormatError/DataError naming the file."""
    try:
        result = reader(path)
    except (FormatError, DataError) as exc:
        message = str(exc)
        assert str(path) in message, message
        assert "\n" not in message and message.strip()
        return exc
    positions = result.positions if isinstance(result, Take) else result.hand
    finite = positions[~np.isnan(positions)]
    assert np.isfinite(finite).all() and (np.abs(finite) <= 1000).all()
    return result


def _lines(path):
    return path.read_bytes().decode().splitlines(keepends=True)


def _put(folder, fmt, text):
    path = folder / TEXT_FORMATS[fmt]
    path.write_text(text, encoding="utf-8", newline="")
    return path


fmts = st.sampled_from(sorted(TEXT_FORMATS))


@FAST
@given(fmt=fmts, cut=st.floats(0.0, 1.0))
def test_truncated_text(sources, folder, fmt, cut):
    take, paths = sources
    text = paths[fmt].read_bytes().decode()
    out = _check(_put(folder, fmt, text[: int(len(text) * cut)]))
    if isinstance(out, Take):
        assert out.n_frames <= take.n_frames
        np.testing.assert_allclose(
            out.positions[: out.n_frames - 1], take.positions[: out.n_frames - 1], atol=1e-5
        )


BAD_CELLS = ["inf", "-inf", "1e400", "abc", "1e300", "--", "0x1F", "1,5", "+-3"]
ODD_CELLS = ["nan", "NaN", "", " "]


@FAST
@given(fmt=fmts, row=st.integers(0, 990), col=st.integers(2, 20), cell=st.sampled_from(BAD_CELLS + ODD_CELLS))
def test_corrupted_cell(sources, folder, fmt, row, col, cell):
    _take, paths = sources
    lines = _lines(paths[fmt])
    k = FIRST_DATA_LINE[fmt] + row
    sep = DELIMITER[fmt]
    cells = lines[k].rstrip("\r\n").split(sep)
    col = 1 + col % (len(cells) - 1) if fmt != "qualisys" else 2 + col % (len(cells) - 3)
    cells[col] = cell
    lines[k] = sep.join(cells) + "\n"
    out = _check(_put(folder, fmt, "".join(lines)))
    if isinstance(out, Take):
        # only gaps (or, in Motive, damage to an ignored rotation column) may load
        assert cell in ODD_CELLS or fmt == "motive"
    elif isinstance(out, FormatError) and cell in BAD_CELLS:
        assert f"line {k + 1}:" in str(out), str(out)


@FAST
@given(fmt=fmts, delimiter=st.sampled_from([";", "\t", "|", " ", ",,"]))
def test_wrong_delimiter(sources, folder, fmt, delimiter):
    take, paths = sources
    text = paths[fmt].read_bytes().decode().replace(DELIMITER[fmt], delimiter)
    out = _check(_put(folder, fmt, text))
    if isinstance(out, Take):  # the plain CSV accepts ; and tab, and must then read the same numbers
        assert (fmt == "plain_csv" and delimiter in (";", "\t")) or delimiter == DELIMITER[fmt]
        np.testing.assert_allclose(out.positions, take.positions, atol=1e-6)


@FAST
@given(fmt=fmts, index=st.integers(0, 14))
def test_deleted_header_or_data_line(sources, folder, fmt, index):
    take, paths = sources
    lines = _lines(paths[fmt])
    del lines[index]
    out = _check(_put(folder, fmt, "".join(lines)))
    if isinstance(out, Take):
        assert out.marker_names == take.marker_names


@FAST
@given(fmt=fmts, i=st.integers(0, 985), gap=st.integers(0, 30), op=st.sampled_from(["duplicate", "swap"]))
def test_duplicated_or_swapped_rows(sources, folder, fmt, i, gap, op):
    _, paths = sources
    lines = _lines(paths[fmt])
    a = FIRST_DATA_LINE[fmt] + i
    b = min(a + 1 + gap, len(lines) - 1)
    if op == "duplicate":
        lines.insert(b, lines[a])
    else:
        lines[a], lines[b] = lines[b], lines[a]
    out = _check(_put(folder, fmt, "".join(lines)))
    assert isinstance(out, FormatError)
    assert re.search(r"line \d+: the (time|frame number) .* (repeats|goes backwards)", str(out)), str(out)


@FAST
@given(data=st.binary(max_size=1500), ext=st.sampled_from([".csv", ".tsv", ".c3d", ".npz", ".txt"]))
def test_random_bytes(folder, data, ext):
    path = folder / f"random{ext}"
    path.write_bytes(data)
    _check(path)


@pytest.mark.parametrize("ext", [".csv", ".tsv", ".c3d", ".npz", ".txt"])
def test_zero_length_files(folder, ext):
    path = folder / f"zero{ext}"
    path.write_bytes(b"")
    with pytest.raises(FormatError, match=rf"zero{re.escape(ext)}: the file is empty"):
        read_take(path)


@FAST
@given(cut=st.integers(0, 50000))
def test_truncated_c3d(sources, folder, cut):
    take, paths = sources
    data = paths["c3d"].read_bytes()
    path = folder / "cut.c3d"
    path.write_bytes(data[: min(cut, len(data))])
    out = _check(path)
    if isinstance(out, Take):  # only a cut at a frame boundary loads, with the frames that are there
        assert out.metadata.get("truncated") or out.n_frames == take.n_frames


@FAST
@given(
    unit=st.one_of(
        st.sampled_from(["mm", "Millimeters", "cm", "m", "METERS", "inch", "km", ""]), st.text(max_size=5)
    )
)
def test_unit_override(sources, unit):
    _, paths = sources
    try:
        take = read_take(paths["plain_csv"], unit=unit or None)
    except (FormatError, DataError) as exc:
        assert str(paths["plain_csv"]) in str(exc)
    else:
        assert take.unit in ("mm", "cm", "m", "inch")


@FAST
@given(
    bpm=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(30, 300)),
    first_beat=st.one_of(st.none(), st.floats(-5, 20)),
    meter=st.integers(-1, 7),
)
def test_pipeline_options(sources, bpm, first_beat, meter):
    from ictus.preprocess import preprocess

    _, paths = sources
    try:
        rec = read_recording(paths["plain_csv"], bpm=bpm, first_beat=first_beat, meter=meter)
    except (ParameterError, DataError) as exc:
        assert "\n" not in str(exc)
        return
    assert isinstance(rec, Recording) and rec.n_bars >= 3
    try:
        gestures = preprocess(rec)
    except (ParameterError, DataError):
        return
    assert isinstance(gestures, Gestures) and np.isfinite(gestures.data).all()


CLI_DAMAGE = st.sampled_from(["truncate", "cell", "delimiter", "header", "empty"])


@settings(FAST, max_examples=12)
@given(fmt=fmts, damage=CLI_DAMAGE, where=st.floats(0.05, 0.95))
def test_cli_exit_code_2_without_traceback_or_output(sources, folder, capsys, fmt, damage, where):
    _, paths = sources
    text = paths[fmt].read_bytes().decode()
    lines = text.splitlines(keepends=True)
    if damage == "truncate":
        text = text[: int(len(text) * where)]
    elif damage == "cell":
        k = FIRST_DATA_LINE[fmt] + int(where * 1000)
        lines[k] = lines[k].replace(DELIMITER[fmt], DELIMITER[fmt] + "inf", 1)
        text = "".join(lines)
    elif damage == "delimiter":
        text = text.replace(DELIMITER[fmt], "|")
    elif damage == "header":
        del lines[min(int(where * 10), FIRST_DATA_LINE[fmt] - 1)]
        text = "".join(lines)
    else:
        text = ""
    path = _put(folder, fmt, text)
    out = folder / "cli_out.npz"
    for args in (["info", str(path)], ["preprocess", str(path), "--bpm", "120", "--out", str(out)]):
        capsys.readouterr()
        code = main(args)
        cap = capsys.readouterr()
        assert code in (0, 2), cap.err
        assert "Traceback" not in cap.err
        if code == 2:
            errors = [ln for ln in cap.err.splitlines() if ln.strip()]
            assert len(errors) == 1 and errors[0].startswith("error: ")
            assert not out.exists() and not list(folder.glob(".cli_out.npz*"))
        out.unlink(missing_ok=True)


@pytest.fixture(scope="module")
def gesture_json(folder):
    from scipy.interpolate import splrep

    from ictus.learn.gesture import GeneralisedGesture

    t = np.linspace(0, 2, 100, endpoint=False)
    x = np.r_[t, 2.0]
    cols = [np.sin(np.pi * x), np.cos(np.pi * x), np.pi * np.cos(np.pi * x), -np.pi * np.sin(np.pi * x)]
    tcks = [splrep(x, c, t=np.linspace(0, 2, 9)[1:-1], k=3, per=True) for c in cols]
    knots = tcks[0][0]
    coefs = np.stack([tck[1][: knots.size - 4] for tck in tcks], axis=1)
    return GeneralisedGesture(knots=knots, coefs=coefs, period=2.0).save(folder / "gesture.json")


@FAST
@given(
    damage=st.sampled_from(["flip", "truncate", "newer", "number", "schema"]),
    where=st.floats(0.0, 1.0),
)
def test_gesture_json_corrupt_tampered_or_newer(gesture_json, folder, capsys, damage, where):
    text = gesture_json.read_text()
    if damage == "flip":
        i = int(where * (len(text) - 1))
        text = text[:i] + ("#" if text[i] != "#" else "$") + text[i + 1 :]
    elif damage == "truncate":
        text = text[: int(where * (len(text) - 1))]
    else:
        doc = json.loads(text)
        if damage == "newer":
            doc["version"] = SCHEMA_VERSION + 1 + int(where * 5)
        elif damage == "number":
            doc["gesture"]["period"] = 2.0 + where + 1e-3  # tampered with: the checksum no longer matches
        else:
            doc["schema"] = "something.else"
        text = json.dumps(doc)
    path = folder / "bad_gesture.json"
    path.write_text(text)
    capsys.readouterr()
    code = main(["info", str(path)])
    cap = capsys.readouterr()
    if code == 0:  # a flip in insignificant whitespace, or cutting the final newline, leaves the same content
        assert damage in ("flip", "truncate") and "ictus generalised gesture" in cap.out
        return
    assert code == 2 and "Traceback" not in cap.err
    errors = [ln for ln in cap.err.splitlines() if ln.strip()]
    assert len(errors) == 1 and str(path) in errors[0]
    if damage == "newer":
        assert "newer than this ictus" in errors[0]


class _Blob:
    """File content held by a fixture, with a short repr (hypothesis prints its arguments on failure)."""

    def __init__(self, content):
        self.content = content

    def __repr__(self):
        return f"<{len(self.content)} bytes>"


@pytest.fixture(scope="module")
def real_bvh(shared_data):
    return _Blob((shared_data / "mocap_bvh" / "test_mocapbank.bvh").read_text())


@FAST
@given(cut=st.floats(0.0, 1.0))
def test_truncated_bvh(folder, real_bvh, cut):
    path = folder / "cut.bvh"
    path.write_text(real_bvh.content[: int(len(real_bvh.content) * cut)])
    out = _check(path)
    if isinstance(out, Take):  # only the whole file, or one cut in trailing whitespace, loads
        assert out.n_frames == 455


BVH_DAMAGE = ["abc", "nan", "inf", "1,5", "", "Wrotation", "Xrotation"]


@FAST
@given(line=st.integers(0, 573), cell=st.integers(0, 40), value=st.sampled_from(BVH_DAMAGE))
def test_corrupted_bvh_token(folder, real_bvh, line, cell, value):
    lines = real_bvh.content.splitlines()
    words = lines[line].split()
    if words:
        words[cell % len(words)] = value
    lines[line] = " ".join(words)
    path = folder / "bad.bvh"
    path.write_text("\n".join(lines) + "\n")
    _check(path)


@pytest.fixture(scope="module")
def mat_bytes(shared_data):
    return _Blob((shared_data / "mocap_toolbox" / "mcdemo_dance2_walk2.mat").read_bytes())


@FAST
@given(cut=st.integers(0, 600_000), flip=st.one_of(st.none(), st.integers(0, 600_000)))
def test_damaged_mat(folder, mat_bytes, cut, flip):
    data = bytearray(mat_bytes.content[: min(cut, len(mat_bytes.content))])
    if flip is not None and data:
        data[flip % len(data)] ^= 0xFF
    path = folder / "bad.mat"
    path.write_bytes(bytes(data))

    def reader(p):
        try:
            return read_take(p, take="walk2")
        except ParameterError as exc:  # a flipped byte in a name: the recording is not there any more
            raise FormatError(f"{p}: {exc}") from None

    _check(path, reader)


@settings(FAST, max_examples=8)
@given(
    kind=st.sampled_from(["bvh-order", "bvh-truncated", "bvh-text", "mat-truncated"]),
    where=st.floats(0.1, 0.9),
)
def test_cli_bvh_and_mat_damage(folder, capsys, real_bvh, mat_bytes, kind, where):
    if kind.startswith("bvh"):
        text = real_bvh.content
        if kind == "bvh-order":
            text = text.replace(
                "CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 3 Zrotation Zrotation Yrotation", 1
            )
        elif kind == "bvh-truncated":
            text = text[: int(len(text) * (0.3 + 0.7 * where))]
            if text.endswith("\n") or len(text.splitlines()) >= 574:
                text = text[:-5]
        else:
            lines = text.splitlines()
            k = 120 + int(where * 450)
            lines[k] = lines[k].replace(" ", " x", 1)
            text = "\n".join(lines)
        path = folder / "cli.bvh"
        path.write_text(text)
        extra = ["--hand", "RightWrist"]
    else:
        path = folder / "cli.mat"
        path.write_bytes(mat_bytes.content[: int(len(mat_bytes.content) * where)])
        extra = ["--take", "dance2", "--hand", "Finger_R"]
    out = folder / "cli_bvh.npz"
    for args in (["info", str(path)], ["preprocess", str(path), "--bpm", "120", *extra, "--out", str(out)]):
        capsys.readouterr()
        code = main(args)
        cap = capsys.readouterr()
        assert code == 2 and "Traceback" not in cap.err, cap.err
        errors = [ln for ln in cap.err.splitlines() if ln.strip()]
        assert len(errors) == 1 and errors[0].startswith("error: ") and str(path) in errors[0]
        assert not out.exists() and not list(folder.glob(".cli_bvh.npz*"))
