"""`ictus batch PLAN --out DIR`: many takes, many songs, benchmark cells — on a local Dask cluster or a real one."""

from __future__ import annotations

from pathlib import Path

import typer

APP_REF = "ictus.cli.main:app"  # how a worker finds the same commands the PLAN was checked with


def workers_option() -> typer.models.OptionInfo:
    return typer.Option(
        None, "--workers", help="Worker processes of a local Dask cluster (default: the number of cores)."
    )


def scheduler_option() -> typer.models.OptionInfo:
    return typer.Option(
        None,
        "--scheduler",
        help="Address of a running Dask scheduler (tcp://HOST:PORT) instead of a local cluster.",
    )


def print_session(session) -> None:
    """One line about the cluster, and where its dashboard is."""
    from rich.markup import escape

    from ictus.cli._progress import console

    where = (
        f"dashboard {session.dashboard}"
        if session.dashboard
        else "dashboard unavailable (pip install 'ictus[dashboard]' for it)"
    )
    console().print(escape(f"{session.description}; {where}"), soft_wrap=True)


def register(app: typer.Typer) -> None:
    """Add ``ictus batch`` to ``app``."""

    @app.command("batch")
    def batch_cmd(
        plan: Path = typer.Argument(
            ..., help="The jobs: a .csv (kind,input,options[,gesture][,reference]) or .toml."
        ),
        out: Path = typer.Option(
            ..., "--out", "-o", help="Output folder: jobs/<kind>-<hash>/, summary.parquet/.csv."
        ),
        workers: int | None = workers_option(),
        scheduler: str | None = scheduler_option(),
        timeout: float = typer.Option(10.0, "--connect-timeout", help="Seconds to wait for --scheduler."),
        max_failures: int = typer.Option(
            3,
            "--max-failures",
            help="Times a job may lose its worker (killed, out of memory) before it fails (local cluster; a"
            " --scheduler keeps its own allowed-failures).",
        ),
    ) -> None:
        """Run every job of PLAN once, each into its own folder; a rerun skips the jobs already done."""
        import contextlib

        import typer.main
        from rich.markup import escape

        from ictus.batch.engine import check_cluster_options, open_session, pending, run_batch
        from ictus.batch.plan import read_plan
        from ictus.batch.summary import SUMMARY_CSV, SUMMARY_PARQUET, write_benchmark_reports, write_summary
        from ictus.cli._checks import check_output_folder
        from ictus.cli._progress import console, progress_bar
        from ictus.errors import ParameterError
        from ictus.io.atomic import refuse_overwrite_inputs

        # -- everything is checked before the cluster starts and before anything is written ---------------
        check_output_folder(out, "--out")
        if str(out) == "":
            raise ParameterError("--out must name a folder")
        if not 1 <= max_failures <= 100:
            raise ParameterError(f"--max-failures must be between 1 and 100, got {max_failures}")
        for name in (SUMMARY_CSV, SUMMARY_PARQUET):
            refuse_overwrite_inputs(out / name, [plan])
        check_cluster_options(workers=workers, scheduler=scheduler, timeout=timeout)
        jobs = read_plan(plan, commands=typer.main.get_command(app).commands, app_ref=APP_REF)
        con = console()
        con.soft_wrap = True
        cluster = contextlib.nullcontext()  # a rerun with every job done needs no cluster
        if pending(jobs, out):
            cluster = open_session(
                workers=workers, scheduler=scheduler, timeout=timeout, max_failures=max_failures
            )
        with cluster as session:
            if session is not None:
                print_session(session)
            else:
                con.print("every job is done already")
            out.mkdir(parents=True, exist_ok=True)
            with progress_bar() as cb:
                report = run_batch(jobs, out, session, progress=cb)
        paths = write_summary(report.rows, out)
        paths += write_benchmark_reports(jobs, report.rows, out)
        counts = ", ".join(
            f"{report.count(s)} {s}" for s in ("done", "skipped", "failed", "cancelled") if report.count(s)
        )
        con.print(escape(f"{len(report.rows)} jobs: {counts}"))
        for row in report.rows:
            if row["status"] == "failed":
                line = f"line {row['line']} ({row['input']}): {row['error']}"
                con.print(f"  [red]failed[/] {escape(line)}")
        con.print(escape(f"wrote {', '.join(str(p) for p in paths)}"))
        if report.interrupted:
            con.print("[yellow]interrupted:[/] the jobs not run are listed as cancelled; run again to go on")
            raise typer.Exit(130)
        if report.count("failed"):
            raise typer.Exit(1)
