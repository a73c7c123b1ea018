"""`ictus live`: a replay writes its files and report; bad input is one `error:` line and exit 2, and a
failure mid-stream still writes what was conducted up to then."""

from __future__ import annotations

import json
import socket

import numpy as np
import pytest
import soundfile as sf
from test_conduct_cli import _gesture

from click_audio import SR, clicks
from ictus.cli.main import main

REPORT_KEYS = ("f_measure", "cmlt", "amlt", "lock_beats", "goal_error_ms_median", "goal_error_ms_p95",
               "block_ms_p99", "latency_ms_p99", "jerk_peak", "n_beats")  # fmt: skip


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("live")
    y, times = clicks(100.0, 12.0)
    sf.write(folder / "song.wav", y, SR)
    (folder / "song.beats").write_text("".join(f"{t:.4f}\n" for t in times))
    return {
        "song": folder / "song.wav",
        "beats": folder / "song.beats",
        "gesture": _gesture(folder / "g.json"),
        "dir": folder,
    }


def _one_error_line(capsys, argv, match):
    capsys.readouterr()
    assert main([str(a) for a in argv]) == 2
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:") and match in lines[0], err
    return lines[0]


def test_replay_writes_trajectory_beats_and_report(files, tmp_path, capsys):
    out, report = tmp_path / "run", tmp_path / "r.json"
    argv = ["live", files["song"], "-g", files["gesture"], "--replay", "--no-osc", "--reference", files["beats"],
            "--report", report, "--out", out]  # fmt: skip
    assert main([str(a) for a in argv]) == 0
    doc = json.loads(report.read_text())
    assert doc["schema"] == "ictus.live_report" and all(k in doc for k in REPORT_KEYS)
    assert doc["f_measure"] > 0.9 and doc["n_beats"] >= 15 and doc["ended"] == "end of input"
    assert doc["scheduling"] == "normal"  # a replay never asks for real-time priority
    assert json.loads((out / "live_report.json").read_text())["n_beats"] == doc["n_beats"]
    rows = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    assert rows.shape[1] == 5 and np.allclose(np.diff(rows[:, 0]), 0.01)
    beats = np.loadtxt(out / "beats.txt", comments="#")
    assert beats.shape == (doc["n_beats"], 2)
    assert "F " in capsys.readouterr().out


@pytest.mark.parametrize("method", [None, "pointer", "score"])
def test_each_phase_tracker_runs_from_the_command_line_and_the_pointer_is_the_default(
    files, tmp_path, capsys, method
):
    report = tmp_path / "r.json"
    argv = ["live", files["song"], "-g", files["gesture"], "--replay", "--no-osc",
            "--reference", files["beats"], "--report", report]  # fmt: skip
    if method is not None:
        argv += ["--method", method]
    assert main([str(a) for a in argv]) == 0
    doc = json.loads(report.read_text())
    assert doc["f_measure"] > 0.9 and doc["method"] == (method or "pointer")


@pytest.mark.parametrize(("speed", "flag"), [("1", []), ("1", ["--no-realtime"]), ("8", [])])
def test_a_paced_run_reports_its_scheduling(files, tmp_path, capsys, speed, flag):
    report = tmp_path / "r.json"
    argv = ["live", files["song"], "-g", files["gesture"], "--speed", speed, "--seconds", "1", "--no-osc", "--mute",
            "--report", report, *flag]  # fmt: skip
    assert main([str(a) for a in argv]) == 0
    got = json.loads(report.read_text())["scheduling"]
    if flag:
        assert got == "normal"
    elif speed == "8":  # faster than real time: never asked for (it would hold a core at real-time priority)
        assert got == "normal (faster than real time)"
        assert "scheduling: normal (faster than real time)" in capsys.readouterr().out
    else:  # asked for: granted, or refused with the reason (and then the summary says why)
        assert got == "SCHED_RR 10" or (got.startswith("normal (") and got.endswith(")"))
        assert (f"scheduling: {got}" in capsys.readouterr().out) == got.startswith("normal (")


def test_bad_input_is_one_line_and_nothing_written(files, tmp_path, capsys):
    base = ["live", files["song"], "-g", files["gesture"], "--replay", "--no-osc"]
    _one_error_line(capsys, ["live", files["song"]], "--gesture is required")
    _one_error_line(capsys, [*base, "--rate", "5000"], "--rate must lie in")
    _one_error_line(capsys, [*base, "--speed", "2"], "not both")
    _one_error_line(capsys, [*base, "--method", "bogus"], "--method must be one of score, pll, pointer")
    _one_error_line(capsys, [*base, "--report", tmp_path / "r.txt"], "must end in .json")
    _one_error_line(capsys, [*base, "--meter", "3/4"], "differs from the gesture")
    _one_error_line(capsys, ["live", files["song"], "-g", files["gesture"], "--replay", "--osc", "no-such-host.invalid:9000"],
                    "cannot resolve host")  # fmt: skip
    not_audio = tmp_path / "notes.wav"
    not_audio.write_text("not audio at all\n")
    _one_error_line(
        capsys,
        ["live", not_audio, "-g", files["gesture"], "--replay", "--no-osc"],
        "is not a readable audio file",
    )
    _one_error_line(
        capsys, ["live", tmp_path, "-g", files["gesture"], "--replay", "--no-osc"], "not a regular file"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.wav"]


def test_port_in_use(files, capsys):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen(1)
        port = s.getsockname()[1]
        _one_error_line(capsys, ["live", files["song"], "-g", files["gesture"], "--replay", "--no-osc", "--serve",
                                 "--port", port], "cannot listen")  # fmt: skip


def test_truncated_file_is_a_clean_stop_with_the_report(files, tmp_path, capsys):
    cut = tmp_path / "cut.wav"
    data = files["song"].read_bytes()
    cut.write_bytes(data[: len(data) // 2])  # the header still promises 12 s; libsndfile reads what is there
    out = tmp_path / "run"
    assert (
        main([str(a) for a in ["live", cut, "-g", files["gesture"], "--replay", "--no-osc", "--out", out]])
        == 0
    )
    doc = json.loads((out / "live_report.json").read_text())
    assert doc["ended"] == "end of input" and 5.5 < doc["audio_s"] < 6.5 and doc["n_beats"] > 5


def test_corrupt_mid_stream_is_one_line_exit_2_and_keeps_what_was_conducted(files, tmp_path, capsys):
    y, sr = sf.read(files["song"], dtype="float32")
    flac = tmp_path / "song.flac"
    sf.write(flac, y, sr)
    data = bytearray(flac.read_bytes())
    mid = len(data) // 2
    data[mid : mid + 4000] = np.random.default_rng(1).integers(0, 256, 4000, dtype=np.uint8).tobytes()
    flac.write_bytes(bytes(data))
    out = tmp_path / "run"
    _one_error_line(
        capsys, ["live", flac, "-g", files["gesture"], "--replay", "--no-osc", "--out", out], "audio ended at"
    )
    doc = json.loads((out / "live_report.json").read_text())
    assert doc["ended"].startswith("stopped: audio ended at") and doc["audio_s"] > 3.0 and doc["n_beats"] > 3
    assert (out / "trajectory.csv").stat().st_size > 1000


@pytest.mark.slow
@pytest.mark.parametrize(
    ("sig", "code", "ended"), [("SIGTERM", 143, "stopped by a signal"), ("SIGINT", 130, "interrupted")]
)
def test_signal_stops_cleanly_and_keeps_everything(files, tmp_path, sig, code, ended):
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "run"
    argv = [sys.executable, "-m", "ictus.cli.main", "live", str(files["song"]), "-g", str(files["gesture"]),
            "--speed", "1", "--no-osc", "--mute", "--out", str(out)]  # fmt: skip
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 30
    line = proc.stdout.readline()  # "conducting … live": the loop has started
    assert "conducting" in line
    time.sleep(3.0)
    proc.send_signal(getattr(signal, sig))
    _, err = proc.communicate(timeout=max(5.0, deadline - time.monotonic()))
    assert proc.returncode == code, err
    doc = json.loads((out / "live_report.json").read_text())
    assert doc["ended"].startswith(ended) and 1.5 < doc["audio_s"] < 11.0
    assert (out / "trajectory.csv").stat().st_size > 100 and (out / "beats.txt").exists()
    assert "Traceback" not in err
