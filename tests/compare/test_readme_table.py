"""The README's comparison table is the one rendered from the recorded benchmark JSON, not typed by hand."""

from pathlib import Path

from ictus.compare.summary import load_json, markdown_table

ROOT = Path(__file__).resolve().parents[2]


def test_readme_table_matches_the_recorded_benchmark():
    doc = load_json(ROOT / "benchmarks" / "results" / "benchmark_simulated.json")
    methods = {r["method"] for r in doc["results"]}
    assert {"keypoint", "uniform_spline", "gmr", "dba", "mean"} <= methods
    models = {r["model"] for r in doc["results"]}
    metrics = {r["metric"] for r in doc["results"]}
    # every method × metric × model is in the JSON
    have = {(r["method"], r["metric"], r["model"]) for r in doc["results"]}
    assert len(have) == len(methods) * len(metrics) * len(models)
    assert markdown_table(doc) in (ROOT / "README.md").read_text(encoding="utf-8")
