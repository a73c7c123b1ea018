"""Regression tests from the black-box bad-input sweep: one ``error:`` line, exit 2, nothing written."""

import hashlib

import pytest

from ictus.cli.main import main
from ictus.errors import ParameterError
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
    _fails(capsys, [*args, "--rate", "1e9"], "--rate must be at most")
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
    _fails(capsys, ["simulate", "--out", tmp_path / "o.npz", "--bars", "1000000"], "use fewer bars")
    _fails(capsys, ["simulate", "--out", tmp_path / "o.npz", "--rate", "1e12", "--bars", "3"], "lower --rate")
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
