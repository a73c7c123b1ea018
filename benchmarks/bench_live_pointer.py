"""The beat-pointer phase tracker (``--method pointer``, :mod:`ictus.music.beat_pointer`), measured as
``bench_live`` measures the default: the same cases (real clips, the synthesised tune and check cases), both parts
of the beat development set (``benchmarks/devset.py``), and the cost of a long replay at 44.1 kHz.

The pointer's constants were chosen on tune material only (the development set's tune part, tuning-only pieces
with other seeds, and ``bench_live``'s tune cases); every full run is a look at the check part (counted in
docs/beats.md). ``--cost-only`` re-measures the replay's cost and keeps the other rows (no look);
``--keep-check`` re-measures everything but the check part, whose rows are kept from the previous run and marked
(``from_previous_run``: measured on the tracker as it was then; no look).
``python -m benchmarks.bench_live_pointer`` writes ``benchmarks/results/bench_live_pointer.json`` and ``.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"
sys.path.insert(0, str(Path(__file__).resolve().parent))


def main(argv: list[str] | None = None) -> dict:
    import bench_live as bl

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=10.0, help="length of the replayed piece")
    parser.add_argument(
        "--cost-only",
        action="store_true",
        help="re-measure the replay's cost, keep the accuracy and devset rows",
    )
    parser.add_argument(
        "--keep-check",
        action="store_true",
        help="re-measure the cases, the tune part and the cost, keep the check part's rows (no look)",
    )
    args = parser.parse_args(argv)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    res: dict = {"benchmark": "bench_live_pointer", "machine": f"{platform.machine()}, {os.cpu_count()} cores, "
                 f"Python {platform.python_version()}, load average {load:.1f} at the start (shared with other jobs)"}  # fmt: skip
    wall0, cpu0 = time.perf_counter(), time.process_time()
    if args.cost_only:
        prev = json.loads((RESULTS / "bench_live_pointer.json").read_text())
        res.update({k: prev[k] for k in ("accuracy", "devset", "devset_tune")})
        res["accuracy_run"] = prev.get("accuracy_run", {"machine": prev["machine"], **prev["run"]})
    else:
        res["accuracy"] = bl.accuracy(methods=("pointer",))
        if args.keep_check:
            prev = json.loads((RESULTS / "bench_live_pointer.json").read_text())
            res["devset"] = {**prev["devset"], "from_previous_run": True}
        for key, part in (("devset", "check"), ("devset_tune", "tune")):
            if key in res:
                continue
            rows = bl.devset_rows(part, method="pointer")
            res[key] = {"part": part, "rows": rows, "summary": bl.devset_summary(rows)}
    res["cost"] = bl.cost(args.minutes, method="pointer")
    res["run"] = {"wall_s": time.perf_counter() - wall0, "cpu_s": time.process_time() - cpu0}
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "bench_live_pointer.json").write_text(json.dumps(res, indent=1, default=float) + "\n")
    md = bl._markdown(res).replace("# bench_live", "# bench_live_pointer (the beat-pointer tracker)", 1)
    md = md.replace("), score tracker", "), beat-pointer tracker")
    if "accuracy_run" in res:
        a = res["accuracy_run"]
        md += (f"\nAccuracy and development-set rows from the previous run ({a['machine']}; {a['wall_s']:.0f} s wall, "
               f"{a['cpu_s']:.0f} s CPU); this run re-measured the cost only.\n")  # fmt: skip
    if res["devset"].get("from_previous_run"):
        md += ("\nThe check part's rows are from an earlier run, on the tracker before its level check (held out: "
               "not re-run).\n")  # fmt: skip
    md += f"\nWhole run: {res['run']['wall_s']:.0f} s wall, {res['run']['cpu_s']:.0f} s CPU.\n"
    (RESULTS / "bench_live_pointer.md").write_text(md)
    return res


if __name__ == "__main__":
    main()
