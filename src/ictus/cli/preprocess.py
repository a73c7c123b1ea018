"""`ictus preprocess`: a recording → normalised basic gestures (paper §3.2)."""

from __future__ import annotations

from pathlib import Path

import typer


def register(app: typer.Typer) -> None:
    """Add ``ictus preprocess`` to ``app``."""

    @app.command("preprocess")
    def preprocess_cmd(
        recording: Path = typer.Argument(..., help="The take: .npz, Motive .csv, Qualisys .tsv, .c3d …"),
        out: Path = typer.Option(..., "--out", "-o", help="Gestures to write (.npz)."),
        samples: int = typer.Option(200, "--samples", help="Samples per bar."),
        normalisation: str = typer.Option(
            "cycle-mean",
            "--normalisation",
            help="cycle-mean (method 2, default), detrend-scale (method 1) or none.",
        ),
        three_d: bool = typer.Option(False, "--3d", help="Keep the depth coordinate (6 channels)."),
        keep_first: bool = typer.Option(False, "--keep-first", help="Keep the first (warm-up) bar."),
        keep_last: bool = typer.Option(False, "--keep-last", help="Keep the last (cool-down) bar."),
        window: float = typer.Option(0.100, "--window", help="Derivative regression window, seconds."),
        max_gap: float = typer.Option(
            0.2, "--max-gap", help="Longest marker gap filled by interpolation, s."
        ),
        csv: Path | None = typer.Option(None, "--csv", help="Also write the gestures as CSV (long format)."),
        hand: str | None = typer.Option(
            None, "--hand", help="Hand rigid body / marker names (comma-separated)."
        ),
        chest: str | None = typer.Option(
            None, "--chest", help="Chest rigid body / marker names (comma-separated)."
        ),
        beats: Path | None = typer.Option(
            None, "--beats", help="Beat-time file overriding the take's beats."
        ),
        bpm: float | None = typer.Option(None, "--bpm", help="Metronome tempo instead of a beat file."),
        first_beat: float | None = typer.Option(
            None, "--first-beat", help="Time of the first beat, s (with --bpm)."
        ),
        meter: int | None = typer.Option(
            None, "--meter", help="Beats per bar (default: an .npz recording's own, else 4)."
        ),
        unit: str | None = typer.Option(None, "--unit", help="Override the file's length unit (mm, cm, m)."),
        up: str = typer.Option(
            "auto",
            "--up",
            help="Lab vertical (x, y, z, -y …); auto = the file's metadata, else chest marker order.",
        ),
        drop: bool = typer.Option(
            False, "--drop-outliers", help="Drop the outlier cycles (they are always reported)."
        ),
        outlier_threshold: float = typer.Option(
            3.5, "--outlier-threshold", help="Robust z-score above which a cycle is an outlier."
        ),
        no_outliers: bool = typer.Option(
            False, "--no-outlier-check", help="Skip the outlier screening altogether."
        ),
    ) -> None:
        """Project, differentiate, segment and normalise a recording into gestures."""
        import warnings

        from ictus.cli._progress import console, esc
        from ictus.errors import ParameterError, QualityWarning
        from ictus.io.atomic import atomic_outputs, refuse_overwrite_inputs
        from ictus.io.csv_export import gestures_to_csv
        from ictus.io.npz import save_gestures
        from ictus.io.readers import read_recording
        from ictus.preprocess import preprocess
        from ictus.preprocess.outliers import drop_outliers, find_outliers, flag_outliers

        if no_outliers and drop:
            raise ParameterError("--drop-outliers and --no-outlier-check exclude each other; give one")
        if not outlier_threshold > 0:
            raise ParameterError(f"--outlier-threshold must be a positive z-score, got {outlier_threshold:g}")
        if out.suffix != ".npz":
            raise ParameterError(f"--out {out} must end in .npz")
        from ictus.cli._checks import check_output_file

        check_output_file(out, "--out", (".npz",))
        check_output_file(csv, "--csv", (".csv",))
        if unit is not None:  # checked even for an .npz recording, which ignores it
            from ictus.io.take import unit_scale

            unit_scale(unit, source="--unit")
        inputs = [recording] + ([beats] if beats is not None else [])
        for target in (out, csv):
            if target is not None:
                refuse_overwrite_inputs(target, inputs)
        if csv is not None and csv.resolve() == out.resolve():
            raise ParameterError("--out and --csv must be different files")
        options = {
            "hand": hand,
            "chest": chest,
            "beats": beats,
            "bpm": bpm,
            "first_beat": first_beat,
            "unit": unit,
        }
        from ictus.music.metronome import beats_from_audio

        rec = read_recording(
            recording,
            meter=meter,
            beat_detector=beats_from_audio,
            **{k: v for k, v in options.items() if v is not None},
        )
        con = console()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", QualityWarning)
            gestures = preprocess(
                rec,
                n_samples=samples,
                normalisation=normalisation,
                drop_first=0 if keep_first else 1,
                drop_last=0 if keep_last else 1,
                three_d=three_d,
                window=window,
                max_gap=max_gap,
                up=None if up.lower() == "none" else up,
            )
        for w in caught:
            con.print(f"[yellow]warning:[/] {esc(w.message)}")
        report = None
        if not no_outliers:
            report = find_outliers(gestures, threshold=outlier_threshold)
            gestures, report = (drop_outliers if drop else flag_outliers)(gestures, report)
        with atomic_outputs(inputs=inputs) as staged:  # both outputs, or neither
            save_gestures(gestures, staged.file(out))
            if csv is not None:
                gestures_to_csv(gestures, staged.file(csv))
        excluded = gestures.metadata["preprocess"]["excluded_bars"]
        dropped = esc(", ".join(f"{b} ({r})" for b, r in excluded.items()) or "none")
        con.print(
            f"[bold]gestures[/] {gestures.shape} ({gestures.normalisation}, channels {esc(', '.join(gestures.channels))}) "
            f"from {rec.n_bars} bars; dropped bars: {dropped}"
        )
        lab_up = gestures.metadata["preprocess"].get("lab_up", {})
        if lab_up.get("used"):
            con.print(f"  lab vertical: {esc(lab_up['used'])} ({esc(lab_up['source'])})")
        elif lab_up:
            con.print(f"  lab vertical: unknown ({esc(lab_up['source'])})")
        if report is not None:
            colour = "yellow" if report.n_outliers else "green"
            action = ""
            if report.n_outliers:
                action = " — dropped" if drop else " — kept (use --drop-outliers to drop them)"
            con.print(f"  [{colour}]outliers:[/] {esc(report.summary())}{action}")
        con.print(f"  wrote {esc(out)}" + (f" and {esc(csv)}" if csv is not None else ""))
