"""`ictus batch` on this machine: N simulated takes learned in one process, then on 1 and 2 Dask workers.

Measures the per-job cost without Dask (the same job function, called in this process), the wall time with a
LocalCluster of 1 and 2 worker processes (cluster start-up timed apart) and so the speed-up, Dask's per-job
overhead in CPU seconds (worker processes' CPU beyond the jobs' own, plus the client's, scheduler's and nannies' CPU
in this process: unlike wall time, not inflated by other programs on a shared machine), and the scheduler's cost
of an empty task; then estimates the throughput of 10 and 100 machines (docs/batch.md explains the estimate).

    python -m benchmarks.bench_batch [--takes 200] [--bars 20] [--cores-per-machine 8]

Writes ``benchmarks/results/batch.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import tempfile
import time
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results" / "batch.json"
#: Dask's documented latency: "Each task suffers about 1ms of overhead" (distributed.dask.org, Motivation)
DOCUMENTED_TASK_OVERHEAD_S = 1e-3


def _noop(x: int) -> int:
    return x


def _warm() -> None:
    """Import what a learn job needs, so that no measured job pays a worker's first imports."""
    import ictus.batch.jobs
    import ictus.cli.main
    import ictus.learn.generaliser
    import ictus.preprocess  # noqa: F401


def make_plan(folder: Path, n_takes: int, n_bars: int) -> Path:
    from ictus.io.npz import save_recording
    from ictus.simulate import simulate

    lines = ["kind,input,options"]
    for i in range(n_takes):
        name = f"take{i:03d}.npz"
        sim = simulate(model=i % 5 + 1, subject=1 + (i // 5) % 4, n_bars=n_bars, random_state=i)
        save_recording(sim.recording, folder / name)
        lines.append(f"learn,{name},--seed {i}")
    (folder / "plan.csv").write_text("\n".join(lines) + "\n")
    return folder / "plan.csv"


def read(plan: Path) -> list:
    import typer.main

    from ictus.batch.plan import read_plan
    from ictus.cli.batch import APP_REF
    from ictus.cli.main import app

    return read_plan(plan, commands=typer.main.get_command(app).commands, app_ref=APP_REF)


def _cpu() -> float:
    return time.process_time()


def in_process(jobs: list, out: Path) -> dict:
    """The batch's own job function, called here one job after the other (no Dask)."""
    from ictus.batch.jobs import run_job

    (out / "jobs").mkdir(parents=True)
    run_job(
        {**jobs[0].spec, "key": jobs[0].key, "folder": str(out / "warm")}
    )  # imports, as a worker's first job
    load = os.getloadavg()[0]
    start, cpu = time.perf_counter(), time.process_time()
    records = [
        run_job({**job.spec, "key": job.key, "folder": str(out / "jobs" / job.folder)}) for job in jobs
    ]
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    assert all(r["status"] == "done" for r in records), [r["error"] for r in records if r["error"]]
    job_cpu = [r["cpu_seconds"] for r in records]
    return {"wall_s": wall, "per_job_s": wall / len(jobs), "cpu_s": cpu, "per_job_cpu_s": cpu / len(jobs),
            "median_job_cpu_s": statistics.median(job_cpu), "load_1min_before": load}  # fmt: skip


def on_cluster(jobs: list, out: Path, workers: int) -> dict:
    """The batch on a local cluster: wall time; CPU of the jobs, of the worker processes and of this process
    (client, scheduler and nannies: LocalCluster runs them here)."""
    from ictus.batch.engine import open_session, run_batch

    start = time.perf_counter()
    with open_session(workers=workers) as session:
        started = time.perf_counter() - start
        client = session.client
        client.run(_warm)  # every worker imports what a job needs, as in-process had its warm-up job
        load = os.getloadavg()[0]
        workers_cpu = sum(client.run(_cpu).values())
        t0, cpu0 = time.perf_counter(), time.process_time()
        report = run_batch(jobs, out, session)
        wall, here = time.perf_counter() - t0, time.process_time() - cpu0
        workers_cpu = sum(client.run(_cpu).values()) - workers_cpu
        assert report.count("done") == len(jobs), [r["error"] for r in report.rows if r["error"]]
        job_cpu = sum(r["cpu_seconds"] for r in report.rows)
        n_empty = 1000
        t1, cpu1 = time.perf_counter(), time.process_time()
        client.gather(client.map(_noop, range(n_empty), pure=False))
        empty, empty_cpu = (time.perf_counter() - t1) / n_empty, (time.process_time() - cpu1) / n_empty
    n = len(jobs)
    return {"workers": workers, "startup_s": started, "wall_s": wall, "per_job_s": wall / n,
            "job_cpu_s": job_cpu, "per_job_cpu_s": job_cpu / n,
            "worker_overhead_cpu_per_job_s": (workers_cpu - job_cpu) / n,
            "scheduler_client_cpu_per_job_s": here / n,
            "cpu_used_per_wall_s": (workers_cpu + here) / wall,
            "empty_task_wall_s": empty, "empty_task_scheduler_cpu_s": empty_cpu, "load_1min_before": load}  # fmt: skip


def estimate(job_s: float, overhead_s: float, task_s: float, machines: int, cores: int) -> dict:
    """Jobs per second of ``machines`` × ``cores`` workers: each worker does one job per ``job_s +
    overhead_s``; the one scheduler handles at most ``1 / task_s`` tasks per second."""
    workers = machines * cores
    compute = workers / (job_s + overhead_s)
    scheduler = 1.0 / task_s
    return {"machines": machines, "cores_per_machine": cores, "workers": workers,
            "jobs_per_s": min(compute, scheduler), "compute_bound_jobs_per_s": compute,
            "scheduler_bound_jobs_per_s": scheduler, "bound": "compute" if compute < scheduler else "scheduler"}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--takes", type=int, default=200)
    parser.add_argument("--bars", type=int, default=20)
    parser.add_argument("--cores-per-machine", type=int, default=8)
    args = parser.parse_args()
    root = Path(tempfile.mkdtemp(prefix="ictus-bench-batch-"))
    try:
        plan = make_plan(root, args.takes, args.bars)
        jobs = read(plan)
        serial = in_process(jobs, root / "serial")
        one = on_cluster(jobs, root / "w1", 1)
        two = on_cluster(jobs, root / "w2", 2)
    finally:
        shutil.rmtree(root, ignore_errors=True)
    # Dask's cost per job in CPU seconds (load-independent): the worker process's own work around the job
    # plus what the client, scheduler and nanny spend on it
    overhead = one["worker_overhead_cpu_per_job_s"] + one["scheduler_client_cpu_per_job_s"]
    task = max(two["empty_task_scheduler_cpu_s"], DOCUMENTED_TASK_OVERHEAD_S)
    doc = {
        "takes": args.takes,
        "bars_per_take": args.bars,
        "job": "ictus learn on one simulated take (read .npz, preprocess, fit, write gesture.json)",
        "in_process": serial,
        "workers_1": one,
        "workers_2": two,
        "speedup_2_vs_1": one["wall_s"] / two["wall_s"],
        "dask_overhead_cpu_per_job_s": overhead,
        "job_cpu_s": serial["per_job_cpu_s"],
        "scheduler_task_s_used": task,
        "scheduler_task_s_documented": DOCUMENTED_TASK_OVERHEAD_S,
        "estimates": [
            estimate(serial["per_job_cpu_s"], overhead, task, m, args.cores_per_machine) for m in (10, 100)
        ],
        "machine": {"platform": platform.platform(), "cpu_count": os.cpu_count(), "python": platform.python_version(),
                    "load_1min": os.getloadavg()[0],
                    "note": "shared 2-core development machine; other jobs were running (timings pessimistic)"},
    }  # fmt: skip
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(doc, indent=1) + "\n")
    print(json.dumps({k: v for k, v in doc.items() if k != "machine"}, indent=1))


if __name__ == "__main__":
    main()
