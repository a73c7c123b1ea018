import csv

import numpy as np
import pytest

from ictus.cli.main import main
from ictus.io.npz import load_gestures, load_recording


@pytest.fixture(scope="module")
def rec_path(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cli")
    rc = main(
        ["simulate", "--model", "3", "--subject", "1", "--bars", "40", "--seed", "0",
         "--out", str(folder / "rec.npz"), "--truth", str(folder / "truth.csv")]
    )  # fmt: skip
    assert rc == 0
    return folder / "rec.npz"


def test_simulate_then_preprocess_gives_38_200_4(rec_path, tmp_path, capsys):
    rec = load_recording(rec_path)
    assert rec.n_bars == 40 and rec.metadata["model"] == 3 and rec.metadata["seed"] == 0
    with open(rec_path.with_name("truth.csv")) as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t", "pos_x", "pos_y", "vel_x", "vel_y"] and len(rows) == 201
    capsys.readouterr()
    out = tmp_path / "g.npz"
    assert main(["preprocess", str(rec_path), "--out", str(out), "--csv", str(tmp_path / "g.csv")]) == 0
    g = load_gestures(out)
    assert g.shape == (38, 200, 4)
    text = capsys.readouterr().out
    assert "(38, 200, 4)" in text and "0 (first)" in text and "39 (last)" in text
    assert (tmp_path / "g.csv").is_file()


def test_preprocess_options(rec_path, tmp_path):
    out = tmp_path / "g3.npz"
    args = ["preprocess", str(rec_path), "--out", str(out), "--samples", "100", "--3d", "--keep-first"]
    assert main([*args, "--normalisation", "detrend-scale"]) == 0
    g = load_gestures(out)
    assert g.shape == (39, 100, 6) and g.normalisation == "detrend_scale"


def test_simulate_options_and_params(tmp_path):
    out = tmp_path / "r.npz"
    assert (
        main(["simulate", "--out", str(out), "--bars", "5", "--ideal", "-p", "sway=0", "--tempo", "90"]) == 0
    )
    rec = load_recording(out)
    assert rec.metadata["params"]["noise"] == 0.0 and rec.metadata["params"]["sway"] == 0.0
    np.testing.assert_allclose(np.diff(rec.beat_times), 60 / 90)


def test_plot(rec_path, tmp_path):
    g = tmp_path / "g.npz"
    assert main(["preprocess", str(rec_path), "--out", str(g)]) == 0
    assert main(["plot", str(g), "--out", str(tmp_path / "fig.png")]) == 0
    assert (tmp_path / "fig.png").is_file() and (tmp_path / "fig-normalisation.png").is_file()
    assert main(["plot", "--models", "--out", str(tmp_path / "models.png")]) == 0


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["simulate", "--model", "9", "--out", "{out}"], "model must be one of"),
        (["simulate", "--bars", "2", "--out", "{out}"], "n_bars must be >= 3"),
        (["simulate", "-p", "wobble=1", "--out", "{out}"], "unknown simulator parameter"),
        (["preprocess", "{missing}", "--out", "{out}"], "no such file"),
        (["preprocess", "{rec}", "--out", "{out}", "--samples", "3"], "n_samples must be >= 8"),
        (
            ["preprocess", "{rec}", "--out", "{out}", "--normalisation", "zscore"],
            "normalisation must be one of",
        ),
        (["preprocess", "{rec}", "--out", "{rec}"], "is also an input"),
        (["plot", "{rec}", "--out", "{out}"], "must end in .png"),
        (["plot", "--out", "{png}"], "give a gestures or recording"),
        (["plot", "{missing}", "--out", "{png}"], "no such file"),
    ],
)
def test_bad_input_exit_2_one_line_no_output(argv, match, rec_path, tmp_path, capsys):
    out = tmp_path / "out.npz"
    before = rec_path.read_bytes()
    png = tmp_path / "fig.png"
    paths = {"out": str(out), "missing": str(tmp_path / "nope.npz"), "rec": str(rec_path), "png": str(png)}
    capsys.readouterr()
    rc = main([a.format(**paths) for a in argv])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1 and match in err, err
    assert not out.exists() and not png.exists()
    assert rec_path.read_bytes() == before
