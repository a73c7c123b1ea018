"""`ictus info` on every format, and `ictus preprocess` on real and corrupted motion-capture files."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import splrep

from ictus.cli.main import main
from ictus.io.npz import save_gestures, save_recording
from ictus.io.readers import take_from_recording, write_take
from ictus.learn.gesture import GeneralisedGesture
from ictus.simulate import simulate


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cli")
    sim = simulate(model=1, subject=1, n_bars=8, random_state=0)
    pos = np.array(sim.recording.hand)
    pos[100:110, 1] = np.nan  # one 0.1 s gap in Hand:Marker2
    rec = type(sim.recording)(
        hand=pos, chest=sim.recording.chest, sample_rate=100.0, beat_times=sim.recording.beat_times
    )
    take = take_from_recording(rec)
    out = {
        "motive": write_take(take, folder / "take.csv"),
        "qualisys": write_take(take, folder / "take.tsv"),
        "c3d": write_take(take, folder / "take.c3d"),
        "npz": save_recording(rec, folder / "rec.npz"),
    }
    from ictus.preprocess import preprocess

    gestures = preprocess(rec)
    out["gestures"] = save_gestures(gestures, folder / "g.npz")
    period = gestures.bar_duration
    x = np.r_[gestures.t, period]
    mean = gestures.data.mean(axis=0)
    tcks = [
        splrep(x, np.r_[mean[:, k], mean[0, k]], t=np.linspace(0, period, 10)[1:-1], k=3, per=True)
        for k in range(4)
    ]
    knots = tcks[0][0]
    coefs = np.stack([tck[1][: knots.size - 4] for tck in tcks], axis=1)
    gesture = GeneralisedGesture(
        knots=knots, coefs=coefs, period=period, keypoint_times=np.array([0.1, 0.9]), method="test"
    )
    out["json"] = gesture.save(folder / "gesture.json")
    return out


def _info(path, capsys, *extra):
    code = main(["info", str(path), *extra])
    return code, capsys.readouterr()


def test_info_motive(files, capsys):
    code, cap = _info(files["motive"], capsys)
    assert code == 0
    out = cap.out
    assert "format:       OptiTrack Motive CSV (format version 1.23)" in out
    assert "frames:       1801 (first frame 0)" in out and "frame rate:   100 Hz" in out
    assert "duration:     18.01 s" in out and "length unit:  m" in out
    assert "rigid bodies: Hand (3 markers: Hand:Marker1, Hand:Marker2, Hand:Marker3); Chest (3 markers" in out
    line = next(ln for ln in out.splitlines() if ln.strip().startswith("Hand:Marker2"))
    assert line.split()[1:4] == ["1", "10", "(1%)"] and "0.10 s" in line


@pytest.mark.parametrize(
    ("key", "expected"),
    [
        (
            "qualisys",
            [
                "Qualisys QTM TSV",
                "length unit:  mm (converted to m)",
                "rigid bodies: none",
                "lab vertical: z",
            ],
        ),
        ("c3d", ["format:       C3D", "frames:       1801 (first frame 1)"]),
        ("npz", ["ictus recording (.npz)", "beats:        33 (8 bars of 4), first at 1.000 s"]),
        (
            "gestures",
            ["ictus gestures (.npz)", "cycles:        6 x 200 samples x 4 channels", "bars kept:     1, 2"],
        ),
        (
            "json",
            ["ictus generalised gesture (JSON)", "method:       test", "key points:   2 at 0.100, 0.900 s"],
        ),
    ],
)
def test_info_other_formats(files, capsys, key, expected):
    code, cap = _info(files[key], capsys)
    assert code == 0
    for text in expected:
        assert text in cap.out


def test_info_real_files(shared_data, capsys):
    code, cap = _info(shared_data / "mocap_qualisys_tsv" / "Measurement1.tsv", capsys)
    assert code == 0 and "frames:       2000 (first frame 1)" in cap.out and "New 0015" in cap.out
    code, cap = _info(shared_data / "mocap_c3d" / "Optotrak.c3d", capsys)
    assert code == 0 and "frame rate:   30 Hz" in cap.out
    assert "warning:      truncated at a frame boundary: the header announces 1149 frames" in cap.out
    line = next(ln for ln in cap.out.splitlines() if ln.strip().startswith("Marker_52"))
    assert line.split()[1:3] == ["1", "29"]


def _corrupt(kind, source, tmp_path):
    data = source.read_bytes()
    if kind == "c3d":
        bad = data[: len(data) // 3]
    elif kind == "tsv":
        bad = data[: int(len(data) * 0.6)]  # cut inside a row
    else:
        lines = data.decode().split("\n")
        lines[40] = lines[40].replace(",", ",abc", 1)
        bad = "\n".join(lines).encode()
    path = tmp_path / f"corrupt{source.suffix}"
    path.write_bytes(bad)
    return path


def _one_clean_error_line(cap):
    lines = [ln for ln in cap.err.splitlines() if ln.strip()]
    assert len(lines) == 1, cap.err
    assert lines[0].startswith("error: ") and "Traceback" not in cap.err
    return lines[0]


@pytest.mark.parametrize(
    ("kind", "key", "message"),
    [
        (
            "c3d",
            "c3d",
            r"corrupt\.c3d: truncated C3D file: the header announces 1801 frames of 96 bytes but the data stop inside",
        ),
        (
            "tsv",
            "qualisys",
            r"corrupt\.tsv(, line \d+: \d+ values where 20 are expected|: NO_OF_FRAMES says 1801)",
        ),
        ("csv", "motive", r"corrupt\.csv, line 41: Time \(Seconds\) holds 'abc0.\d+', which is not a number"),
    ],
)
def test_corrupt_files_give_one_line_and_exit_2(files, tmp_path, capsys, kind, key, message):
    import re

    bad = _corrupt(kind, files[key], tmp_path)
    code, cap = _info(bad, capsys)
    assert code == 2 and re.search(message, _one_clean_error_line(cap))
    out = tmp_path / "g.npz"
    code = main(["preprocess", str(bad), "--bpm", "120", "--first-beat", "1", "--out", str(out)])
    cap = capsys.readouterr()
    assert code == 2 and re.search(message, _one_clean_error_line(cap))
    assert not out.exists() and not list(tmp_path.glob(".g.npz*"))


@pytest.mark.parametrize("key", ["motive", "qualisys", "c3d"])
def test_preprocess_reads_each_format(files, tmp_path, capsys, key):
    out = tmp_path / "g.npz"
    args = [
        "preprocess",
        str(files[key]),
        "--hand",
        "Hand:Marker1,Hand:Marker2,Hand:Marker3",
        "--chest",
        "Chest:Marker1,Chest:Marker2,Chest:Marker3",
        "--bpm",
        "120",
        "--first-beat",
        "1",
        "--out",
        str(out),
    ]
    assert main(args) == 0, capsys.readouterr().err
    from ictus.io.npz import load_gestures

    assert load_gestures(out).shape == (6, 200, 4)


def test_preprocess_real_qualisys_and_c3d(shared_data, tmp_path, capsys):
    from ictus.io.npz import load_gestures

    out = tmp_path / "q.npz"
    code = main(
        [
            "preprocess",
            str(shared_data / "mocap_qualisys_tsv" / "Measurement1.tsv"),
            "--hand",
            "New 0000",
            "--chest",
            "New 0002,New 0003,New 0004",
            "--bpm",
            "120",
            "--out",
            str(out),
        ]
    )
    assert code == 0, capsys.readouterr().err
    assert load_gestures(out).shape == (7, 200, 4)  # 9 whole bars end by 19.99 s, minus first and last
    # the real C3D lasts 0.97 s: three bars only fit at an unrealistic tempo, enough to show the reader works
    out = tmp_path / "c.npz"
    code = main(
        [
            "preprocess",
            str(shared_data / "mocap_c3d" / "Optotrak.c3d"),
            "--hand",
            "Marker_1",
            "--chest",
            "Marker_2,Marker_3,Marker_4",
            "--bpm",
            "1000",
            "--keep-first",
            "--keep-last",
            "--out",
            str(out),
        ]
    )
    assert code == 0, capsys.readouterr().err
    assert load_gestures(out).shape == (3, 200, 4)
    # without --hand the real files give the list of names to choose from, and exit code 2
    code = main(
        [
            "preprocess",
            str(shared_data / "mocap_c3d" / "Optotrak.c3d"),
            "--bpm",
            "1000",
            "--out",
            str(tmp_path / "x.npz"),
        ]
    )
    line = _one_clean_error_line(capsys.readouterr())
    assert code == 2 and "pass --hand NAME" in line and "Marker_1" in line
