"""`ictus learn` on a simulated take and on gestures: JSON, CSV, report, errors."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from ictus.cli.main import main
from ictus.learn.gesture import GeneralisedGesture


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    from ictus.io.npz import save_gestures, save_recording
    from ictus.preprocess import preprocess
    from ictus.simulate import simulate

    root = tmp_path_factory.mktemp("learn")
    sim = simulate(model=1, subject=2, n_bars=8, random_state=2)
    rec = save_recording(sim.recording, root / "rec.npz")
    ges = save_gestures(preprocess(sim.recording), root / "gestures.npz")
    return root, rec, ges


def test_learn_from_a_recording_writes_gesture_and_csv(files, capsys):
    root, rec, _ = files
    out, traj = root / "g.json", root / "traj.csv"
    code = main(["learn", str(rec), "--out", str(out), "--csv", str(traj), "--seed", "3"])
    assert code == 0
    assert "learned" in capsys.readouterr().out
    g = GeneralisedGesture.load(out)
    assert g.periodic and g.method == "keypoint"
    np.testing.assert_allclose(g.evaluate(0.0), g.evaluate(g.period - 1e-9), atol=1e-5)
    with traj.open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t", "pos_x", "pos_y", "vel_x", "vel_y"]
    assert len(rows) == 1 + 200  # one 2 s bar at 100 Hz
    values = np.array(rows[1:], dtype=float)
    np.testing.assert_allclose(values[:, 1:3], g.position(values[:, 0]), atol=1e-8)
    np.testing.assert_allclose(values[:, 3:5], g.velocity(values[:, 0]), atol=1e-8)


@pytest.mark.slow
def test_learn_report_has_the_five_figures(files):
    root, _, ges = files
    report = root / "report"
    assert main(["learn", str(ges), "--out", str(root / "gr.json"), "--report", str(report)]) == 0
    assert sorted(p.name for p in report.glob("fig*.png")) == [
        "fig5_dpgmm.png",
        "fig6_hmm_keypoints.png",
        "fig7_dtw.png",
        "fig8_spline.png",
        "fig9_generalised.png",
    ]


def test_learn_from_gestures_with_forced_states(files):
    root, _, ges = files
    out = root / "g4.json"
    args = ["learn", str(ges), "--out", str(out), "--states", "4", "--velocity", "derivative", "--retime"]
    assert main(args) == 0
    g = GeneralisedGesture.load(out)
    assert g.keypoint_times.size == 3 and g.velocity_source == "derivative"
    assert g.metadata["params"]["retime"] is True and g.metadata["params"]["n_states"] == 4


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--out", "{root}/g.txt"], "must end in .json"),
        (["--out", "{root}/g.json", "--csv", "{root}/t.txt"], "must end in .csv"),
        (["--out", "{root}/g.json", "--velocity", "guess"], "velocity_source"),
        (["--out", "{root}/g.json", "--states", "1"], "n_states"),
        # was an OverflowError traceback (found by the bad-input sweep)
        (["--out", "{root}/g.json", "--dtw-window", "1e20"], "is longer than the bar (2 s)"),
    ],
)
def test_learn_errors(files, capsys, args, message):
    root, _, ges = files
    before = {p.name: p.stat().st_mtime_ns for p in root.iterdir()}
    code = main(["learn", str(ges), *[a.format(root=root) for a in args]])
    assert code == 2
    assert message in capsys.readouterr().err
    assert {p.name: p.stat().st_mtime_ns for p in root.iterdir()} == before  # nothing written or replaced


def test_learn_refuses_to_overwrite_its_input(files, capsys):
    root, _, _ = files
    src = root / "input.json"
    src.write_text("{}")
    assert main(["learn", str(src), "--out", str(src)]) == 2
    assert "also an input" in capsys.readouterr().err
    assert src.read_text() == "{}"


def test_learn_missing_file(files, capsys):
    root, _, _ = files
    assert main(["learn", str(root / "nope.npz"), "--out", str(root / "x.json")]) == 2
    assert "no such file" in capsys.readouterr().err
