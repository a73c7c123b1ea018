"""Regression tests from the black-box bad-input sweep: one ``error:`` line, exit 2, nothing written."""

import hashlib

import pytest

from ictus.cli.main import main
from ictus.errors import DataError, ParameterError
from ictus.io.atomic import atomic_path


def _fails(capsys, args, match):
    capsys.readouterr()
    assert main([str(a) for a in args]) == 2
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:"), err
    assert match in lines[0], lines[0]
    assert "Traceback" not in err


def _listing(folder):
    return sorted(p.name for p in folder.rglob("*"))


@pytest.fixture()
def inputs(tmp_path):
    folder = tmp_path / "in"
    folder.mkdir()
    (folder / "adir.json").mkdir()
    (folder / "afile.json").write_text('{"a": 1}\n')
    (folder / "rec.npz").write_bytes(b"not really a recording")
    return folder


def _sha(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_simulate_out_is_a_folder(capsys, inputs, tmp_path):
    _fails(capsys, ["simulate", "--out", inputs / "adir.json", "--bars", "3"], "must end in .npz")
    (inputs / "d.npz").mkdir()
    _fails(capsys, ["simulate", "--out", inputs / "d.npz", "--bars", "3"], "is a folder; give a file path")


def test_simulate_second_output_failing_leaves_no_first_output(capsys, inputs, tmp_path):
    out = tmp_path / "o.npz"
    _fails(
        capsys, ["simulate", "--out", out, "--bars", "3", "--truth", tmp_path / "t.json"], "must end in .csv"
    )
    (tmp_path / "t.csv").mkdir()
    _fails(capsys, ["simulate", "--out", out, "--bars", "3", "--truth", tmp_path / "t.csv"], "is a folder")
    _fails(capsys, ["simulate", "--out", out, "--bars", "3", "--csv", tmp_path / "m.npz"], "must end in .csv")
    assert not out.exists()


def test_simulate_and_learn_refuse_negative_seed(capsys, inputs, tmp_path):
    _fails(capsys, ["simulate", "--out", tmp_path / "o.npz", "--seed", "-1"], "--seed must be an integer")
    _fails(capsys, ["learn", inputs / "rec.npz", "--out", tmp_path / "o.json", "--seed", "-1"], "--seed")
    assert not (tmp_path / "o.npz").exists() and not (tmp_path / "o.json").exists()


def test_output_under_a_file_is_refused(capsys, inputs, tmp_path):
    _fails(capsys, ["simulate", "--out", inputs / "afile.json" / "o.npz"], "is a file, not a folder")


def test_preprocess_csv_is_checked_before_writing(capsys, inputs, tmp_path):
    before = _sha(inputs / "rec.npz")
    out = tmp_path / "g.npz"
    _fails(capsys, ["preprocess", inputs / "rec.npz", "--out", out, "--csv", tmp_path / "g.txt"], ".csv")
    (tmp_path / "g.csv").mkdir()
    _fails(capsys, ["preprocess", inputs / "rec.npz", "--out", out, "--csv", tmp_path / "g.csv"], "folder")
    assert not out.exists() and _sha(inputs / "rec.npz") == before


def test_learn_report_must_be_a_folder(capsys, inputs, tmp_path):
    out = tmp_path / "o.json"
    _fails(
        capsys, ["learn", inputs / "rec.npz", "--out", out, "--report", inputs / "afile.json"], "not a folder"
    )
    _fails(capsys, ["learn", inputs / "rec.npz", "--out", out, "--report", out], "must differ from --out")
    assert not out.exists() and (inputs / "afile.json").read_text() == '{"a": 1}\n'


def test_plot_and_beats_outputs(capsys, inputs, tmp_path):
    (tmp_path / "h.png").mkdir()
    _fails(capsys, ["plot", inputs / "rec.npz", "--heatmap", tmp_path / "h.png"], "is a folder")
    _fails(capsys, ["beats", inputs / "rec.npz", "--out", tmp_path / "b.wav"], "must end in .beats")


def test_conduct_refuses_absurd_rates(capsys, inputs, tmp_path):
    args = ["conduct", inputs / "rec.npz", "-g", inputs / "afile.json", "--out", tmp_path / "c", "--no-video"]
    _fails(capsys, [*args, "--rate", "1e9"], "--rate must be between 1 and 10000 Hz")
    _fails(capsys, [*args, "--fps", "1e6"], "--fps must be at most")
    _fails(capsys, [*args[:4], "--out", inputs / "afile.json" / "c"], "is a file, not a folder")
    assert not (tmp_path / "c").exists()


def test_demo_validates_before_creating_its_folder(capsys, inputs, tmp_path):
    out = tmp_path / "demo"
    _fails(capsys, ["demo", "--out", out, "--bars", "0"], "n_bars must be >= 3")
    _fails(capsys, ["demo", "--out", out, "--music-seconds", "nan"], "music_seconds")
    _fails(capsys, ["demo", "--out", out, "--seed", "-1"], "seed must be an integer")
    _fails(capsys, ["demo", "--out", inputs / "afile.json"], "not a folder")
    assert not out.exists()


def test_benchmark_outputs_checked_first(capsys, tmp_path):
    _fails(capsys, ["benchmark", "--seeds", "1", "--json", tmp_path / "r.png"], "--json")
    _fails(capsys, ["benchmark", "--seeds", "1", "--markdown", tmp_path / "r.json"], "--markdown")
    assert _listing(tmp_path) == []


def test_main_turns_oserror_and_memoryerror_into_one_line(capsys, monkeypatch, tmp_path):
    import ictus.simulate

    def boom(**_):
        raise MemoryError

    monkeypatch.setattr(ictus.simulate, "simulate", boom)
    _fails(capsys, ["simulate", "--out", tmp_path / "o.npz"], "not enough memory")

    def exists(**_):
        raise FileExistsError(17, "File exists", "somewhere")

    monkeypatch.setattr(ictus.simulate, "simulate", exists)
    _fails(capsys, ["simulate", "--out", tmp_path / "o.npz"], "somewhere: File exists")
    assert not (tmp_path / "o.npz").exists()


def test_atomic_path_refuses_a_folder_target(tmp_path):
    with pytest.raises(ParameterError, match="is a folder; give a file path"):
        with atomic_path(tmp_path):
            pass
    assert _listing(tmp_path) == []


def test_a_folder_given_as_input_file_is_named_a_folder(capsys, inputs, tmp_path):
    folder = inputs / "adir.json"
    _fails(capsys, ["info", folder], "is a folder; give a file")
    _fails(capsys, ["learn", folder, "--out", tmp_path / "o.json"], "is a folder; give a file")
    _fails(capsys, ["benchmark", "--from-json", folder], "is a folder; give a file")
    (inputs / "d.npz").mkdir()
    _fails(capsys, ["preprocess", inputs / "d.npz", "--out", tmp_path / "g.npz"], "is a folder; give a file")
    _fails(capsys, ["plot", inputs / "d.npz", "--out", tmp_path / "g.png"], "is a folder; give a file")


def test_unknown_unit_is_refused_even_for_npz(capsys, inputs, tmp_path):
    _fails(
        capsys, ["preprocess", inputs / "rec.npz", "--out", tmp_path / "g.npz", "--unit", "parsec"], "--unit"
    )
    _fails(capsys, ["info", inputs / "rec.npz", "--unit", "parsec"], "unknown length unit")


def test_demo_refuses_a_huge_piece(capsys, tmp_path):
    _fails(
        capsys, ["demo", "--out", tmp_path / "d", "--music-seconds", "1e9"], "music_seconds must be between"
    )
    assert not (tmp_path / "d").exists()


def test_first_downbeat_after_the_end_is_refused(capsys, tmp_path):
    import numpy as np
    import soundfile as sf

    wav = tmp_path / "click.wav"
    sr = 22050
    y = np.zeros(3 * sr)
    y[:: sr // 2] = 1.0
    sf.write(wav, y, sr)
    _fails(capsys, ["beats", wav, "--first-downbeat", "1e9"], "after the end of click.wav")
    from scipy.interpolate import splrep

    from ictus.conduct import conduct
    from ictus.errors import ParameterError
    from ictus.learn.gesture import GeneralisedGesture

    t = np.linspace(0.0, 2.0, 41)
    reps = [splrep(t, ch, per=True, k=3, s=0) for ch in (np.sin(np.pi * t), np.cos(np.pi * t)) * 2]
    coefs = np.column_stack([c[: reps[0][0].size - 4] for _, c, _ in reps])
    gesture = GeneralisedGesture(knots=reps[0][0], coefs=coefs, period=2.0, meter=4)
    with pytest.raises(ParameterError, match="after the end of the audio"):
        conduct(wav, gesture, first_downbeat=1e9)


def test_simulate_refuses_a_take_too_long_to_hold(capsys, tmp_path):
    _fails(capsys, ["simulate", "--out", tmp_path / "o.npz", "--bars", "900000"], "use fewer bars")
    _fails(
        capsys,
        ["simulate", "--out", tmp_path / "o.npz", "--sample-rate", "1e12", "--bars", "3"],
        "sample_rate must be at most",
    )
    assert not (tmp_path / "o.npz").exists()


def test_serve_refuses_a_folder_without_a_player(capsys, inputs):
    _fails(capsys, ["serve", inputs / "adir.json"], "has no index.html")
    _fails(capsys, ["serve", inputs / "afile.json"], "is not a folder")


def test_sigterm_mid_write_leaves_no_temporary_file(tmp_path):
    import subprocess
    import sys

    code = (
        "import os, signal, sys\n"
        "import ictus.simulate\n"
        "from ictus.io.atomic import atomic_path\n"
        "def killed(**_):\n"
        f"    with atomic_path({str(tmp_path / 'x.npz')!r}) as tmp:\n"
        "        tmp.write_bytes(b'partial')\n"
        "        os.kill(os.getpid(), signal.SIGTERM)\n"
        "ictus.simulate.simulate = killed\n"
        "from ictus.cli.main import main\n"
        f"sys.exit(main(['simulate', '--out', {str(tmp_path / 'o.npz')!r}]))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 143, proc.stderr
    assert _listing(tmp_path) == []


def test_a_later_output_that_cannot_be_written_leaves_no_earlier_one(capsys, tmp_path):
    rec = tmp_path / "rec.npz"
    assert main(["simulate", "--out", str(rec), "--bars", "6"]) == 0
    _fails(
        capsys, ["preprocess", rec, "--out", tmp_path / "ok.npz", "--csv", "/proc/self/g.csv"], "cannot write"
    )
    _fails(capsys, ["simulate", "--out", tmp_path / "s.npz", "--truth", "/proc/self/t.csv"], "cannot write")
    _fails(capsys, ["learn", rec, "--out", tmp_path / "g.json", "--report", "/proc/self/rep"], "cannot write")
    assert _listing(tmp_path) == ["rec.npz"]


def test_fifos_are_refused_not_waited_on(capsys, tmp_path):
    import os

    fifo = tmp_path / "f.wav"
    os.mkfifo(fifo)
    _fails(capsys, ["beats", fifo], "is not a regular file")
    _fails(capsys, ["info", fifo], "is not a regular file")
    _fails(capsys, ["preprocess", fifo, "--out", tmp_path / "g.npz"], "is not a regular file")
    _fails(capsys, ["benchmark", "--from-json", fifo], "is not a regular file")


def test_counts_are_bounded(capsys, tmp_path):
    _fails(capsys, ["benchmark", "--seeds", "1000000000"], "--seeds must be an integer in 1..")
    _fails(capsys, ["benchmark", "--seeds", "0"], "--seeds must be an integer in 1..")


def test_demo_refuses_the_current_folder(capsys):
    _fails(capsys, ["demo", "--out", ""], "must be named")
    _fails(capsys, ["demo", "--out", "."], "must be named")


def test_rich_markup_in_names_is_shown_literally(capsys, tmp_path):
    out = tmp_path / "take[/b][live].npz"
    capsys.readouterr()
    assert main(["simulate", "--out", str(out), "--bars", "3"]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    assert main(["info", str(out)]) == 0
    assert str(out) in capsys.readouterr().out


@pytest.mark.parametrize("meter", ["5/4", "7/8", "3/0", "4/4/4", "1"])
def test_beats_meter_and_limit_are_checked(capsys, tmp_path, meter):
    _fails(capsys, ["beats", tmp_path / "song.wav", "--meter", meter], "--meter must be 2/4, 3/4, 4/4 or 6/8")
    _fails(capsys, ["beats", tmp_path / "song.wav", "--limit", "-1"], "--limit must be 0")


@pytest.fixture(scope="module")
def motive_csv(tmp_path_factory):
    import numpy as np

    from ictus.io.readers import write_take
    from ictus.io.take import Take
    from ictus.simulate import simulate

    rec = simulate(model=2, subject=1, n_bars=4, random_state=1).recording
    names = [f"Hand:Marker{i}" for i in (1, 2, 3)] + [f"Chest:Marker{i}" for i in (1, 2, 3)]
    take = Take(
        marker_names=tuple(names),
        positions=np.concatenate([rec.hand, rec.chest], axis=1)[:300],
        sample_rate=rec.sample_rate,
        rigid_bodies={"Hand": tuple(names[:3]), "Chest": tuple(names[3:])},
    )
    return write_take(take, tmp_path_factory.mktemp("motive") / "take.csv", format="motive")


@pytest.mark.parametrize("where", [0.5, 0.1, 0.01])
def test_a_bare_cr_in_a_motive_csv_names_its_line(capsys, tmp_path, motive_csv, where):
    text = motive_csv.read_text()
    i = int(len(text) * where)
    damaged = tmp_path / "cr.csv"
    damaged.write_text(text[:i] + "\r" + text[i:], newline="")
    _fails(capsys, ["info", damaged], "a bare carriage return (CR)")
    big = tmp_path / "big.csv"
    big.write_text(text.replace("\n", "\n" + '"' + "x" * 200_000 + '"\n', 1), newline="")
    _fails(capsys, ["info", big], "big.csv")


@pytest.fixture(scope="module")
def clicks(tmp_path_factory):
    import numpy as np
    import soundfile as sf

    sr = 22050
    y = np.zeros(12 * sr, dtype=np.float32)
    for t in np.arange(0.5, 11.9, 0.5):
        i = int(t * sr)
        y[i : i + 300] += np.sin(np.arange(300) * 0.3) * np.exp(-np.arange(300) / 60)
    path = tmp_path_factory.mktemp("clicks") / "click.wav"
    sf.write(path, y, sr)
    return path


@pytest.mark.parametrize(
    ("times", "match"),
    [
        ([t * 1e6 for t in range(1, 12)], "give times in seconds"),
        ([t * 500.0 for t in range(1, 23)], "are the times in milliseconds?"),
        ([1 + k * 1e-6 for k in range(20)], "0.001 ms apart"),
        ([100 + 0.5 * k for k in range(20)], "beat file of another piece"),
        ([6.0], "scoring needs at least 2"),
    ],
)
def test_beats_reference_in_the_wrong_unit_or_of_another_piece(capsys, tmp_path, clicks, times, match):
    ref = tmp_path / "ref.beats"
    ref.write_text("".join(f"{t:.7f}\n" for t in times))
    _fails(capsys, ["beats", clicks, "--reference", ref], match)


@pytest.mark.parametrize(
    "doc",
    [
        {
            "results": [{"model": 1, "method": "m", "metric": "shape_rmse", "mean": 1, "std": 0}],
            "config": None,
        },
        {
            "results": [{"model": 1, "method": "m", "metric": "shape_rmse", "mean": 1, "std": 0}],
            "machine": "x",
        },
        {
            "results": [{"model": 1, "method": "m", "metric": "shape_rmse", "mean": 1, "std": 0}],
            "reference": "x",
        },
        {"results": [{"model": 1, "method": "m", "metric": "shape_rmse", "mean": "1", "std": 0}]},
        {"results": [1, 2]},
        {"results": []},
    ],
)
def test_benchmark_from_json_structure(capsys, tmp_path, doc):
    import json

    path = tmp_path / "b.json"
    path.write_text(json.dumps(doc))
    code = main(["benchmark", "--from-json", str(path), "--markdown", str(tmp_path / "b.md")])
    err = capsys.readouterr().err
    assert code in (0, 2) and "Traceback" not in err
    if code == 2:
        assert err.startswith("error:") and err.count("\n") == 1 and not (tmp_path / "b.md").exists()


def test_conduct_library_limits_and_named_parameters(tmp_path):
    import numpy as np
    import soundfile as sf

    from ictus.conduct import conduct
    from ictus.errors import FormatError
    from ictus.learn.gesture import GeneralisedGesture

    t = np.linspace(0.0, 2.0, 41)
    from scipy.interpolate import splrep

    reps = [splrep(t, ch, per=True, k=3, s=0) for ch in (np.sin(np.pi * t), np.cos(np.pi * t)) * 2]
    coefs = np.column_stack([c[: reps[0][0].size - 4] for _, c, _ in reps])
    gesture = GeneralisedGesture(knots=reps[0][0], coefs=coefs, period=2.0, meter=3)
    wav = tmp_path / "click.wav"
    y = np.zeros(3 * 22050)
    y[::11025] = 1.0
    sf.write(wav, y, 22050)
    for kwargs, match in [
        ({"rate": 1e9}, "rate must be between 1 and 10000 Hz"),
        ({"rate": 0.001}, "rate must be between"),
        ({"first_downbeat": "x"}, "first_downbeat must be a time in seconds"),
        ({"meter": "4/4"}, "beats 3 per bar but meter is 4/4"),
        ({"meter": "7/8"}, "meter must be 2/4"),
        ({"loudness": "yes"}, "loudness must be True or False"),
    ]:
        with pytest.raises(ParameterError, match=match):
            conduct(wav, gesture, **kwargs)
    with pytest.raises(FormatError, match="is a folder"):
        conduct(tmp_path, gesture)


def test_absurd_magnitudes_are_refused_without_numerical_warnings(capsys, tmp_path, clicks):
    import dataclasses

    import numpy as np
    import soundfile as sf

    from ictus.io.npz import load_recording, save_recording

    y, sr = sf.read(clicks, dtype="float32")
    sf.write(tmp_path / "loud.wav", y * np.float32(1e30), sr, subtype="FLOAT")
    _fails(capsys, ["beats", tmp_path / "loud.wav"], "dB over full scale")
    assert main(["simulate", "--out", str(tmp_path / "rec.npz"), "--bars", "6"]) == 0
    rec = load_recording(tmp_path / "rec.npz")
    with pytest.raises(DataError, match="is the length unit wrong"):
        dataclasses.replace(rec, hand=rec.hand * 1e300)
    with pytest.raises(DataError, match="more than 1e6 is no conducting gesture"):
        from ictus.preprocess import preprocess

        g = preprocess(rec)
        dataclasses.replace(g, data=g.data * 1e300)
    del save_recording


def test_warnings_are_one_line_and_decoder_chatter_is_silenced(tmp_path):
    import subprocess
    import sys

    junk = tmp_path / "garbage.mp3"
    junk.write_bytes(b"\xff\xfb\x90\x00" + bytes(range(256)) * 800)
    proc = subprocess.run(
        [sys.executable, "-m", "ictus.cli.main", "beats", str(junk)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert proc.stderr.startswith("error:") and "possibly a pipe" not in proc.stderr
    # `ictus live` opens its file through another path: the same one line, no mpg123 resync notes
    from ictus.conduct.builtin import builtin_gesture

    builtin_gesture("4/4").save(tmp_path / "g.json")
    live = [sys.executable, "-m", "ictus.cli.main", "live", str(junk), "-g", str(tmp_path / "g.json"), "--replay",
            "--no-osc", "--mute", "--seconds", "1"]  # fmt: skip
    proc = subprocess.run(live, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert "is not a readable audio file" in proc.stderr and "possibly a pipe" not in proc.stderr
    code = (
        "import warnings, sys\n"
        "import ictus.simulate\n"
        "from ictus.errors import QualityWarning\n"
        "def s(**_):\n"
        "    warnings.warn('a long gap in marker [b]Hand[/b]', QualityWarning)\n"
        "    raise SystemExit(0)\n"
        "ictus.simulate.simulate = s\n"
        "from ictus.cli.main import main\n"
        f"main(['simulate', '--out', {str(tmp_path / 'o.npz')!r}])\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.stderr == "warning: a long gap in marker [b]Hand[/b]\n", proc.stderr


def test_conduct_refuses_a_gesture_whose_meter_was_edited(capsys, tmp_path, clicks):
    # the reproducer: a 4/4 gesture (10 key points) edited to meter 3 with its checksum recomputed
    import json

    from ictus.conduct.builtin import builtin_gesture
    from ictus.learn.gesture import _checksum

    doc = builtin_gesture("4/4").to_dict()
    doc["gesture"]["meter"] = 3
    doc["checksum"] = _checksum(doc["gesture"])
    edited = tmp_path / "edited.json"
    edited.write_text(json.dumps(doc))
    out = tmp_path / "performance"
    _fails(capsys, ["conduct", clicks, "--gesture", edited, "--out", out, "--no-video"],
           "meter 3 disagrees with its time signature 4/4: 4 beats per bar")  # fmt: skip
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["edited.json"]
