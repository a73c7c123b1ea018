"""README speed claims are the ones in benchmarks/results (the sentence is rendered from the recorded JSON)."""

import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_baum_welch_speed_claim_matches_the_recorded_benchmark():
    d = json.loads((ROOT / "benchmarks" / "results" / "learn.json").read_text())["baum_welch"]
    readme = " ".join((ROOT / "README.md").read_text(encoding="utf-8").split())
    ratio = d["hmmlearn_10_iter_s"] / d["numpy_10_iter_s"]
    claim = (
        f"is {ratio:.1f}× faster here (10 Baum–Welch iterations, 10 states: {d['numpy_10_iter_s']:.3f} s against "
        f"hmmlearn's {d['hmmlearn_10_iter_s']:.3f} s"
    )
    assert claim in readme
    assert "about 3× faster" not in readme
