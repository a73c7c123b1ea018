"""The README's live-conducting numbers are the ones recorded in benchmarks/results (bench_live_pointer for the
default tracker, bench_live, bench_live_10min)."""

import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _readme() -> str:
    return " ".join((ROOT / "README.md").read_text(encoding="utf-8").split())


def test_live_accuracy_and_cost_claims_match_the_recorded_benchmark():
    # the README's table is the default tracker's (the beat pointer, bench_live_pointer); the 30 s paced run is
    # bench_live's
    res = json.loads((ROOT / "benchmarks" / "results" / "bench_live_pointer.json").read_text())
    readme = _readme()
    gtzan = next(r for r in res["accuracy"] if r["case"].startswith("GTZAN") and r["method"] == "pointer")
    assert (
        f"F {gtzan['f_measure']:.3f}, CMLt {gtzan['cmlt']:.3f}, AMLt {gtzan['amlt']:.3f}, "
        f"lock after {gtzan['lock_beats']} beats, goal error median {gtzan['goal_error_ms_median']:.1f} ms"
    ) in readme
    overall = next(g for g in res["devset"]["summary"] if g["group"] == "all")
    n_pass = round(overall["share_f85_cmlt75"] * overall["n"])
    assert (
        f"mean F {overall['f_mean']:.3f}, CMLt {overall['cmlt_mean']:.3f}; {n_pass} of {overall['n']} at F ≥ .85"
    ) in readme
    c = res["cost"]
    assert (
        f"{c['x_real_time_cpu']:.0f}× real time by CPU time, {c['x_real_time']:.0f}× by the wall clock; "
        f"per block CPU p99 {c['cpu_block_ms_p99']:.2f} ms, wall p99 {c['block_ms_p99']:.1f} ms"
    ) in readme
    paced = json.loads((ROOT / "benchmarks" / "results" / "bench_live.json").read_text())["realtime"]
    assert f"latency p99 {paced['latency_ms_p99']:.1f} ms" in readme


def test_ten_minute_claim_matches_the_recorded_run():
    r = json.loads((ROOT / "benchmarks" / "results" / "bench_live_10min.json").read_text())
    readme = _readme()
    rep = r["report"]
    assert f"{rep['audio_s']:.1f} s in {rep['wall_s']:.1f} s" in readme
    assert (
        f"resident memory {r['rss_mib_after_30s']:.1f} → {r['rss_mib_last_while_playing']:.1f} MiB over the piece "
        f"(peak {r['peak_rss_mib']:.1f} MiB)"
    ) in readme
    assert f"latency p99 {rep['latency_ms_p99']:.1f} ms" in readme


def test_score_tracker_claim_matches_the_recorded_run():
    res = json.loads((ROOT / "benchmarks" / "results" / "bench_live.json").read_text())
    gtzan = next(r for r in res["accuracy"] if r["case"].startswith("GTZAN") and r["method"] == "score")
    assert (
        f"the score tracker there: F {gtzan['f_measure']:.3f}, CMLt {gtzan['cmlt']:.3f}, lock after "
        f"{gtzan['lock_beats']} beats"
    ) in _readme()
