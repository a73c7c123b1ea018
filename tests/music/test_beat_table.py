"""README's beat table is the one rendered from the recorded benchmark results, and the development set is split
once, with every version of a piece in the same part."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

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


def test_extra_material_is_new_pieces_with_new_seeds_and_only_for_tuning():
    """The extra tuning material never reuses a development-set piece, name or seed (so it cannot hold a check
    piece), every kind of it gets its versions, and it is its own part, never tune or check."""
    _, devset = _bench()
    sys.path.insert(0, str(ROOT))
    try:
        from benchmarks import devset_extra
    finally:
        sys.path.remove(str(ROOT))
    extra = devset_extra.specs()
    names = [name for name, _, _ in extra]
    assert len(set(names)) == len(names) and all(n.startswith("extra:") for n in names)
    dev_seeds = {s["seed"] for s in devset._synth_specs()} | set(range(600, 606)) | set(range(700, 706))
    assert not dev_seeds & {spec["seed"] for _, spec, _ in extra}
    assert {name.split(":")[1].split("-")[0] for name in names} == {k for k, *_ in devset_extra.FAMILIES}
    assert all(len(alts) == 4 and set(alts) <= set(devset.ALTERATIONS) for _, _, alts in extra)
    assert devset_extra.PART not in {"tune", "check"}
    # the second batch: new names and seeds too (from 4000), none of the first batch's or the development set's
    second = devset_extra.specs(devset_extra.PART2)
    names2 = [name for name, _, _ in second]
    assert len(set(names2)) == len(names2) and all(n.startswith("extra2:") for n in names2)
    seeds2 = {spec["seed"] for _, spec, _ in second}
    assert min(seeds2) >= devset_extra.SEED2 == 4000
    assert not seeds2 & (
        dev_seeds | {spec["seed"] for _, spec, _ in extra} | set(range(3600, 3606)) | set(range(3700, 3706))
    )
    assert {name.split(":")[1].split("-")[0] for name in names2} == {k for k, *_ in devset_extra.FAMILIES2}
    assert all(len(alts) == 4 and set(alts) <= set(devset.ALTERATIONS) for _, _, alts in second)
    assert devset_extra.PART2 not in {"tune", "check", devset_extra.PART}
    with pytest.raises(ValueError, match="unknown part"):
        devset_extra.specs("check")


def test_docs_quote_the_recorded_extra_run():
    """docs/beats.md's numbers for the extra tuning material are those of its recorded run."""
    doc = json.loads((ROOT / "benchmarks" / "results" / "bench_beats_extra.json").read_text(encoding="utf-8"))
    e = doc["summary"]["extra"]["ictus"]
    text = " ".join((ROOT / "docs" / "beats.md").read_text(encoding="utf-8").split())
    quoted = (
        f"now F {e['mean_f']:.3f}".replace("0.", ".")
        + f", CMLt {e['mean_cmlt']:.3f}".replace("0.", ".")
        + f", {e['octave_errors']} / {e['versions_with_local_octave_errors']}"
        + f", offset {e['median_offset_ms']:+.1f} ms"
        + f", meter {e['meter_right']:.3f}".replace("0.", ".")
        + f", downbeat F {e['mean_downbeat_f']:.3f}".replace("0.", ".")
    )
    assert quoted in text
    assert doc["summary"]["extra"]["n_versions"] == len(doc["versions"]) == 228


def test_offset_breakdown_separates_vocoded_versions_and_styles():
    sys.path.insert(0, str(ROOT))
    try:
        from benchmarks.devset_scores import offset_breakdown, offset_kind
    finally:
        sys.path.remove(str(ROOT))
    assert offset_kind("synth:strings-24-rubato-71.4/stretch1.25") == "strings/vocoded"
    assert offset_kind("synth:piano-44-rubato-79.2/pitch-3") == "piano/vocoded"
    assert offset_kind("real:gtzan-country/noise10dB") == "real/other"
    assert offset_kind("concat:24-68-3/original") == "concat/other"
    rows = [
        {"name": "synth:piano-44-x/original", "t": {"offsets_ms": [1.0, 2.0, 3.0]}},
        {"name": "synth:piano-44-y/stretch0.8", "t": {"offsets_ms": [-30.0, -40.0]}},
        {"name": "synth:strings-34-x/lowpass2k", "t": {"offsets_ms": [20.0, 30.0]}},
        {"name": "synth:strings-34-x/level-20dB", "t": {"offsets_ms": []}},
    ]
    # the median of all these beats is +2 ms; by kind they are early and late
    assert offset_breakdown(rows, "t") == {"piano/other": 2.0, "piano/vocoded": -35.0, "strings/other": 25.0}


def test_recorded_offset_breakdown_is_computed_from_the_recorded_versions():
    bench_beats, _ = _bench()
    sys.path.insert(0, str(ROOT))
    try:
        from benchmarks.devset_scores import offset_breakdown
    finally:
        sys.path.remove(str(ROOT))
    result = json.loads((ROOT / "benchmarks" / "results" / "bench_beats.json").read_text(encoding="utf-8"))
    for part, summary in result["devset"]["summary"].items():
        rows = [r for r in result["devset"]["versions"] if r["part"] == part]
        for tracker in ("ictus", *bench_beats.PEERS):
            assert summary[tracker]["median_offset_ms_by_kind"] == offset_breakdown(rows, tracker)
    assert all("truth_bpm" in r for r in result["devset"]["versions"])
