"""README speed claims are the ones in benchmarks/results (each sentence is rendered from the recorded JSON)."""

import json
from pathlib import Path

import pytest
from benchmarks import readme_claims

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


@pytest.mark.parametrize("name", sorted(readme_claims.CLAIMS))
def test_every_speed_claim_is_the_one_rendered_from_its_results_file(name):
    assert readme_claims.missing(README).get(name) is None, readme_claims.missing(README)[name]


def test_baum_welch_speed_claim_matches_the_recorded_benchmark():
    d = json.loads((ROOT / "benchmarks" / "results" / "learn.json").read_text())["baum_welch"]
    readme = " ".join(README.split())
    ratio = d["hmmlearn_10_iter_s"] / d["numpy_10_iter_s"]
    claim = (
        f"is {ratio:.1f}× faster here (10 Baum–Welch iterations, 10 states: {d['numpy_10_iter_s']:.3f} s against "
        f"hmmlearn's {d['hmmlearn_10_iter_s']:.3f} s"
    )
    assert claim in readme
    assert "about 3× faster" not in readme


def test_gmr_and_dba_fit_times_follow_the_benchmark_json(tmp_path, monkeypatch):
    # the claim moves with the results file: a doubled GMR fit time halves the ratio the README must state
    doc = json.loads((ROOT / "benchmarks" / "results" / "benchmark_simulated.json").read_text())
    before = readme_claims.fit_times()[0]
    for r in doc["results"]:
        if r["method"] == "gmr" and r["metric"] == "fit_seconds":
            r["mean"] *= 2
    (tmp_path / "benchmark_simulated.json").write_text(json.dumps(doc))
    monkeypatch.setattr(readme_claims, "RESULTS", tmp_path)
    after = readme_claims.fit_times()[0]
    assert after != before and after not in " ".join(README.split())
    gmr_before, rest_before = before.split(" as long as GMR")
    gmr_after, rest_after = after.split(" as long as GMR")
    assert gmr_after != gmr_before and rest_after == rest_before  # only the GMR ratios moved
