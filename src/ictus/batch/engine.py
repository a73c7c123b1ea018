"""Dask underneath a batch: a local cluster of processes or an existing scheduler, and the run of a PLAN on it.

Jobs are submitted a few at a time (twice the cluster's threads), so that Ctrl+C stops submitting at once;
a worker that dies mid-job has its job rescheduled by Dask up to ``max_failures`` times.
"""

from __future__ import annotations

import contextlib
import fcntl
import importlib.util
import logging
import os
import re
import shutil
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ictus.batch.jobs import ATTEMPTS, PART, read_record, run_job
from ictus.batch.plan import Job
from ictus.errors import ParameterError

MAX_WORKERS = 512
Progress = Callable[[str, int, int], None] | None
#: one thread for every BLAS/OpenMP library in each worker process (the job limits them again itself)
SINGLE_THREAD_ENV = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "VECLIB_MAXIMUM_THREADS": "1",
    "NUMEXPR_NUM_THREADS": "1",
}
_ADDRESS = re.compile(r"^[a-z][a-z0-9+]*://\S+$")


@dataclass
class Session:
    """An open Dask client and what to tell the user about it."""

    client: Any
    description: str
    dashboard: str | None
    threads: int


def _dashboard_available() -> bool:
    return importlib.util.find_spec("bokeh") is not None


def check_cluster_options(*, workers: int | None, scheduler: str | None, timeout: float) -> None:
    """Refuse cluster options that cannot work, before anything starts (:class:`ParameterError`)."""
    if workers is not None and scheduler is not None:
        raise ParameterError(
            "--workers starts a local cluster and --scheduler uses an existing one; give one"
        )
    if workers is not None and (isinstance(workers, bool) or not 1 <= workers <= MAX_WORKERS):
        raise ParameterError(f"--workers must be between 1 and {MAX_WORKERS}, got {workers}")
    if not timeout > 0:
        raise ParameterError(f"the scheduler timeout must be positive seconds, got {timeout}")
    if scheduler is not None and not _ADDRESS.match(scheduler):
        raise ParameterError(f"--scheduler must be an address like tcp://HOST:8786, got {scheduler!r}")


@contextlib.contextmanager
def open_session(
    *, workers: int | None = None, scheduler: str | None = None, timeout: float = 10.0, max_failures: int = 3
) -> Iterator[Session]:
    """A Dask client on a new local cluster (``workers`` processes × 1 thread) or on ``scheduler``.

    Parameters
    ----------
    workers : int, optional
        Worker processes of the local cluster (default: the number of cores). Not with ``scheduler``.
    scheduler : str, optional
        Address of a running scheduler, ``tcp://HOST:PORT``; its workers must have ictus installed and see the
        PLAN's paths.
    timeout : float
        Seconds to wait for the scheduler before giving up.
    max_failures : int
        Times a job may lose its worker before it is reported failed (Dask's ``allowed-failures``; for an
        existing scheduler its own setting applies).

    Raises
    ------
    ParameterError
        Bad values, or a scheduler that cannot be reached.
    """
    import dask
    from distributed import Client, LocalCluster

    check_cluster_options(workers=workers, scheduler=scheduler, timeout=timeout)
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=timeout, set_as_default=False)
        except (OSError, TimeoutError) as exc:
            raise ParameterError(
                f"--scheduler {scheduler}: no Dask scheduler answered within {timeout:g} s ({' '.join(str(exc).split())}); "
                "start one (dask scheduler) or leave out --scheduler for a local cluster"
            ) from None
        try:
            threads = sum(client.nthreads().values())
            yield Session(
                client,
                f"scheduler {scheduler}: {threads} worker threads",
                f"{client.dashboard_link} (where the scheduler has bokeh)",
                threads,
            )
        finally:
            client.close()
        return
    n = workers or os.cpu_count() or 1
    environ = {**dask.config.get("distributed.nanny.pre-spawn-environ", {}), **SINGLE_THREAD_ENV}
    settings = {
        "distributed.scheduler.allowed-failures": int(max_failures),
        "distributed.nanny.pre-spawn-environ": environ,
    }
    # a free port: the scheduler serves HTTP (the dashboard when bokeh is there) even without a dashboard, and
    # the default 8787 is taken as soon as a second cluster runs on the machine
    dashboard = _dashboard_available()
    with dask.config.set(settings):
        cluster = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            dashboard_address="127.0.0.1:0",
            silence_logs=logging.CRITICAL,  # workers' shutdown chatter; job errors are in the records
            host="127.0.0.1",
        )
        try:
            client = Client(cluster, set_as_default=False)
            try:
                from ictus.batch._worker import IgnoreCtrlC

                client.register_plugin(IgnoreCtrlC())  # also on workers the nanny restarts
                link = cluster.dashboard_link if dashboard else None
                yield Session(
                    client, f"local cluster: {n} worker process{'es' * (n != 1)} × 1 thread", link, n
                )
            finally:
                client.close()
        finally:
            cluster.close()


def dask_executor(
    session: Session, *, retries: int = 1
) -> Callable[[Callable[..., Any], list[dict[str, Any]]], Iterator[Any]]:
    """An ``executor(fn, cells)`` for :func:`ictus.compare.run.run_benchmark`: every cell a Dask task, results
    yielded in the cells' order (so the report is the one a serial run gives)."""

    def execute(fn: Callable[..., Any], cells: list[dict[str, Any]]) -> Iterator[Any]:
        futures = [session.client.submit(fn, pure=False, retries=retries, **cell) for cell in cells]
        try:
            for future in futures:
                yield future.result()
        finally:
            session.client.cancel(futures)

    return execute


# -- a batch run ---------------------------------------------------------------------------------------------
@dataclass
class BatchReport:
    """What a batch did: one row per job (PLAN order), and whether it was interrupted."""

    rows: list[dict[str, Any]]
    interrupted: bool = False
    written: list[Path] = field(default_factory=list)

    def count(self, status: str) -> int:
        return sum(1 for r in self.rows if r["status"] == status)


def _row(job: Job, out: Path, record: dict[str, Any] | None, status: str, note: str = "") -> dict[str, Any]:
    record = record or {}
    return {
        "line": job.line,
        "kind": job.kind,
        "input": job.label,
        "options": job.options,
        "gesture": job.gesture,
        "reference": job.reference,
        "job": job.key[:16],
        "status": status,
        "error": record.get("error") or note or None,
        "seconds": record.get("seconds"),
        "cpu_seconds": record.get("cpu_seconds"),
        "worker": record.get("worker"),
        "attempts": record.get("attempts"),
        "folder": f"jobs/{job.folder}" if status in ("done", "skipped") else None,
        "metrics": record.get("metrics") or {},
    }


def clean_stale(jobs_dir: Path) -> None:
    """Remove what interrupted attempts left: ``*.part-*`` folders and ``*.attempts`` logs."""
    for item in jobs_dir.glob(f"*{PART}*"):
        shutil.rmtree(item, ignore_errors=True)
    for item in jobs_dir.glob(f"*{ATTEMPTS}"):
        item.unlink(missing_ok=True)


@contextlib.contextmanager
def _locked(out: Path) -> Iterator[None]:
    with open(out / ".batch.lock", "w") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ParameterError(
                f"--out {out} is in use by another ictus batch; wait for it or choose another folder"
            ) from None
        yield


def pending(jobs: list[Job], out: Path) -> list[Job]:
    """The jobs that have no finished folder under ``out/jobs`` yet (duplicates left out)."""
    return [j for j in jobs if j.duplicate_of is None and read_record(out / "jobs" / j.folder) is None]


def run_batch(
    jobs: list[Job], out: Path, session: Session | None, *, retries: int = 1, progress: Progress = None
) -> BatchReport:
    """Run ``jobs`` on ``session`` into ``out/jobs/``, skipping those already done; return one row per job.

    Ctrl+C (KeyboardInterrupt) stops submitting and waits for the jobs already running; a second Ctrl+C
    cancels them. Jobs that did not run are reported ``cancelled`` and the report has ``interrupted=True``.
    ``session`` may be ``None`` when every job is already done (see :func:`pending`).
    """
    from distributed import as_completed

    jobs_dir = out / "jobs"
    jobs_dir.mkdir(parents=True, exist_ok=True)
    with _locked(out):
        clean_stale(jobs_dir)
        rows: list[dict[str, Any] | None] = [None] * len(jobs)
        todo = []
        for i, job in enumerate(jobs):
            if job.duplicate_of is not None:
                continue
            record = read_record(jobs_dir / job.folder)
            if record is not None:
                rows[i] = _row(job, out, record, "skipped")
            else:
                todo.append(i)
        total = len(jobs)
        completed = sum(r is not None for r in rows)
        if progress is not None:
            progress("jobs", completed, total)
        if todo and session is None:
            raise ParameterError(f"{len(todo)} jobs need a cluster to run on; open a session")
        window = max(2, 2 * session.threads) if session is not None else 0
        queue = list(reversed(todo))
        running: dict[Any, int] = {}
        stream = as_completed(loop=session.client.loop) if session is not None else []
        interrupted = False

        def submit() -> None:
            while queue and len(running) < window and not interrupted:
                i = queue.pop()
                spec = {**jobs[i].spec, "key": jobs[i].key, "folder": str(jobs_dir / jobs[i].folder)}
                future = session.client.submit(
                    run_job, spec, pure=False, retries=retries, key=f"ictus-{jobs[i].folder}"
                )
                running[future] = i
                stream.add(future)

        def finish(future: Any) -> None:
            nonlocal completed
            i = running.pop(future)
            try:
                record = future.result()
            except Exception as exc:  # the worker died more often than allowed, or the task could not run
                from ictus.batch.jobs import one_line

                record = {"status": "failed", "error": f"the job's worker failed: {one_line(exc)}"}
            rows[i] = _row(jobs[i], out, record, record["status"])
            completed += 1
            if progress is not None:
                progress("jobs", completed, total)

        try:
            submit()
            for future in stream:
                finish(future)
                submit()
        except KeyboardInterrupt:
            interrupted = True
            try:  # let the running jobs finish; they commit their own folders
                for future in stream:
                    finish(future)
            except KeyboardInterrupt:
                session.client.cancel(list(running))
        for i, job in enumerate(jobs):
            if rows[i] is None and job.duplicate_of is None:
                rows[i] = _row(job, out, None, "cancelled", "not run: the batch was interrupted")
        first = {job.key: rows[i] for i, job in enumerate(jobs) if job.duplicate_of is None}
        for i, job in enumerate(jobs):
            if job.duplicate_of is not None:
                same = first[job.key]
                status = "skipped" if same["status"] in ("done", "skipped") else same["status"]
                shared = {
                    k: same[k] for k in ("seconds", "cpu_seconds", "worker", "attempts", "folder", "metrics")
                }
                note = f"same job as line {job.duplicate_of}"
                rows[i] = {**_row(job, out, None, status), **shared, "error": same["error"] or note}
        clean_stale(jobs_dir)
    return BatchReport(rows=[r for r in rows if r is not None], interrupted=interrupted)
