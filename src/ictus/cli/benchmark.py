"""`ictus benchmark`: the key-point learner (default and paper) against uniform spline, GMR, DBA, the mean, ProMP and
a rhythmic DMP, on known truths or LASA."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import typer

from ictus.cli.batch import print_session, scheduler_option, workers_option

MAX_SEEDS = 1000  # takes per model and subject; each costs about a second
MAX_BARS = 10_000


def _ints(text: str, name: str) -> list[int]:
    from ictus.errors import ParameterError

    try:
        values = [int(v) for v in text.replace(" ", "").split(",") if v]
    except ValueError:
        raise ParameterError(f"--{name} must be comma-separated integers like 1,2,3, got {text!r}") from None
    if not values:
        raise ParameterError(f"--{name} must list at least one integer, got {text!r}")
    return values


def _names(text: str | None) -> list[str] | None:
    if text is None:
        return None
    return [v for v in text.replace(" ", "").split(",") if v]


def _print_table(doc: dict, group: str) -> None:
    """Metrics as rows, methods as columns: the mean over groups of per-group mean ± std, then one headline
    metric per group (the rest is in the JSON)."""
    from rich.table import Table

    from ictus.cli._progress import console, esc
    from ictus.compare.summary import DISPLAY, SLOW_DISPLAY, _table_cells

    groups = None
    display = dict(DISPLAY)
    if group == "shape":
        groups = [g for g in dict.fromkeys(r["shape"] for r in doc["results"]) if g != "all"]
        display.update(SLOW_DISPLAY)
    cells = _table_cells(doc, group, groups)
    methods = list(dict.fromkeys(m for m, _ in cells))
    spread = "folds" if group == "shape" else "seeds"
    over = "mean over shapes" if group == "shape" else "mean over models"
    table = Table(title=f"ictus benchmark: {over}, ± std over {spread}")
    table.add_column("metric", no_wrap=True)  # ten methods wide: let the numbers wrap, not the metric names
    for method in methods:
        table.add_column(esc(method), justify="right")
    for metric, (name, unit, scale, dec, _) in display.items():
        if not any((m, metric) in cells for m in methods):
            continue
        row = []
        for method in methods:
            if (method, metric) not in cells:
                row.append("–")
                continue
            mean, std = cells[(method, metric)]
            row.append(f"{mean * scale:.{dec}f} ± {std * scale:.{dec}f}")
        table.add_row(f"{name} [{unit}]", *row)
    out = console()
    out.print(table)
    if group == "model":
        rows = [
            r
            for r in doc["results"]
            if r["metric"] == "extrema_amplitude_error" and r.get("mean") is not None
        ]
        per = Table(title="extrema amplitude error per model [%] (mean |ratio - 1|, 0 = exact)")
        per.add_column("model")
        for method in methods:
            per.add_column(esc(method), justify="right")
        for g in dict.fromkeys(r["model"] for r in rows):
            value = {r["method"]: r for r in rows if r["model"] == g}
            per.add_row(
                esc(g),
                *[
                    f"{100 * value[m]['mean']:.1f} ± {100 * (value[m]['std'] or 0):.1f}"
                    if m in value
                    else "–"
                    for m in methods
                ],
            )
        out.print(per)


@contextlib.contextmanager
def _executor(workers: int | None, scheduler: str | None) -> Iterator[Any]:
    """``None`` (serial) without --workers/--scheduler, else the cells go to Dask as ``ictus batch`` runs them."""
    if workers is None and scheduler is None:
        yield None
        return
    from ictus.batch.engine import dask_executor, open_session

    with open_session(workers=workers, scheduler=scheduler) as session:
        print_session(session)
        yield dask_executor(session)


def register(app: typer.Typer) -> None:
    """Add the ``benchmark`` command to ``app``."""

    @app.command("benchmark")
    def benchmark(
        models: str = typer.Option(
            "1,2,3,4,5,6,7",
            "--models",
            help="Conducting models, comma-separated: 1-5 the 4/4 patterns, 6 the 3/4, 7 the 2/4 pattern.",
        ),
        subjects: str = typer.Option("1,2", "--subjects", help="Simulated subjects, comma-separated."),
        seeds: int = typer.Option(3, "--seeds", help="Random takes per model and subject."),
        bars: int = typer.Option(40, "--bars", help="Bars per simulated take."),
        warp: float | None = typer.Option(
            None, "--warp", help="Simulator per-bar time-warp sd (fraction of a bar; default 0.15)."
        ),
        methods: str = typer.Option(
            "keypoint,paper,hsmm,keypoint_retimed,uniform_spline,gmr,dba,mean,promp,rhythmic_dmp",
            "--methods",
            help="Methods to compare (keypoint, the default learner, always runs; also keypoint_hsmm, "
            "keypoint_refined).",
        ),
        json_out: Path | None = typer.Option(None, "--json", help="Write the results as JSON here."),
        report: Path | None = typer.Option(
            None, "--report", help="Write figures and summary.md into this folder."
        ),
        markdown: Path | None = typer.Option(None, "--markdown", help="Write the README summary table here."),
        real: bool = typer.Option(
            False, "--real", help="LASA handwriting leave-one-out instead of simulation."
        ),
        shapes: str | None = typer.Option(
            None, "--shapes", help="With --real: LASA shapes (default all 30)."
        ),
        threads: int = typer.Option(
            1, "--threads", help="BLAS/OpenMP threads while fitting (0 = library default); 1 compares fairly."
        ),
        from_json: Path | None = typer.Option(
            None, "--from-json", help="Re-render the table/markdown of a saved JSON instead of running."
        ),
        workers: int | None = workers_option(),
        scheduler: str | None = scheduler_option(),
    ) -> None:
        """Compare the key-point method with the baselines on simulated takes with a known template (or LASA)."""
        import json

        from ictus.cli._checks import check_output_file, check_output_folder
        from ictus.compare.summary import load_json, render_summary
        from ictus.errors import ParameterError
        from ictus.io.atomic import atomic_outputs, refuse_overwrite_inputs

        if from_json is not None:  # an input named as output is the first thing to report
            for out in (json_out, markdown):
                if out is not None:
                    refuse_overwrite_inputs(out, [from_json])
        check_output_file(json_out, "--json", (".json",))
        check_output_file(markdown, "--markdown", (".md",))
        check_output_folder(report, "--report")
        method_list = _names(methods) or []
        if (workers is not None or scheduler is not None) and (real or from_json is not None):
            raise ParameterError(
                "--workers and --scheduler run the simulated benchmark's cells; not with --real or --from-json"
            )
        if not 1 <= seeds <= MAX_SEEDS:
            raise ParameterError(f"--seeds must be an integer in 1..{MAX_SEEDS}, got {seeds}")
        if not 3 <= bars <= MAX_BARS:
            raise ParameterError(f"--bars must be an integer in 3..{MAX_BARS}, got {bars}")
        if from_json is not None and report is not None:
            raise ParameterError(
                "--report needs the fitted gestures; run the benchmark instead of --from-json"
            )
        inputs = [from_json] if from_json is not None else []
        with atomic_outputs(inputs=inputs) as staged:  # JSON, markdown and report folder together, or none
            tmp_json = staged.file(json_out) if json_out is not None else None
            tmp_md = staged.file(markdown) if markdown is not None else None
            tmp_report = (
                staged.folder(report, command="ictus benchmark --report") if report is not None else None
            )
            result = None
            if from_json is not None:
                doc = load_json(from_json)
                group = "shape" if doc["config"].get("kind") == "lasa_leave_one_out" else "model"
            else:
                from ictus.cli._progress import progress_bar

                with progress_bar() as cb:
                    if real:
                        from ictus.compare.real import real_json, run_real

                        result = run_real(
                            shapes=_names(shapes), methods=method_list, threads=threads or None, progress=cb
                        )
                        doc = real_json(result)
                        group = "shape"
                    else:
                        from ictus.compare.run import run_benchmark, to_json

                        with _executor(workers, scheduler) as executor:
                            result = run_benchmark(
                                models=_ints(models, "models"),
                                subjects=_ints(subjects, "subjects"),
                                seeds=seeds,
                                n_bars=bars,
                                methods=method_list,
                                realism=None if warp is None else {"warp": warp},
                                threads=threads or None,
                                progress=cb,
                                executor=executor,
                            )
                        doc = to_json(result)
                        group = "model"
            _print_table(doc, group)
            if tmp_json is not None:
                with open(tmp_json, "w", encoding="utf-8") as fh:
                    json.dump(doc, fh, indent=1, allow_nan=False)
                    fh.write("\n")
            if tmp_md is not None:
                tmp_md.write_text(render_summary(doc), encoding="utf-8")
            if tmp_report is not None and result is not None:
                from ictus.compare.figures import write_report

                paths = write_report(result, doc, tmp_report, group=group)
        if report is not None:
            from ictus.cli._progress import console, esc

            console().print(f"report: {len(paths)} files in {esc(report)}")
