"""Merging the bad-input sweep's runs: counts add up, seeds and commits are listed; a missing run is one line."""

import json
import subprocess
import sys
from pathlib import Path

from benchmarks import bad_input_sweep as sweep
from benchmarks.merge_sweeps import COUNTS, merge

ROOT = Path(__file__).resolve().parents[2]


def test_two_runs_add_up(tmp_path):
    paths = []
    for seed in (0, 1):
        doc = sweep.sweep(3, 2, seed=seed, timeout=60.0, root=tmp_path / f"s{seed}")
        paths.append(tmp_path / f"run{seed}.json")
        paths[-1].write_text(json.dumps(doc))
    docs = [json.loads(p.read_text()) for p in paths]
    merged = merge(paths)
    assert merged["seeds"] == [0, 1]
    for key in COUNTS:
        assert merged[key] == docs[0][key] + docs[1][key]
    assert merged["cli_cases"] == 6 and merged["api_cases"] == 4


def test_a_missing_run_is_one_line_and_exit_2(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "benchmarks.merge_sweeps", str(tmp_path / "no.json")],
                          cwd=ROOT, capture_output=True, text=True)  # fmt: skip
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines()[-1].endswith(f"no such sweep result: {tmp_path / 'no.json'}")
