"""`ictus batch` and `ictus benchmark --workers`: bad input refused before anything is written; same results."""

from __future__ import annotations

import json

import pytest

from ictus.cli.main import main
from ictus.io.npz import save_recording
from ictus.simulate import simulate


@pytest.fixture
def folder(tmp_path):
    save_recording(simulate(model=1, subject=1, n_bars=6, random_state=0).recording, tmp_path / "take.npz")
    return tmp_path


@pytest.mark.parametrize(
    ("plan", "match"),
    [
        ("kind,input\nlearn,take.npz\n", "lacks column"),  # malformed PLAN
        ("kind,input,options\nsing,take.npz,\n", "kind 'sing'"),  # unknown kind
        ("kind,input,options\nlearn,take.npz,--colour red\n", "--colour"),  # unknown option
        ("kind,input,options\nlearn,gone.npz,\n", "gone.npz: no such file"),  # missing input
    ],
)
def test_bad_plans_exit_2_and_write_nothing(folder, capsys, plan, match):
    (folder / "plan.csv").write_text(plan)
    assert main(["batch", str(folder / "plan.csv"), "--out", str(folder / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and match in err
    assert ("plan.csv:2" in err) or ("plan.csv:1" in err)
    assert not (folder / "out").exists()


def test_bad_arguments_exit_2_and_write_nothing(folder, capsys):
    (folder / "plan.csv").write_text("kind,input,options\nlearn,take.npz,\n")
    plan, out = str(folder / "plan.csv"), str(folder / "out")
    assert main(["batch", str(folder / "none.csv"), "--out", out]) == 2
    assert main(["batch", plan, "--out", out, "--workers", "0"]) == 2
    assert main(["batch", plan, "--out", out, "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"]) == 2
    assert main(["batch", plan, "--out", out, "--scheduler", "localhost"]) == 2
    assert main(["batch", plan, "--out", str(folder / "take.npz")]) == 2  # --out is a file
    start = capsys.readouterr()
    assert (
        main(["batch", plan, "--out", out, "--scheduler", "tcp://127.0.0.1:9", "--connect-timeout", "0.5"])
        == 2
    )
    err = capsys.readouterr().err
    errors = [line for line in err.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and "no Dask scheduler answered" in errors[0], start
    assert not (folder / "out").exists()


@pytest.mark.slow
def test_benchmark_on_two_workers_equals_the_serial_json_except_timing(tmp_path):
    args = ["benchmark", "--models", "1", "--subjects", "1", "--seeds", "3", "--bars", "8"]
    args += ["--methods", "keypoint,mean,gmr"]
    assert main([*args, "--json", str(tmp_path / "serial.json")]) == 0
    assert main([*args, "--workers", "2", "--json", str(tmp_path / "dask.json")]) == 0

    def without_timing(name: str) -> str:
        doc = json.loads((tmp_path / name).read_text())
        doc["results"] = [r for r in doc["results"] if r["metric"] != "fit_seconds"]
        return json.dumps(doc, indent=1)

    assert without_timing("serial.json") == without_timing("dask.json")
    timing = [
        r for r in json.loads((tmp_path / "dask.json").read_text())["results"] if r["metric"] == "fit_seconds"
    ]
    assert len(timing) == 3 and all(r["n"] == 3 for r in timing)
