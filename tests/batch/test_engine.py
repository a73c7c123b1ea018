"""A real LocalCluster of 2 worker processes: a PLAN with broken inputs, a rerun, and a worker killed mid-job."""

from __future__ import annotations

import json
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import soundfile
import typer.main

from ictus.batch.engine import open_session, pending, run_batch
from ictus.batch.jobs import ATTEMPTS, PART, RECORD
from ictus.batch.plan import read_plan
from ictus.batch.summary import write_summary
from ictus.cli.batch import APP_REF
from ictus.cli.main import app
from ictus.io.npz import save_recording
from ictus.learn.gesture import GeneralisedGesture
from ictus.music.synth import synthesise_demo
from ictus.simulate import simulate

pytestmark = pytest.mark.slow
COMMANDS = typer.main.get_command(app).commands


@pytest.fixture(scope="module")
def session():
    with open_session(workers=2) as s:
        yield s


def _take(path: Path, *, model: int, seed: int, bars: int = 8) -> None:
    save_recording(simulate(model=model, subject=1, n_bars=bars, random_state=seed).recording, path)


def test_twenty_jobs_three_broken_then_a_rerun_that_does_nothing_new(tmp_path, session):
    lines = ["kind,input,options,reference"]
    for i in range(16):
        _take(tmp_path / f"take{i:02d}.npz", model=i % 5 + 1, seed=i)
        lines.append(f"learn,take{i:02d}.npz,--seed {i},")
    music = synthesise_demo(duration=8.0, meter=3, random_state=0)  # conducted with the built-in 3/4 gesture
    soundfile.write(tmp_path / "waltz.wav", music.y, music.sr)
    np.savetxt(tmp_path / "waltz.beats", music.beats.times)
    lines.append("conduct,waltz.wav,--no-video,waltz.beats")
    (tmp_path / "garbage.npz").write_bytes(b"not a zip archive")
    whole = (tmp_path / "take00.npz").read_bytes()
    (tmp_path / "short.npz").write_bytes(whole[: len(whole) // 2])  # a take cut off mid-file
    (tmp_path / "junk.csv").write_text("this,is\nnot,a take\n")
    lines += ["learn,garbage.npz,,", "learn,short.npz,,", "learn,junk.csv,,"]
    (tmp_path / "plan.csv").write_text("\n".join(lines) + "\n")
    out = tmp_path / "out"

    jobs = read_plan(tmp_path / "plan.csv", commands=COMMANDS, app_ref=APP_REF)
    assert len(jobs) == 20
    report = run_batch(jobs, out, session)
    status = {r["input"]: r["status"] for r in report.rows}
    assert [s for s in status.values()].count("done") == 17
    failed = {r["input"]: r["error"] for r in report.rows if r["status"] == "failed"}
    assert set(failed) == {"garbage.npz", "short.npz", "junk.csv"}
    assert all(e and "\n" not in e for e in failed.values())
    assert len(list((out / "jobs").iterdir())) == 17  # a folder per done job, nothing for the failed ones
    (conducted,) = [r for r in report.rows if r["kind"] == "conduct"]
    assert conducted["metrics"]["meter"] == 3 and conducted["metrics"]["f_measure"] > 0.9
    for row in report.rows:
        if row["status"] == "done" and row["kind"] == "learn":
            folder = out / row["folder"]
            GeneralisedGesture.load(folder / "gesture.json")
            assert row["metrics"]["n_states"] >= 2 and row["metrics"]["fit_seconds"] > 0
            assert row["worker"].startswith("tcp://")
    assert {r["worker"] for r in report.rows if r["status"] == "done"} == set(session.client.nthreads())
    write_summary(report.rows, out)
    import pyarrow.parquet as pq

    table = pq.read_table(out / "summary.parquet").to_pylist()
    assert [r["line"] for r in table] == list(range(2, 22))
    assert sum(r["status"] == "failed" for r in table) == 3

    before = {p: p.stat().st_mtime_ns for p in (out / "jobs").rglob("*")}
    again = run_batch(read_plan(tmp_path / "plan.csv", commands=COMMANDS, app_ref=APP_REF), out, session)
    assert again.count("skipped") == 17 and again.count("failed") == 3 and again.count("done") == 0
    assert {p: p.stat().st_mtime_ns for p in (out / "jobs").rglob("*")} == before
    good = [j for j in jobs if j.label.startswith(("take", "waltz"))]
    assert pending(good, out) == []
    assert run_batch(good, out, None).count("skipped") == 17  # every job done: no cluster needed


def test_a_worker_killed_mid_job_is_retried_and_leaves_no_partial_output(tmp_path, session):
    _take(tmp_path / "long.npz", model=2, seed=7, bars=240)  # a few seconds of work: time to kill it
    (tmp_path / "plan.csv").write_text("kind,input,options\nlearn,long.npz,--seed 7\n")
    jobs = read_plan(tmp_path / "plan.csv", commands=COMMANDS, app_ref=APP_REF)
    out = tmp_path / "out"
    killed: list[int] = []
    partial: list[bool] = []

    def kill_the_worker() -> None:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not killed:
            for log in (out / "jobs").glob(f"*{ATTEMPTS}"):
                text = log.read_text().split()
                if text:
                    time.sleep(0.2)  # well inside the job
                    partial.append(any((out / "jobs").glob(f"*{PART}*")))
                    os.kill(int(text[0]), signal.SIGKILL)
                    killed.append(int(text[0]))
                    return
            time.sleep(0.01)

    killer = threading.Thread(target=kill_the_worker)
    killer.start()
    report = run_batch(jobs, out, session)
    killer.join()
    assert killed and partial == [True]
    (row,) = report.rows
    assert row["status"] == "done", row["error"]
    assert row["attempts"] == 2
    folder = out / row["folder"]
    record = json.loads((folder / RECORD).read_text())
    assert record["attempts"] == 2 and record["status"] == "done"
    GeneralisedGesture.load(folder / "gesture.json")
    leftovers = [p.name for p in (out / "jobs").iterdir() if p != folder]
    assert leftovers == []
