import json

import pytest

from ictus.cli.main import main
from ictus.conduct.demo import run_demo


@pytest.mark.slow
def test_demo_writes_every_stage(tmp_path):
    summary = run_demo(tmp_path / "demo", n_bars=8, music_seconds=20.0, video=False, html=True)
    out = tmp_path / "demo"
    for model in range(1, 6):
        for name in ("recording.npz", "gestures.npz", "gestures.png", "gesture.json", "truth.csv"):
            assert (out / f"model{model}" / name).is_file()
        assert len(list((out / f"model{model}" / "report").glob("fig*.png"))) == 5
        assert summary.models[model]["shape"] == [6, 200, 4]
        # the learned gesture is close to the simulator's truth (the templates span ~0.4 m)
        assert summary.models[model]["position_rmse_vs_truth_m"] < 0.03
    assert (out / "fig10_montage.png").is_file()
    assert (out / "music" / "conduct" / "trajectory.csv").is_file()
    assert not (out / "music" / "conduct" / "conduct.mp4").exists()
    assert len(list((out / "music" / "player").glob("trajectory-*.json"))) == 5
    assert summary.music["f_measure"] > 0.9
    assert summary.music["max_goal_point_error_mm"] < 1.0
    saved = json.loads((out / "summary.json").read_text())
    assert saved["music"]["beats_true"] == summary.music["beats_true"]


def test_demo_cli_rejects_bad_parameters(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path / "d"), "--bars", "2", "--no-video"]) == 2
    err = capsys.readouterr().err
    assert "error:" in err
    assert not (tmp_path / "d" / "summary.json").exists()
