import json

import numpy as np
import pytest

from ictus.cli.main import main
from ictus.robot.export import write_targets_json

FIELDS = ("tracking_rmse_mm", "tracking_max_mm", "goal_error_ms_median", "goal_error_ms_p95",
          "joint_speed_peak_ratio", "limit_violations", "amplitude_scale", "realtime_factor", "robot", "engine")  # fmt: skip


@pytest.fixture
def perf(tmp_path, beat_circle):
    folder = tmp_path / "perf"
    write_targets_json(folder / "targets.json", beat_circle(seconds=1.5, bpm=100, radius=0.1))
    return folder


def test_robot_list(capsys):
    assert main(["robot", "--robot", "list"]) == 0
    out = capsys.readouterr().out
    for name in ("panda", "iiwa14", "xarm6"):
        assert name in out


def _edit(perf, fn):
    doc = json.loads((perf / "targets.json").read_text())
    fn(doc)
    (perf / "targets.json").write_text(json.dumps(doc))


@pytest.mark.parametrize(
    ("case", "match"),
    [
        ("unknown robot", "unknown robot 'nao'"),
        ("out of reach", "placement out of reach of panda"),
        ("nan", "pos_y[3] (t = 0.030 s) is not a number"),
        ("decreasing time", "time does not increase at sample 5"),
        ("no targets", "holds no targets.json"),
        ("bad centre", "--centre must be three numbers"),
    ],
)
def test_bad_input_one_line_exit_2_nothing_written(perf, tmp_path, capsys, case, match):
    args = ["robot", str(perf), "--robot", "panda", "--out", str(tmp_path / "out"), "--no-video"]
    if case == "unknown robot":
        args[3] = "nao"
    elif case == "out of reach":
        args += ["--centre", "1.5,0,0.5"]
    elif case == "bad centre":
        args += ["--centre", "0.5,0"]
    elif case == "nan":
        _edit(perf, lambda d: d["columns"]["pos_y"].__setitem__(3, float("nan")))
    elif case == "decreasing time":
        _edit(perf, lambda d: d["t"].__setitem__(5, d["t"][3]))
    elif case == "no targets":
        (perf / "targets.json").unlink()
    assert main(args) == 2
    err = capsys.readouterr().err
    assert match in err.replace("\n", " ") and err.count("error:") == 1
    assert not (tmp_path / "out").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["perf"]  # no temporary folder left behind


@pytest.mark.slow
def test_robot_writes_every_output(perf, tmp_path, capsys):
    from ictus.robot.rosbag import JOINT_TOPIC, read_bag

    out = tmp_path / "out"
    assert (
        main(["robot", str(perf), "--robot", "panda", "--out", str(out), "--no-video", "--rate", "500"]) == 0
    )
    report = json.loads((out / "robot_report.json").read_text())
    for key in FIELDS:
        assert key in report
    assert report["limit_violations"] == 0 and report["rate"] == 500
    table = np.loadtxt(out / "joints.csv", delimiter=",", skiprows=1)
    assert table.shape == (751, 1 + 2 * 7)  # 1.5 s at 500 Hz, t + q1..q7 + qd1..qd7
    assert (out / "joints.csv").read_text().splitlines()[0].startswith("t,q1,q2")
    assert len(read_bag(out / "robot_bag")[JOINT_TOPIC]) == table.shape[0]
    assert (out / "joint_speeds.png").stat().st_size > 10_000
    assert "tracking RMSE" in capsys.readouterr().out


@pytest.mark.slow
def test_binding_case_is_scaled_or_refused(tmp_path, beat_circle, capsys):
    folder = tmp_path / "fast"
    write_targets_json(folder / "targets.json", beat_circle(seconds=1.5, bpm=180, radius=0.1, turns=4))
    base = ["robot", str(folder), "--robot", "panda", "--scale", "1.5", "--no-video", "--rate", "250"]
    assert main([*base, "--out", str(tmp_path / "a"), "--on-limit", "refuse"]) == 2
    err = capsys.readouterr().err.replace("\n", " ")
    assert "panda cannot conduct this at --scale 1.5: joint" in err and (
        "would reach" in err or "would need" in err
    )
    assert not (tmp_path / "a").exists()
    assert main([*base, "--out", str(tmp_path / "b")]) == 0
    report = json.loads((tmp_path / "b" / "robot_report.json").read_text())
    assert report["amplitude_scale"] < 1 and report["limit_violations"] == 0
    assert "amplitude" in report["limit_note"] and "to keep joint" in report["limit_note"]


@pytest.mark.slow
def test_robot_video_has_the_music_and_its_length(perf, tmp_path):
    import soundfile as sf

    from ictus.render.video import probe_media

    sr = 22050
    tt = np.arange(int(1.5 * sr)) / sr
    sf.write(tmp_path / "music.wav", 0.3 * np.sin(2 * np.pi * 440 * tt), sr)
    out = tmp_path / "out"
    args = ["robot", str(perf), "--robot", "xarm6", "--out", str(out), "--music", str(tmp_path / "music.wav")]
    assert main([*args, "--fps", "10"]) == 0
    info = probe_media(out / "robot.mp4")
    assert info["video_codec"] == "h264" and info["audio_codec"] == "aac"
    assert info["duration"] == pytest.approx(1.5, abs=0.15)
