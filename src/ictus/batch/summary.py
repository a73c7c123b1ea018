"""The batch summary table: ``summary.parquet`` (pyarrow) and ``summary.csv``, one row per job of the PLAN.

Also the per-row JSON of a benchmark row whose cells are all done, the same document ``ictus benchmark --json``
writes for those settings.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

#: column → arrow type name, in order; the metric columns are :data:`ictus.batch.kinds.METRICS`
COLUMNS = {
    "line": "int64",
    "kind": "string",
    "input": "string",
    "options": "string",
    "gesture": "string",
    "reference": "string",
    "job": "string",
    "status": "string",
    "error": "string",
    "seconds": "float64",
    "cpu_seconds": "float64",
    "worker": "string",
    "attempts": "int64",
    "folder": "string",
    "fit_seconds": "float64",
    "n_cycles": "int64",
    "n_states": "int64",
    "consistency": "float64",
    "meter": "int64",
    "n_beats": "int64",
    "tempo_bpm": "float64",
    "f_measure": "float64",
    "shape_rmse": "float64",
    "goal_point_error": "float64",
}
SUMMARY_CSV = "summary.csv"
SUMMARY_PARQUET = "summary.parquet"


def flat_rows(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rows with their metrics as columns, typed as :data:`COLUMNS` says (missing → ``None``)."""
    out = []
    for row in rows:
        flat = {**{k: v for k, v in row.items() if k != "metrics"}, **row.get("metrics", {})}
        typed = {}
        for name, kind in COLUMNS.items():
            value = flat.get(name)
            if value is not None and value != "":
                value = int(value) if kind == "int64" else float(value) if kind == "float64" else str(value)
            elif kind == "string":
                value = None if value is None else ""
            else:
                value = None
            typed[name] = value
        out.append(typed)
    return out


def write_summary(rows: list[dict[str, Any]], out: Path) -> list[Path]:
    """Write ``summary.parquet`` and ``summary.csv`` into ``out`` (atomically); return their paths."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from ictus.io.atomic import atomic_open, atomic_path

    flat = flat_rows(rows)
    schema = pa.schema([(name, getattr(pa, kind)()) for name, kind in COLUMNS.items()])
    table = pa.Table.from_pylist(flat, schema=schema)
    with atomic_path(out / SUMMARY_PARQUET) as tmp:
        pq.write_table(table, tmp)
    with atomic_open(out / SUMMARY_CSV, "w") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(COLUMNS), lineterminator="\n")
        writer.writeheader()
        for row in flat:
            writer.writerow(
                {k: "" if v is None else (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()}
            )
    return [out / SUMMARY_PARQUET, out / SUMMARY_CSV]


def write_benchmark_reports(jobs: list[Any], rows: list[dict[str, Any]], out: Path) -> list[Path]:
    """For each benchmark row whose cells all finished: ``benchmark-line<N>.json`` (the ``ictus benchmark
    --json`` document of those cells, in cell order)."""
    from ictus.batch.jobs import CELL
    from ictus.compare.run import BenchmarkResult, to_json
    from ictus.io.atomic import atomic_open

    by_line: dict[int, list[tuple[Any, dict[str, Any]]]] = {}
    for job, row in zip(jobs, rows, strict=True):
        if job.kind == "benchmark":
            by_line.setdefault(job.line, []).append((job, row))
    written = []
    for line, cells in by_line.items():
        if any(row["folder"] is None for _, row in cells):
            continue
        records, reference = [], []
        for _, row in cells:
            with open(out / row["folder"] / CELL, encoding="utf-8") as fh:
                doc = json.load(fh)
            records.extend(doc["records"])
            reference.extend(doc["reference"])
        result = BenchmarkResult(records=records, reference=reference, config=cells[0][0].spec["config"])
        path = out / f"benchmark-line{line}.json"
        with atomic_open(path, "w") as fh:
            json.dump(to_json(result), fh, indent=1, allow_nan=False)
            fh.write("\n")
        written.append(path)
    return written
