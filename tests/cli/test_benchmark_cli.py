"""`ictus benchmark`: a tiny smoke run, re-rendering from JSON, and bad input."""

from __future__ import annotations

import json

from ictus.cli.main import main
from ictus.metrics import METRICS


def test_tiny_benchmark_writes_json_markdown_and_report(tmp_path, capsys):
    out = tmp_path / "b.json"
    md = tmp_path / "s.md"
    code = main(
        [
            "benchmark",
            "--models",
            "1",
            "--seeds",
            "1",
            "--bars",
            "8",
            "--json",
            str(out),
            "--markdown",
            str(md),
            "--report",
            str(tmp_path / "rep"),
        ]
    )
    assert code == 0
    doc = json.loads(out.read_text())
    from ictus.compare.run import METHODS

    assert {r["method"] for r in doc["results"]} == set(METHODS)
    assert doc["config"]["default_method"] == "keypoint"
    assert {"paper", "hsmm", "promp", "rhythmic_dmp"} <= set(METHODS)
    assert {r["metric"] for r in doc["results"]} == set(METRICS)
    assert "| keypoint |" in md.read_text()
    assert (tmp_path / "rep" / "fig11_model1.png").is_file()
    assert "shape RMSE" in capsys.readouterr().out
    # the markdown re-rendered from the JSON is the same table
    md2 = tmp_path / "s2.md"
    assert main(["benchmark", "--from-json", str(out), "--markdown", str(md2)]) == 0
    assert md2.read_text() == md.read_text()


def test_bad_arguments_exit_2(tmp_path, capsys):
    assert main(["benchmark", "--models", "9", "--seeds", "1"]) == 2
    assert "models" in capsys.readouterr().err
    assert main(["benchmark", "--models", "one"]) == 2
    assert main(["benchmark", "--methods", "keypoint,spline", "--seeds", "1", "--models", "1"]) == 2
    assert main(["benchmark", "--from-json", str(tmp_path / "missing.json")]) == 2
    doc = tmp_path / "b.json"
    doc.write_text("{}")
    assert main(["benchmark", "--from-json", str(doc), "--markdown", str(doc)]) == 2
    assert "also an input" in capsys.readouterr().err
