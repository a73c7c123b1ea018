"""Run one batch job where a worker picked it up: into a private folder, renamed into place only when complete.

A job's outputs appear as ``DIR/jobs/<kind>-<hash>/`` with ``record.json`` inside, or not at all: it is written
into ``<kind>-<hash>.part-<pid>-<n>`` first, so a job that fails or whose worker dies leaves nothing a rerun
could mistake for a result. A failing job returns its one-line error instead of raising, so the batch goes on.
"""

from __future__ import annotations

import contextlib
import functools
import importlib
import io
import json
import logging
import os
import secrets
import shutil
import time
from pathlib import Path
from typing import Any

RECORD = "record.json"
LOG = "log.txt"
PART = ".part-"
ATTEMPTS = ".attempts"
RECORD_SCHEMA = "ictus.batch.record"
MAX_ERROR = 500  # characters of an error kept in the summary


def one_line(exc: BaseException) -> str:
    """An exception as the one line the CLI would print for it (click usage errors, OS errors, ictus errors)."""
    fmt = getattr(exc, "format_message", None)
    if callable(fmt):
        text = str(fmt())
    elif isinstance(exc, OSError) and exc.strerror:
        text = f"{exc.filename}: {exc.strerror}" if exc.filename else exc.strerror
    elif isinstance(exc, MemoryError):
        text = "not enough memory for this job"
    else:
        from ictus.errors import IctusError

        text = str(exc) if isinstance(exc, IctusError) else f"{type(exc).__name__}: {exc}"
    text = " ".join(text.split()) or type(exc).__name__
    return text if len(text) <= MAX_ERROR else text[: MAX_ERROR - 1] + "…"


def worker_name() -> str:
    """The Dask worker's address, or ``local`` outside a worker."""
    try:
        from distributed import get_worker

        return str(get_worker().address)
    except (ImportError, ValueError):
        return "local"


def read_record(folder: Path) -> dict[str, Any] | None:
    """The record of a finished job folder, or ``None`` if there is none (or it is not one of ours)."""
    try:
        with open(folder / RECORD, encoding="utf-8") as fh:
            record = json.load(fh)
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) and record.get("schema") == RECORD_SCHEMA else None


def run_job(spec: dict[str, Any]) -> dict[str, Any]:
    """Run the job ``spec`` (from :mod:`ictus.batch.plan`, with ``folder`` set) and return its small record.

    The record holds ``status`` (``done`` or ``failed``), ``error``, ``seconds``, ``cpu_seconds``, ``worker``, ``attempts``
    (1 + the earlier attempts whose worker died) and ``metrics``. A job found already done is ``skipped``.
    """
    start, cpu = time.perf_counter(), time.process_time()
    final = Path(spec["folder"])
    done = read_record(final)
    if done is not None:
        return {**done, "status": "skipped"}
    attempts = _count_attempt(final)
    for stale in final.parent.glob(final.name + PART + "*"):  # what an attempt whose worker died left
        shutil.rmtree(stale, ignore_errors=True)
    tmp = final.parent / f"{final.name}{PART}{os.getpid()}-{secrets.token_hex(4)}"
    tmp.mkdir(parents=True)
    record: dict[str, Any] = {
        "schema": RECORD_SCHEMA,
        "job": spec["key"],
        "kind": spec["kind"],
        "worker": worker_name(),
        "attempts": attempts,
    }
    log = io.StringIO()
    try:
        with _thread_limit(), contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
            metrics = RUNNERS[spec["kind"]](spec, tmp)
        record.update(status="done", error=None, metrics=metrics, **_elapsed(start, cpu))
        (tmp / LOG).write_text(log.getvalue(), encoding="utf-8")
        with open(tmp / RECORD, "w", encoding="utf-8") as fh:
            json.dump(record, fh, indent=1, allow_nan=False, default=_plain)
            fh.write("\n")
        for item in (tmp, *tmp.rglob("*")):  # temporary folders are private; results are meant to be shared
            item.chmod(0o755 if item.is_dir() else 0o644)
        try:
            os.rename(tmp, final)  # the commit: the folder appears whole or not at all
        except OSError:
            if read_record(final) is None:
                raise
    except Exception as exc:  # the job failed; the batch goes on
        record.update(status="failed", error=one_line(exc), metrics={}, **_elapsed(start, cpu))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
        with contextlib.suppress(OSError):
            (final.parent / (final.name + ATTEMPTS)).unlink()
    return record


def _elapsed(start: float, cpu: float) -> dict[str, float]:
    """Wall and CPU seconds since ``start``/``cpu`` (CPU time is what a shared machine does not distort)."""
    return {"seconds": time.perf_counter() - start, "cpu_seconds": time.process_time() - cpu}


def _plain(value: Any) -> Any:
    import numpy as np

    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def _count_attempt(final: Path) -> int:
    """Append this process to the job's attempt log (a worker killed mid-job leaves its line) and count."""
    path = final.parent / (final.name + ATTEMPTS)
    with open(path, "a", encoding="utf-8") as fh:
        fh.write(f"{os.getpid()} {worker_name()}\n")
    with open(path, encoding="utf-8") as fh:
        return sum(1 for _ in fh)


def _thread_limit() -> Any:
    """One BLAS/OpenMP thread per job: the cluster's parallelism is its processes."""
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1)


@functools.lru_cache(maxsize=4)
def _app(ref: str) -> Any:
    module, _, attr = ref.partition(":")
    return getattr(importlib.import_module(module), attr)


class _FitLog(logging.Handler):
    """Catches the learner's 'learned N states from M cycles in S s' log record (its fit time)."""

    def __init__(self) -> None:
        super().__init__(logging.INFO)
        self.seconds: float | None = None

    def emit(self, record: logging.LogRecord) -> None:
        if str(record.msg).startswith("learned") and record.args:
            self.seconds = float(record.args[-1])


@contextlib.contextmanager
def _fit_log() -> Any:
    logger = logging.getLogger("ictus.learn.generaliser")
    handler, level = _FitLog(), logger.level
    logger.addHandler(handler)
    logger.setLevel(logging.INFO)
    try:
        yield handler
    finally:
        logger.removeHandler(handler)
        logger.setLevel(level)


def _run_command(spec: dict[str, Any], tmp: Path) -> dict[str, Any]:
    """Run the ictus command of ``spec`` exactly as the CLI would, with its outputs inside ``tmp``."""
    from ictus.batch import kinds

    args = list(spec["args"])
    for slot, name in spec["outputs"].items():
        args[int(slot)] = str(tmp / name)
    with _fit_log() as fit:
        code = _app(spec["app"])(args=[spec["command"], *args], prog_name="ictus", standalone_mode=False)
    if isinstance(code, int) and code != 0:
        raise RuntimeError(f"ictus {spec['command']} exited with code {code}")
    reader = {"learn": kinds.learn_metrics, "preprocess": kinds.preprocess_metrics}.get(spec["kind"])
    if spec["kind"] == "conduct":
        reference = spec.get("reference")
        metrics = kinds.conduct_metrics(tmp, Path(reference) if reference else None)
    else:
        metrics = reader(tmp)
    if fit.seconds is not None:
        metrics["fit_seconds"] = fit.seconds
    return metrics


def _run_cell(spec: dict[str, Any], tmp: Path) -> dict[str, Any]:
    """One benchmark cell (:func:`ictus.compare.run.run_cell`); its records go to ``cell.json``."""
    from ictus.batch.kinds import cell_metrics
    from ictus.compare.run import run_cell

    result = run_cell(**spec["cell"], **spec["settings"])
    with open(tmp / CELL, "w", encoding="utf-8") as fh:
        json.dump({"records": result.records, "reference": result.reference}, fh, indent=1, default=_plain)
        fh.write("\n")
    return cell_metrics(result.records)


CELL = "cell.json"
RUNNERS = {"learn": _run_command, "preprocess": _run_command, "conduct": _run_command, "benchmark": _run_cell}
