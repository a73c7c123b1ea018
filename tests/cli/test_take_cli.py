"""One step from a raw take: `ictus learn TAKE` and `ictus preprocess` on the real .mat, BVH and edited C3D files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ictus.cli.main import main
from ictus.io.npz import load_gestures


@pytest.fixture(scope="module")
def mat(shared_data):
    return shared_data / "mocap_toolbox" / "mcdemo_dance2_walk2.mat"


def _run(capsys, *args):
    capsys.readouterr()
    code = main([str(a) for a in args])
    return code, capsys.readouterr()


@pytest.mark.slow
def test_learn_a_gesture_from_the_dance_in_one_call(capsys, mat, tmp_path):
    out = tmp_path / "dance.json"
    code, cap = _run(
        capsys, "learn", mat, "--take", "dance2", "--hand", "Finger_R", "--bpm", "auto", "--out", out
    )
    assert code == 0, cap.err
    assert "tempo from the motion:" in cap.out and "beat: the hand's speed repeats at" in cap.out
    assert "consistency: the mean cycle explains" in cap.out and "learned" in cap.out
    doc = json.loads(out.read_text())
    assert doc["gesture"]["period"] > 0.5


def test_bvh_joint_as_hand(capsys, shared_data, tmp_path):
    bvh = shared_data / "mocap_bvh" / "test_mocapbank.bvh"
    out = tmp_path / "g.npz"
    code, cap = _run(
        capsys, "preprocess", bvh, "--hand", "RightWrist", "--bpm", "100", "--keep-first", "--out", out
    )
    assert code == 0, cap.err
    g = load_gestures(out)
    assert g.metadata["hand_markers"] == ["RightWrist"] and g.metadata["format"] == "bvh"
    assert g.metadata["chest_markers"] == ["LeftShoulder", "RightShoulder", "Chest", "Chest2"]
    assert "too few for robust z-scores" in cap.out  # 5 cycles: no z-scores


def test_c3d_declaring_the_wrong_sign_reads_right_way_up(capsys, mat, tmp_path):
    import ezc3d

    from ictus.io.c3d import write_c3d
    from ictus.io.readers import read_take

    dance = read_take(mat, take="dance2")
    path = write_c3d(dance, tmp_path / "dance.c3d")
    c3d = ezc3d.c3d(str(path))
    c3d.add_parameter("POINT", "X_SCREEN", ["+X"])
    c3d.add_parameter("POINT", "Y_SCREEN", ["-Z"])
    c3d.write(str(path))
    common = ["--hand", "Finger_R", "--bpm", "115", "--no-outlier-check"]
    code, cap = _run(capsys, "preprocess", path, *common, "--out", tmp_path / "auto.npz")
    assert code == 0, cap.err
    said = [ln for ln in cap.out.splitlines() if "lab vertical:" in ln]
    assert len(said) == 1 and "declared -z (C3D POINT:Y_SCREEN), but head" in said[0] and "using z" in said[0]
    code, cap = _run(capsys, "preprocess", path, *common, "--up", "z", "--out", tmp_path / "forced.npz")
    assert code == 0 and "lab vertical: z, given with --up" in cap.out
    a, b = load_gestures(tmp_path / "auto.npz"), load_gestures(tmp_path / "forced.npz")
    np.testing.assert_allclose(a.data, b.data, atol=1e-9)  # the same gesture, not turned by 180°


def test_a_short_recording_gets_the_same_refusal_as_a_short_take(capsys, tmp_path):
    # preprocess_take refuses "too few bars" from the take's length (--bpm) and from the recording's beats
    # through one local function: the same message both ways
    rec, out = tmp_path / "short.npz", tmp_path / "g.npz"
    assert main(["simulate", "--bars", "3", "--out", str(rec)]) == 0
    code, cap = _run(capsys, "preprocess", rec, "--out", out)
    assert code == 2 and not out.exists()
    line = cap.err.strip()
    assert "only 1 of 3 bars are usable, need at least 3 (3 whole bars of 4 beats in the take)" in line
    assert "--keep-first and --keep-last would keep the warm-up/cool-down bar(s) and reach 3" in line


def test_short_take_suggests_keeping_the_end_bars(capsys, mat, tmp_path):
    out = tmp_path / "g.npz"
    code, cap = _run(
        capsys, "preprocess", mat, "--take", "walk2", "--hand", "Finger_R", "--bpm", "120", "--out", out
    )
    assert code == 2 and not out.exists()
    line = cap.err.strip()
    assert "only 1 of 3 bars are usable, need at least 3" in line and "--keep-first and --keep-last" in line
    code, cap = _run(capsys, "preprocess", mat, "--take", "walk2", "--hand", "Finger_R", "--bpm", "120",
                     "--keep-first", "--keep-last", "--out", out)  # fmt: skip
    assert code == 0, cap.err


def test_learn_refuses_preprocessing_options_for_gestures(capsys, tmp_path):
    rec = tmp_path / "rec.npz"
    assert main(["simulate", "--out", str(rec), "--bars", "12"]) == 0
    g = tmp_path / "g.npz"
    assert main(["preprocess", str(rec), "--out", str(g)]) == 0
    code, cap = _run(capsys, "learn", g, "--bpm", "100", "--out", tmp_path / "x.json")
    assert code == 2 and "already holds gestures; --bpm applies to a take" in cap.err


def test_a_wrong_tempo_is_called_out(capsys, tmp_path):
    from ictus.io.npz import save_recording
    from ictus.simulate import simulate

    rec = save_recording(
        simulate(model=1, n_bars=24, tempo_bpm=100, random_state=0).recording, tmp_path / "r.npz"
    )
    code, cap = _run(capsys, "preprocess", rec, "--bpm", "120", "--out", tmp_path / "g.npz")
    assert code == 0
    assert (
        "warning:" in cap.out
        and "the motion repeats best every 2.4" in cap.out
        and "(100 BPM at 4" in cap.out
    )
    code, cap = _run(capsys, "preprocess", rec, "--bpm", "auto", "--out", tmp_path / "a.npz")
    assert (
        code == 0
        and "warning" not in cap.out
        and "tempo from the motion: 100.0 BPM, 4 beats per bar" in cap.out
    )


def test_info_lists_takes_and_helps_pick_markers(capsys, mat, shared_data):
    code, cap = _run(capsys, "info", mat)
    assert code == 0 and "2 recordings (pick one with --take NAME)" in cap.out
    assert "dance2 (1500 frames, 28 markers, 60 Hz)" in cap.out and "walk2 (401 frames" in cap.out
    code, cap = _run(capsys, "info", mat, "--take", "dance2")
    assert code == 0
    assert "hand-like:    Finger_R" in cap.out and "chest-like:   Shoulder_L, Shoulder_R, Sternum" in cap.out
    assert "body check:   z, declared z" in cap.out
    row = next(ln for ln in cap.out.splitlines() if ln.strip().startswith("Head_FL"))
    assert row.split()[-6:-3] == ["0.15", "0.30", "1.57"]  # mean x, y, z in metres
    code, cap = _run(capsys, "info", shared_data / "mocap_bvh" / "test_freebvh.bvh")
    assert code == 0 and "BVH does not state its unit" in cap.out and "RightHand" in cap.out
    code, cap = _run(capsys, "info", shared_data / "mocap_bvh" / "test_freebvh.bvh", "--take", "x")
    assert code == 2 and "--take picks one recording of a MoCap Toolbox .mat file" in cap.err


@pytest.mark.parametrize("bpm", ["inf", "nan", "0", "-120", "1e300"])
def test_a_tempo_that_is_not_a_metronome_is_refused_before_anything_is_read(capsys, mat, tmp_path, bpm):
    # `--bpm inf` divided by a zero bar length (ZeroDivisionError traceback; bad-input sweep, seed 2)
    out = tmp_path / "g.npz"
    code, cap = _run(
        capsys, "preprocess", mat, "--take", "dance2", "--hand", "Finger_R", "--bpm", bpm, "--out", out
    )
    assert code == 2
    assert cap.err.startswith("error: --bpm") and cap.err.count("\n") == 1
    assert not out.exists()
