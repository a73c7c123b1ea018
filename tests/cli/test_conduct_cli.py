"""`ictus conduct`: the outputs of a run, the user's beat file honoured, bad audio refused with no output."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
import soundfile as sf
from scipy.interpolate import splrep

from ictus.cli.main import main
from ictus.errors import ParameterError
from ictus.learn.gesture import GeneralisedGesture


def _gesture(path: Path, meter: int = 4) -> Path:
    t = np.linspace(0.0, 2.0, 41)
    w = np.pi
    chans = (
        0.3 * np.sin(w * t),
        0.2 * np.cos(2 * w * t),
        0.3 * w * np.cos(w * t),
        -0.4 * w * np.sin(2 * w * t),
    )
    reps = [splrep(t, ch, per=True, k=3, s=0) for ch in chans]
    n_coef = reps[0][0].size - 4
    coefs = np.column_stack([c[:n_coef] for _, c, _ in reps])
    GeneralisedGesture(knots=reps[0][0], coefs=coefs, period=2.0, meter=meter).save(path)
    return path


@pytest.fixture(scope="module")
def song(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, np.ndarray]:
    """6 s of clicks and tones at 120 BPM (beats at 0.5 s + k 0.5 s), its beat file and the beat times."""
    folder = tmp_path_factory.mktemp("song")
    sr = 22050
    y = np.zeros(6 * sr, dtype=np.float32)
    times = np.arange(0.5, 5.9, 0.5)
    click = (np.sin(2 * np.pi * 1000 * np.arange(400) / sr) * np.exp(-np.arange(400) / 80)).astype(np.float32)
    for k, bt in enumerate(times):
        i = round(bt * sr)
        y[i : i + 400] += (1.0 if k % 4 == 0 else 0.5) * click
    sf.write(folder / "song.wav", y, sr)
    beat_file = folder / "song.beats"
    beat_file.write_text("# my own beats\n" + "".join(f"{t:.4f}\t{k % 4 + 1}\n" for k, t in enumerate(times)))
    return folder / "song.wav", beat_file, times


@pytest.fixture(scope="module")
def gesture_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _gesture(tmp_path_factory.mktemp("gesture") / "gesture.json")


def test_run_with_beat_file_writes_everything(song, gesture_file: Path, tmp_path: Path, capsys) -> None:
    wav, beat_file, times = song
    out = tmp_path / "out"
    rc = main(["conduct", str(wav), "--gesture", str(gesture_file), "--out", str(out), "--beats", str(beat_file),
               "--fps", "10", "--meter", "4/4"])  # fmt: skip
    printed = capsys.readouterr().out
    assert rc == 0
    assert {p.name for p in out.iterdir()} == {
        "trajectory.csv", "beats.txt", "targets.json", "fig13_mapping.png", "conduct.mp4", ".ictus-manifest.json"
    }  # fmt: skip
    with (out / "trajectory.csv").open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t", "pos_x", "pos_y", "vel_x", "vel_y"]
    table = np.array(rows[1:], dtype=float)
    assert np.allclose(np.diff(table[:, 0]), 0.01) and table[-1, 0] == pytest.approx(6.0)
    # the user's beats are used exactly, with their beat-in-bar
    lines = [ln.split() for ln in (out / "beats.txt").read_text().splitlines() if not ln.startswith("#")]
    assert np.allclose([float(a) for a, _ in lines], times, atol=1e-6)
    assert [int(b) for _, b in lines] == [k % 4 + 1 for k in range(times.size)]
    assert "11 beats" in printed and "120–120 BPM" in printed and "goal point" in printed
    assert not list(tmp_path.glob(".out.*"))  # the temporary folder is gone


@pytest.mark.slow  # beat tracking: ~3 s alone, more when it is the first to JIT librosa's kernels
def test_tracked_no_video_no_loudness_and_rerun(song, gesture_file: Path, tmp_path: Path, capsys) -> None:
    wav, beat_file, times = song
    out = tmp_path / "o"
    args = ["conduct", str(wav), "--gesture", str(gesture_file), "--out", str(out), "--no-video", "--no-loudness",
            "--timing", "smooth", "--rate", "50"]  # fmt: skip
    assert main(args) == 0
    assert not (out / "conduct.mp4").exists()
    lines = [ln.split() for ln in (out / "beats.txt").read_text().splitlines() if not ln.startswith("#")]
    tracked = np.array([float(a) for a, _ in lines])
    assert tracked.size >= times.size - 1
    assert np.abs(tracked[:, None] - times[None, :]).min(axis=1).max() < 0.03  # clicks tracked within 30 ms
    assert main([*args, "--beats", str(beat_file)]) == 0  # a second run replaces the files in the folder
    assert (out / "beats.txt").read_text().count("\n") == times.size + 1
    assert "within" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("name", "content", "match"),
    [
        ("silence.wav", "silence", "silent"),
        ("short.wav", "short", "shorter than"),
        (
            "corrupt.wav",
            b"RIFF\x24\x00\x00\x00WAVEfmt \x10\x00\x00\x00garbage-garbage",
            "not a readable audio",
        ),
        (
            "tune.mid",
            b"MThd\x00\x00\x00\x06\x00\x01\x00\x01\x01\xe0MTrk\x00\x00\x00\x00",
            "not a readable audio",
        ),
        ("notes.wav", b"just some text, not audio\n" * 40, "not a readable audio"),
    ],
)
def test_bad_audio_one_line_exit_2_no_output(
    gesture_file: Path, tmp_path: Path, capsys, name, content, match
) -> None:
    path = tmp_path / name
    if content == "silence":
        sf.write(path, np.zeros(22050 * 4, dtype=np.float32), 22050)
    elif content == "short":
        sf.write(path, 0.5 * np.sin(np.arange(11025) / 5.0).astype(np.float32), 22050)
    else:
        path.write_bytes(content)
    out = tmp_path / "out"
    rc = main(["conduct", str(path), "--gesture", str(gesture_file), "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and match in err and len(err.splitlines()) == 1
    assert not out.exists() and not list(tmp_path.glob(".out*"))


def test_refuses_to_overwrite_its_beat_file(song, gesture_file: Path, tmp_path: Path, capsys) -> None:
    wav, beat_file, _ = song
    out = tmp_path / "out"
    out.mkdir()
    mine = out / "beats.txt"
    mine.write_text(beat_file.read_text())
    rc = main(["conduct", str(wav), "--gesture", str(gesture_file), "--out", str(out), "--beats", str(mine)])
    assert rc == 2 and "is also an input" in capsys.readouterr().err
    assert mine.read_text() == beat_file.read_text() and [p.name for p in out.iterdir()] == ["beats.txt"]


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        (["--meter", "3/4"], "beats 4 per bar but meter is 3"),
        (["--meter", "four"], "--meter must be 2/4, 3/4, 4/4 or 6/8"),
        (["--meter", "5/4"], "--meter must be 2/4, 3/4, 4/4 or 6/8"),
        (["--timing", "cubic"], "--timing must be linear or smooth"),
        (["--rate", "0"], "--rate must be a positive"),
    ],
)
def test_bad_options(song, gesture_file: Path, tmp_path: Path, capsys, extra, match) -> None:
    wav, _, _ = song
    rc = main(["conduct", str(wav), "--gesture", str(gesture_file), "--out", str(tmp_path / "o"), *extra])
    assert rc == 2 and match in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_library_conduct_relabels_first_downbeat(song, gesture_file: Path) -> None:
    from ictus.conduct import conduct

    wav, beat_file, times = song
    calls: list[tuple[str, int, int]] = []
    perf = conduct(wav, gesture_file, beats=beat_file, first_downbeat=1.0, loudness=False,
                   progress=lambda d, c, t: calls.append((d, c, t)))  # fmt: skip
    assert calls[-1] == ("conducting", 4, 4) and perf.model == "gesture"
    assert perf.beats.beat_in_bar[times == 1.0][0] == 1 and perf.beats.beat_in_bar[0] == 4
    assert np.nanmax(perf.goal_error) < 1e-3 and perf.duration == pytest.approx(6.0)
    assert perf.trajectory.gain.min() == 1.0
    with pytest.raises(ParameterError, match="first_downbeat must be"):
        conduct(wav, gesture_file, beats=beat_file, first_downbeat=-1.0)


def test_html_player(song, gesture_file: Path, tmp_path: Path) -> None:
    wav, beat_file, _ = song
    out = tmp_path / "web"
    rc = main(["conduct", str(wav), "--gesture", str(gesture_file), "--out", str(out), "--beats", str(beat_file),
               "--no-video", "--html"])  # fmt: skip
    assert rc == 0 and (out / "index.html").is_file() and (out / "audio.wav").is_file()
    assert list(out.glob("trajectory-*.json"))
    # a later run without --html into the same folder removes the earlier player, keeps the user's own file
    (out / "notes.txt").write_text("mine")
    assert main(["conduct", str(wav), "--gesture", str(gesture_file), "--out", str(out), "--beats",
                 str(beat_file), "--no-video"]) == 0  # fmt: skip
    assert sorted(p.name for p in out.iterdir()) == [
        ".ictus-manifest.json", "beats.txt", "fig13_mapping.png", "notes.txt", "targets.json", "trajectory.csv"
    ]  # fmt: skip


@pytest.mark.parametrize("mode", ["beats", "extrema"])
def test_the_lead_note_is_shown_only_when_it_applies(
    song, gesture_file: Path, tmp_path: Path, monkeypatch, mode
):
    # "the beat falls ~0.25 s after the stroke's lowest point" is the paper's goal points; with
    # --goal-points extrema the beat falls on the lowest point, and the page and the video say that instead
    from ictus.render import player, video

    notes = []

    def fake_video(path, trajectory, **kwargs):  # the MP4 itself is tested in tests/render/test_video.py
        notes.append(kwargs["note"])
        Path(path).write_bytes(b"")
        return video.VideoInfo(Path(path), 1, 30.0, 1.0, 0.1, 480, 540)

    monkeypatch.setattr(video, "render_video", fake_video)
    wav, beat_file, _ = song
    out = tmp_path / "web"
    assert main(["conduct", str(wav), "--gesture", str(gesture_file), "--out", str(out), "--beats", str(beat_file),
                 "--html", "--goal-points", mode]) == 0  # fmt: skip
    page = (out / "index.html").read_text()
    lead, extrema = mode == "beats", mode == "extrema"
    assert notes == [video.LEAD_NOTE if lead else video.EXTREMA_NOTE]
    assert (player.LEAD_NOTE_HTML in page) == lead and (player.EXTREMA_NOTE_HTML in page) == extrema
    assert "0.25 s after each stroke" in notes[0] if lead else "0.25 s after each stroke" not in notes[0]
    assert "{{" not in page


def test_a_failing_run_leaves_the_earlier_folder(
    song, gesture_file: Path, tmp_path: Path, monkeypatch, capsys
):
    import ictus.conduct.outputs as outputs
    from ictus.errors import DataError

    wav, beat_file, _ = song
    out = tmp_path / "o"
    args = ["conduct", str(wav), "--gesture", str(gesture_file), "--out", str(out), "--beats", str(beat_file)]
    assert main([*args, "--no-video"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def fail(*a, **k):
        raise DataError("the video failed")

    monkeypatch.setattr("ictus.render.video.render_video", fail)
    assert outputs.VIDEO_MP4 == "conduct.mp4"
    assert main([*args, "--rate", "50"]) == 2
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o"]


@pytest.mark.slow
def test_learned_gesture_on_unseen_music(tmp_path: Path, capsys) -> None:
    """The issue's promise: simulate → learn → conduct a WAV never seen, with a sounding MP4 and Fig. 13."""
    from ictus.learn.generaliser import KeypointGeneraliser
    from ictus.music.synth import synthesise_demo
    from ictus.preprocess import preprocess
    from ictus.render.video import probe_media
    from ictus.simulate import simulate

    gesture = KeypointGeneraliser().fit(preprocess(simulate(model=1, n_bars=12).recording)).gesture_
    gesture.save(tmp_path / "model1.json")
    demo = synthesise_demo(duration=10.0, sr=22050, random_state=3)
    sf.write(tmp_path / "unseen.wav", demo.y, demo.sr)
    out = tmp_path / "run"
    rc = main(["conduct", str(tmp_path / "unseen.wav"), "--gesture", str(tmp_path / "model1.json"), "--out", str(out),
               "--fps", "15"])  # fmt: skip
    assert rc == 0, capsys.readouterr().err
    probe = probe_media(out / "conduct.mp4")
    assert probe["audio_codec"] == "aac" and probe["video_codec"] == "h264"
    assert probe["duration"] == pytest.approx(10.0, abs=0.15)
    assert (out / "fig13_mapping.png").stat().st_size > 20_000
    from ictus.conduct import conduct

    perf = conduct(tmp_path / "unseen.wav", gesture)
    assert np.nanmax(perf.goal_error) < 1e-3  # metres: at every tracked beat the hand is on its goal point


def test_missing_song_and_bad_gesture(song, tmp_path: Path, capsys) -> None:
    wav, _, _ = song
    bad = tmp_path / "gesture.json"
    bad.write_text("{not json")
    assert main(["conduct", str(wav), "--gesture", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "not valid JSON" in capsys.readouterr().err
    good = _gesture(tmp_path / "g.json")
    assert (
        main(["conduct", str(tmp_path / "nope.wav"), "--gesture", str(good), "--out", str(tmp_path / "o")])
        == 2
    )
    assert "no such audio file" in capsys.readouterr().err
    assert main(["conduct", str(wav), "--gesture", str(good), "--out", str(wav)]) == 2
    assert "is not a folder" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
