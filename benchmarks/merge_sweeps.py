"""Merge the JSONs of several bad-input sweep runs (different seeds, run side by side) into one result file.

python -m benchmarks.merge_sweeps /tmp/sweep_0.json /tmp/sweep_1.json   # → benchmarks/results/bad_input_sweep.json
"""

from __future__ import annotations

import json
import sys
from collections import Counter
from pathlib import Path

from benchmarks.bad_input_sweep import RESULTS

COUNTS = (
    "cli_cases",
    "api_cases",
    "tracebacks",
    "partial_outputs",
    "hangs",
    "escapes",
    "unexpected_exit_codes",
)


def merge(paths: list[Path]) -> dict:
    docs = [json.loads(p.read_text()) for p in paths]
    out: dict = {k: sum(d[k] for d in docs) for k in COUNTS}
    per: Counter = Counter()
    for d in docs:
        per.update(d["per_command"])
    out["per_command"] = dict(sorted(per.items()))
    out["inputs_changed"] = sorted({c for d in docs for c in d["inputs_changed"]})
    out["seeds"] = [d["seed"] for d in docs]
    out["seconds_each"] = [d["seconds"] for d in docs]
    out["machine"] = docs[0].get("machine")
    out["note"] = "runs side by side on the 2-core development machine while other jobs ran"
    out["findings"] = [f for d in docs for f in d["findings"]][:100]
    return out


if __name__ == "__main__":
    result = merge([Path(p) for p in sys.argv[1:]])
    RESULTS.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps({k: result[k] for k in (*COUNTS, "inputs_changed")}, indent=1))
