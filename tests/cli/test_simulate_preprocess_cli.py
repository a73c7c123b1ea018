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
        main(["simulate", "--out", str(out), "--bars", "5", "--ideal", "--param", "sway=0", "--bpm", "90"])
        == 0
    )
    rec = load_recording(out)
    assert rec.metadata["params"]["noise"] == 0.0 and rec.metadata["params"]["sway"] == 0.0
    np.testing.assert_allclose(np.diff(rec.beat_times), 60 / 90)


@pytest.mark.parametrize(("argv", "meter", "key"), [(["--model", "3/4-1"], 3, "3/4-1"), (["--meter", "2"], 2, "2/4-1"),
                                                    (["--model", "6", "--meter", "3"], 3, "3/4-1")])  # fmt: skip
def test_simulate_and_preprocess_other_meters(argv, meter, key, tmp_path, capsys):
    rec, out = tmp_path / "r.npz", tmp_path / "g.npz"
    assert main(["simulate", *argv, "--bars", "6", "--out", str(rec)]) == 0
    assert f"({key}, classical {meter}/4)" in " ".join(capsys.readouterr().out.split())
    r = load_recording(rec)
    assert r.meter == meter and r.metadata["model_key"] == key and r.n_bars == 6
    assert main(["preprocess", str(rec), "--out", str(out)]) == 0  # the recording's own meter
    g = load_gestures(out)
    assert g.meter == meter and g.shape == (4, 200, 4) and g.bar_duration == pytest.approx(meter * 0.5)


def test_plot(rec_path, tmp_path):
    g = tmp_path / "g.npz"
    assert main(["preprocess", str(rec_path), "--out", str(g)]) == 0
    assert main(["plot", str(g), "--out", str(tmp_path / "fig.png")]) == 0
    assert (tmp_path / "fig.png").is_file() and (tmp_path / "fig-normalisation.png").is_file()
    assert main(["plot", "--models", "--out", str(tmp_path / "models.png")]) == 0
    assert main(["plot", "--subjects", "1,2", "--model", "2/4-1", "--out", str(tmp_path / "subj.png")]) == 0
    assert (tmp_path / "subj.png").stat().st_size > 10_000


def test_plot_a_failing_later_figure_leaves_no_earlier_one(rec_path, tmp_path, monkeypatch, capsys):
    # the heat-map is drawn first, Fig. 4 and Fig. 3 after it: all three are committed together, or none
    from ictus.errors import DataError
    from ictus.render import preprocess_figures

    g, out = tmp_path / "g.npz", tmp_path / "figs"
    assert main(["preprocess", str(rec_path), "--out", str(g)]) == 0
    out.mkdir()

    def fails(*args, **kwargs):
        raise DataError("Fig. 4 could not be drawn")

    monkeypatch.setattr(preprocess_figures, "plot_file", fails)
    capsys.readouterr()
    argv = ["plot", str(g), "--heatmap", str(out / "heat.png"), "--out", str(out / "fig.png")]
    assert main(argv) == 2
    assert capsys.readouterr().err.strip() == "error: Fig. 4 could not be drawn"
    assert sorted(p.name for p in out.iterdir()) == []  # no heat-map, no hidden temporary file
    monkeypatch.undo()
    assert main(argv) == 0
    assert sorted(p.name for p in out.iterdir()) == ["fig-normalisation.png", "fig.png", "heat.png"]


def test_plot_without_raw_cycles_writes_no_fig3(rec_path, tmp_path, capsys):
    g, out = tmp_path / "g.npz", tmp_path / "figs"
    assert main(["preprocess", str(rec_path), "--out", str(g), "--normalisation", "none"]) == 0
    capsys.readouterr()
    assert main(["plot", str(g), "--out", str(out / "fig.png")]) == 0
    assert "Fig. 3 needs the raw cycles" in capsys.readouterr().out
    assert sorted(p.name for p in out.iterdir()) == ["fig.png"]  # the reserved Fig. 3 is released, not empty


def test_preprocess_reports_and_drops_outliers(rec_path, tmp_path, capsys):
    capsys.readouterr()
    kept = tmp_path / "kept.npz"
    args = ["preprocess", str(rec_path), "--keep-first", "--keep-last"]
    assert main([*args, "--out", str(kept)]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "outlier cycle(s) of 40 (after DTW alignment)" in text and "kept (use --drop-outliers" in text
    g = load_gestures(kept)
    assert g.shape == (40, 200, 4)
    flagged = g.metadata["outliers"]
    assert not flagged["dropped"] and {"0", "39"} <= set(flagged["scores"]) and flagged["threshold"] == 3.5

    dropped = tmp_path / "dropped.npz"
    assert main([*args, "--out", str(dropped), "--drop-outliers", "--outlier-threshold", "5"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "0 (outlier)" in text and "39 (outlier)" in text and "— dropped" in text
    d = load_gestures(dropped)
    bars = d.metadata["outlier_bars"]
    assert 0 in bars and 39 in bars and d.n_cycles == 40 - len(bars)
    assert not set(bars) & set(d.bars.tolist())
    assert d.metadata["outliers"]["dropped"] and d.metadata["outliers"]["threshold"] == 5.0
    reasons = d.metadata["preprocess"]["excluded_bars"]
    assert all(reasons[str(b)] == "outlier" for b in bars)
    assert len(d.metadata["preprocess"]["cycle_means"]) == d.n_cycles  # Fig. 3 still drawable

    skipped = tmp_path / "skipped.npz"
    assert main(["preprocess", str(rec_path), "--out", str(skipped), "--no-outlier-check"]) == 0
    assert "outliers" not in load_gestures(skipped).metadata


def test_preprocess_up_override(rec_path, tmp_path, capsys):
    capsys.readouterr()
    auto, forced = tmp_path / "auto.npz", tmp_path / "forced.npz"
    assert main(["preprocess", str(rec_path), "--out", str(auto)]) == 0
    assert "lab vertical: z (metadata:" in " ".join(capsys.readouterr().out.split())
    assert main(["preprocess", str(rec_path), "--out", str(forced), "--up", "-z"]) == 0  # upside down
    assert "lab vertical: -z (given)" in " ".join(capsys.readouterr().out.split())
    np.testing.assert_allclose(load_gestures(forced).data, -load_gestures(auto).data, atol=1e-9)
    assert main(["preprocess", str(rec_path), "--out", str(forced), "--up", "x"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "warning: the chest's vertical is" in text and "from the given up axis x" in text


def _gesture_json(gestures_path, path):
    from scipy.interpolate import splrep

    from ictus.learn.gesture import GeneralisedGesture

    g = load_gestures(gestures_path)
    period = g.bar_duration
    x = np.r_[g.t, period]
    mean = g.data.mean(axis=0)
    inner = np.linspace(0, period, 16)[1:-1]
    tcks = [splrep(x, np.r_[mean[:, k], mean[0, k]], t=inner, k=3, per=True) for k in range(4)]
    knots = tcks[0][0]
    coefs = np.stack([c[1][: knots.size - 4] for c in tcks], axis=1)
    GeneralisedGesture(knots=knots, coefs=coefs, period=period).save(path)
    return path


def test_plot_heatmap(rec_path, tmp_path, capsys):
    g = tmp_path / "g.npz"
    assert main(["preprocess", str(rec_path), "--out", str(g), "--keep-first"]) == 0
    capsys.readouterr()
    heat = tmp_path / "heat.png"
    assert main(["plot", str(g), "--heatmap", str(heat), "--feature", "jerk"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert heat.stat().st_size > 20_000 and "jerk; outlier bars flagged: 0" in text
    assert not (tmp_path / "g.png").exists()  # no --out: only the heat-map
    gesture = _gesture_json(g, tmp_path / "gesture.json")
    heat2, fig = tmp_path / "dev.png", tmp_path / "fig.png"
    argv = ["plot", str(g), "--heatmap", str(heat2), "--feature", "deviation", "--gesture", str(gesture)]
    assert main([*argv, "--out", str(fig)]) == 0
    assert heat2.stat().st_size > 20_000 and fig.is_file()


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["simulate", "--model", "9", "--out", "{out}"], "model must be one of"),
        (["simulate", "--bars", "2", "--out", "{out}"], "n_bars must be >= 3"),
        (["simulate", "--model", "1", "--meter", "3", "--out", "{out}"], "is a 4/4 pattern but meter=3"),
        (["simulate", "--model", "5/4-1", "--out", "{out}"], "model must be one of"),
        (["preprocess", "{rec}", "--out", "{out}", "--meter", "3"], "is in 4/4 but meter 3 was asked"),
        (["preprocess", "{rec}", "--out", "{out}", "--up", "w"], "up must be one of x, y, z"),
        (["plot", "--subjects", "1,a", "--out", "{png}"], "--subjects must be comma-separated integers"),
        (["plot", "--models", "--out", "{png}", "--heatmap", "{png}"], "it does not go with --models"),
        (["plot", "--subjects", "1", "--model", "9", "--out", "{png}"], "model must be one of"),
        (["simulate", "--param", "wobble=1", "--out", "{out}"], "unknown simulator parameter"),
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
        (["plot", "{rec}", "--heatmap", "{png}", "--feature", "colour"], "feature must be one of speed"),
        (["plot", "{rec}", "--heatmap", "{png}", "--feature", "deviation"], "needs the generalised gesture"),
        (["plot", "{rec}", "--heatmap", "{png}", "--gesture", "{missing}"], "no such file"),
        (["plot", "{rec}", "--heatmap", "{out}"], "must end in .png"),
        (["plot", "{rec}"], "give --out FIG.png and/or --heatmap"),
        (["plot", "{rec}", "--heatmap", "{png}", "--outlier-threshold", "0"], "must be a positive z-score"),
        (
            ["preprocess", "{rec}", "--out", "{out}", "--outlier-threshold", "-1"],
            "must be a positive z-score",
        ),
        (["preprocess", "{rec}", "--out", "{out}", "--drop-outliers", "--no-outlier-check"], "exclude each"),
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
