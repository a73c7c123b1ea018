"""Reading and checking a batch PLAN: every problem with its line, options parsed by the real commands."""

from __future__ import annotations

from pathlib import Path

import pytest
import typer.main

from ictus.batch.plan import PlanError, read_plan
from ictus.cli.batch import APP_REF
from ictus.cli.main import app
from ictus.io.npz import save_recording
from ictus.simulate import simulate

COMMANDS = typer.main.get_command(app).commands


@pytest.fixture(scope="module")
def take(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("takes") / "take.npz"
    save_recording(simulate(model=1, subject=1, n_bars=6, random_state=0).recording, path)
    return path


def plan(folder: Path, text: str, name: str = "plan.csv") -> Path:
    path = folder / name
    path.write_text(text)
    return path


def test_learn_rows_become_jobs_with_absolute_inputs_and_output_slots(tmp_path, take):
    (tmp_path / "take.npz").write_bytes(take.read_bytes())
    path = plan(
        tmp_path, "kind,input,options\nlearn,take.npz,--seed 3 --csv traj.csv\npreprocess,take.npz,\n"
    )
    learn, pre = read_plan(path, commands=COMMANDS, app_ref=APP_REF)
    assert (learn.line, learn.kind, learn.label) == (2, "learn", "take.npz")
    args = learn.spec["args"]
    assert args[0] == str((tmp_path / "take.npz").resolve())
    assert {args[int(i) - 1] for i in learn.spec["outputs"]} == {"--csv", "--out"}
    assert set(learn.spec["outputs"].values()) == {"traj.csv", "gesture.json"}
    assert learn.folder.startswith("learn-") and pre.folder.startswith("preprocess-")


def test_the_key_follows_file_content_and_options_not_the_path(tmp_path, take):
    for name in ("a.npz", "b.npz"):
        (tmp_path / name).write_bytes(take.read_bytes())
    text = "kind,input,options\nlearn,a.npz,--seed 1\nlearn,b.npz,--seed 1\nlearn,a.npz,--seed 2\n"
    a1, b1, a2 = read_plan(plan(tmp_path, text), commands=COMMANDS, app_ref=APP_REF)
    assert a1.key == b1.key != a2.key
    assert b1.duplicate_of == 2 and a2.duplicate_of is None
    (tmp_path / "b.npz").write_bytes(take.read_bytes() + b"\0")  # other bytes, other job
    _, b2, _ = read_plan(plan(tmp_path, text), commands=COMMANDS, app_ref=APP_REF)
    assert b2.key != a1.key


def test_every_problem_is_reported_with_its_line(tmp_path, take):
    (tmp_path / "take.npz").write_bytes(take.read_bytes())
    text = (
        "kind,input,options\n"
        "lern,take.npz,\n"  # 2 unknown kind
        "learn,take.npz,--sed 3\n"  # 3 unknown option (click's own message)
        "learn,missing.npz,\n"  # 4 missing input
        "learn,take.npz,--seed x\n"  # 5 bad value
        "learn,take.npz,--out g.json\n"  # 6 batch owns --out
        'learn,take.npz,"--csv ../t.csv"\n'  # 7 an output outside the job folder
        "conduct,take.npz,--no-video\n"  # 8 conduct without a gesture (until built-in gestures exist)
        "benchmark,take.npz,--seeds 2\n"  # 9 a benchmark takes no input
        'benchmark,,"--seeds 1 --json b.json"\n'  # 10 not per cell
        "learn,take.npz,--seed 1\n"  # 11 fine
    )
    with pytest.raises(PlanError) as info:
        read_plan(plan(tmp_path, text), commands=COMMANDS, app_ref=APP_REF)
    problems = dict(info.value.problems)
    assert set(problems) >= {2, 3, 4, 5, 6, 7, 9, 10}
    assert 11 not in problems
    assert "lern" in problems[2] and "--sed" in problems[3] and "missing.npz" in problems[4]
    assert "--seed" in problems[5] and "--out" in problems[6] and "bare name" in problems[7]
    assert "plan.csv:3:" in str(info.value)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("", "empty"),
        ("kind,input\nlearn,x\n", "lacks column"),
        ("kind,input,options,colour\n", "unknown column"),
        ("kind,input,options\n", "no jobs"),
        ('kind,input,options\nlearn,"x\n', "malformed CSV"),
        ("kind,input,options\nlearn,x,y,z\n", "4 fields"),
    ],
)
def test_malformed_csv(tmp_path, text, match):
    with pytest.raises(PlanError, match=match):
        read_plan(plan(tmp_path, text), commands=COMMANDS, app_ref=APP_REF)


def test_toml_plan_with_lines_of_its_tables(tmp_path, take):
    (tmp_path / "take.npz").write_bytes(take.read_bytes())
    text = (
        "# two jobs\n"
        '[[job]]\nkind = "learn"\ninput = "take.npz"\noptions = ["--seed", "4"]\n\n'
        '[[job]]\nkind = "benchmark"\noptions = "--models 1,2 --subjects 1 --seeds 2 --bars 8"\n\n'
        '[[job]]\nkind = "learn"\ninput = "nope.npz"\n'
    )
    with pytest.raises(PlanError) as info:
        read_plan(plan(tmp_path, text, "plan.toml"), commands=COMMANDS, app_ref=APP_REF)
    assert [line for line, _ in info.value.problems] == [11]
    path = plan(tmp_path, text.replace("nope.npz", "take.npz"), "plan.toml")
    jobs = read_plan(path, commands=COMMANDS, app_ref=APP_REF)
    assert [j.line for j in jobs] == [2] + [7] * 4 + [11]
    assert jobs[2].label == "model 1 subject 1 seed 1"
    with pytest.raises(PlanError, match="malformed TOML"):
        read_plan(plan(tmp_path, "[[job]\n", "bad.toml"), commands=COMMANDS, app_ref=APP_REF)
