"""`ictus learn`: gestures (or a recording) → a generalised gesture JSON, with the paper's figures (§3.3–3.5)."""

from __future__ import annotations

from pathlib import Path

import typer

from ictus.cli._preprocess_options import preprocess_options


def register(app: typer.Typer) -> None:
    """Add ``ictus learn`` to ``app``."""

    @app.command("learn")
    @preprocess_options
    def learn_cmd(
        source: Path = typer.Argument(
            ...,
            help="Gestures (.npz from `ictus preprocess`) or a take (.npz, .csv, .tsv, .c3d, .mat, .bvh): "
            "a take is preprocessed first with the same options as `ictus preprocess`.",
        ),
        out: Path = typer.Option(..., "--out", "-o", help="Generalised gesture to write (.json)."),
        report: Path | None = typer.Option(None, "--report", help="Folder for the Figs. 5–9 PNGs."),
        csv: Path | None = typer.Option(
            None, "--csv", help="One bar of the trajectory at the recording rate (t,pos_x,pos_y,vel_x,vel_y)."
        ),
        seed: int = typer.Option(0, "--seed", help="Random seed of the DPGMM."),
        states: int | None = typer.Option(None, "--states", help="Force the number of HMM states."),
        components: int = typer.Option(10, "--components", help="Upper bound on DPGMM components."),
        window: float | None = typer.Option(
            None,
            "--dtw-window",
            help="DTW band half-width, seconds (converted to samples of the bar; default: none).",
        ),
        velocity: str = typer.Option(
            "fitted", "--velocity", help="Velocity target: fitted (paper) or derivative (of the position)."
        ),
        open_shape: bool = typer.Option(False, "--open", help="Non-periodic shape (e.g. LASA handwriting)."),
        method: str = typer.Option(
            "ictus",
            "--method",
            help="ictus (default: retimed, knots at extrema and beats; docs/benchmark.md) or paper (the paper's "
            "exact method).",
        ),
        retime: bool | None = typer.Option(
            None,
            "--retime/--no-retime",
            help="Override the method's choice: spline on the cycles' mean timing, or on the reference's.",
        ),
        durations: str = typer.Option(
            "hmm", "--durations", help="State durations: hmm (Viterbi, paper) or hsmm (explicit, paper §5)."
        ),
        options: dict | None = None,
    ) -> None:
        """Learn the generalised gesture: DPGMM → Bakis HMM → key points → DTW → periodic spline."""
        from ictus.cli._progress import console, esc, progress_bar
        from ictus.errors import ParameterError
        from ictus.io.atomic import atomic_outputs, refuse_overwrite_inputs

        if out.suffix != ".json":
            raise ParameterError(f"--out {out} must end in .json")
        if csv is not None and csv.suffix != ".csv":
            raise ParameterError(f"--csv {csv} must end in .csv")
        from ictus.cli._checks import check_output_file, check_output_folder, check_seed

        check_output_file(out, "--out", (".json",))
        check_output_file(csv, "--csv", (".csv",))
        check_output_folder(report, "--report")
        check_seed(seed)
        if report is not None and any(report.resolve() == p.resolve() for p in (out, csv) if p is not None):
            raise ParameterError("--report is a folder and must differ from --out and --csv")
        from ictus.cli import _preprocess_options as shared

        shared.library_options(options)  # every preprocessing option checked before anything is read
        targets = [p for p in (out, csv) if p is not None]
        for target in targets:
            refuse_overwrite_inputs(target, [source, *shared.input_paths(options)])
        if csv is not None and csv.resolve() == out.resolve():
            raise ParameterError("--out and --csv must be different files")
        from ictus.io.inputs import require_file

        require_file(source)

        from ictus.io.csv_export import trajectory_to_csv
        from ictus.learn.generaliser import KeypointGeneraliser

        con = console()
        gestures = None
        if source.suffix == ".npz":
            from ictus.io.npz import GESTURES_FORMAT, load_gestures, read_npz

            kind, _ = read_npz(source)
            if kind == GESTURES_FORMAT:
                given = shared.changed(options)
                if given:
                    raise ParameterError(
                        f"{source} already holds gestures; {', '.join(given)} appl"
                        f"{'ies' if len(given) == 1 else 'y'} to a take (preprocess it again instead)"
                    )
                gestures = load_gestures(source)
                rate = float(gestures.metadata.get("preprocess", {}).get("sample_rate", gestures.sample_rate))
        if gestures is None:
            result = shared.run(source, options, con)
            gestures = result.gestures
            rate = result.recording.sample_rate
            con.print(f"preprocessed {esc(source)} → gestures {gestures.shape}")
        band = None
        if window is not None:
            from ictus._validate import positive_float

            seconds = positive_float(window, "--dtw-window")
            if seconds > gestures.bar_duration:
                raise ParameterError(
                    f"--dtw-window {window:g} s is longer than the bar ({gestures.bar_duration:g} s), so it would "
                    "not constrain DTW; give at most the bar, or leave it out for no band"
                )
            # [s] * [samples/bar] / [s/bar]: the band in samples of the resampled cycles
            band = max(1, round(seconds * gestures.n_samples / gestures.bar_duration))
        est = KeypointGeneraliser(
            max_components=components,
            n_states=states,
            dtw_window=band,
            velocity_source=velocity,
            periodic=not open_shape,
            method=method,
            retime=retime,
            duration_model=durations,
            random_state=seed,
        )
        with atomic_outputs(
            inputs=[source, *shared.input_paths(options)]
        ) as staged:  # all outputs or nothing
            tmp_out = staged.file(out)
            tmp_csv = staged.file(csv) if csv is not None else None
            tmp_report = staged.folder(report, command="ictus learn --report") if report is not None else None
            with progress_bar() as cb:
                est.fit(gestures, progress=cb)
            gesture = est.gesture_
            gesture.save(tmp_out)
            if tmp_csv is not None:
                t, values = gesture.sample(rate=rate)
                trajectory_to_csv(tmp_csv, t, values, gesture.channels)
            if tmp_report is not None:
                from ictus.render.learn_figures import write_report

                paths = write_report(est, gestures, tmp_report)
        con.print(
            f"[bold]learned[/] {est.n_states_} states ({est.dpgmm_.n_components} DPGMM components) from "
            f"{gestures.n_cycles} cycles in {est.fit_seconds_ * 1e3:.0f} ms; wrote {esc(out)}"
        )
        if csv is not None:
            con.print(f"  wrote {esc(csv)} ({t.size} samples at {rate:g} Hz)")
        if report is not None:
            con.print(f"  wrote {len(paths)} figures to {esc(report)}")
