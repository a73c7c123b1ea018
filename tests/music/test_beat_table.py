"""README's beat table is the one rendered from the recorded benchmark results, and the development set is split
once, with every version of a piece in the same part."""

from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _bench():
    sys.path.insert(0, str(ROOT))
    try:
        from benchmarks import bench_beats, devset
    finally:
        sys.path.remove(str(ROOT))
    return bench_beats, devset


def test_readme_beat_table_is_rendered_from_the_results():
    bench_beats, _ = _bench()
    result = json.loads((ROOT / "benchmarks" / "results" / "bench_beats.json").read_text(encoding="utf-8"))
    assert {"tune", "check"} <= set(result["devset"]["summary"])
    table = bench_beats.readme_table(result)
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    block = readme[readme.index(bench_beats.README_START) : readme.index(bench_beats.README_END)]
    assert table in block


def test_split_is_stratified_and_deterministic():
    _, devset = _bench()
    bases = [f"synth:{s}-{m}-law-{k}" for s in ("piano", "strings") for m in ("34", "68") for k in range(3)]
    bases += ["real:a", "real:b", "concat:x", "concat:y"]
    split = devset.split_of(bases)
    assert split == devset.split_of(list(reversed(bases)))
    for group in {devset._group(b) for b in bases}:
        parts = [split[b] for b in bases if devset._group(b) == group]
        assert "tune" in parts and "check" in parts
