"""Ctrl+C in the middle of `ictus batch`: submitting stops, running jobs finish, the summary is written (exit 130)."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time

import pytest

from ictus.io.npz import save_recording
from ictus.simulate import simulate

pytestmark = pytest.mark.slow


def test_ctrl_c_stops_submitting_and_writes_the_summary(tmp_path):
    lines = ["kind,input,options"]
    for i in range(5):
        save_recording(
            simulate(model=i % 5 + 1, subject=1, n_bars=12, random_state=i).recording, tmp_path / f"t{i}.npz"
        )
        lines.append(f"learn,t{i}.npz,--seed {i}")
    (tmp_path / "plan.csv").write_text("\n".join(lines) + "\n")
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "ictus.cli.main", "batch", str(tmp_path / "plan.csv"), "--out", str(out)]
    # a new session, so that the signal goes to the whole process group as a terminal's Ctrl+C does
    proc = subprocess.Popen(
        [*cmd, "--workers", "1"], start_new_session=True, stdout=subprocess.PIPE, text=True
    )
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not [
        p for p in (out / "jobs").glob("learn-*") if "." not in p.name
    ]:
        time.sleep(0.05)  # until the first job is done
    os.killpg(proc.pid, signal.SIGINT)
    stdout, _ = proc.communicate(timeout=120)
    assert proc.returncode == 130, stdout
    with open(out / "summary.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    status = [r["status"] for r in rows]
    assert len(rows) == 5 and status.count("done") >= 1 and status.count("cancelled") >= 1, (status, stdout)
    assert set(status) <= {"done", "cancelled"}, (status, stdout)
    assert not [p for p in (out / "jobs").iterdir() if ".part-" in p.name or p.name.endswith(".attempts")]
    for row in rows:  # the jobs that ran are committed whole; the others left nothing
        assert (
            (out / row["folder"] / "record.json").is_file() if row["status"] == "done" else not row["folder"]
        )
