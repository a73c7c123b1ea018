"""Merge the JSONs of several bad-input sweep runs (different seeds) into one result file.

    python -m benchmarks.merge_sweeps /tmp/sweep_0.json /tmp/sweep_1.json   # → benchmarks/results/bad_input_sweep.json

Counts add up; the load average spans all runs; wall and CPU seconds add up; the findings, long runs and slowest
cases are pooled (the slowest kept per run).
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

from benchmarks.bad_input_sweep import BAD, RESULTS

COUNTS = ("cli_cases", "api_cases", *BAD)


def merge(paths: list[Path]) -> dict:
    docs = [json.loads(p.read_text()) for p in paths]
    out: dict = {k: sum(d[k] for d in docs) for k in COUNTS}
    per: Counter = Counter()
    for d in docs:
        per.update(d["per_command"])
    out["per_command"] = dict(sorted(per.items()))
    out["inputs_changed"] = sorted({c for d in docs for c in d["inputs_changed"]})
    out["timeout_s"] = max(d["timeout_s"] for d in docs)
    out["rerun_timeout_s"] = max(d["rerun_timeout_s"] for d in docs)
    out["long_runs"] = [r for d in docs for r in d["long_runs"]]
    out["case_seconds"] = {
        "wall_max": max(d["case_seconds"]["wall_max"] for d in docs),
        "wall_total": round(sum(d["case_seconds"]["wall_total"] for d in docs), 1),
        "cpu_max": max(d["case_seconds"]["cpu_max"] for d in docs),
        "cpu_total": round(sum(d["case_seconds"]["cpu_total"] for d in docs), 1),
    }
    out["slowest_cases"] = sorted((c for d in docs for c in d["slowest_cases"]), key=lambda c: -c["wall"])[
        :10
    ]
    out["seconds"] = round(sum(d["seconds"] for d in docs), 1)
    out["seconds_each"] = [d["seconds"] for d in docs]
    out["parent_cpu_seconds"] = round(sum(d["parent_cpu_seconds"] for d in docs), 1)
    out["parallel"] = max(d["parallel"] for d in docs)
    loads = [d["load_average_1min"] for d in docs]
    out["load_average_1min"] = {
        "min": min(x["min"] for x in loads),
        "mean": round(sum(x["mean"] for x in loads) / len(loads), 2),
        "max": max(x["max"] for x in loads),
    }
    out["seeds"] = [d["seed"] for d in docs]
    out["machine"] = docs[0].get("machine")
    out["note"] = (
        "runs one after the other on the 2-core development machine; load_average_1min says how busy it was"
    )
    out["commits"] = sorted({(d.get("machine") or {}).get("commit") or "unknown" for d in docs})
    out["findings"] = [f for d in docs for f in d["findings"]][:100]
    return out


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="the JSON each `bad_input_sweep --out` wrote")
    runs = parser.parse_args().runs
    absent = [str(p) for p in runs if not p.is_file()]
    if absent:
        parser.error(f"no such sweep result: {', '.join(absent)}")
    result = merge(runs)
    RESULTS.write_text(json.dumps(result, indent=1) + "\n")
    print(
        json.dumps(
            {k: result[k] for k in (*COUNTS, "inputs_changed", "seconds", "load_average_1min")}, indent=1
        )
    )
