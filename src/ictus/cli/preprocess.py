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
        meter: int = typer.Option(4, "--meter", help="Beats per bar."),
        unit: str | None = typer.Option(None, "--unit", help="Override the file's length unit (mm, cm, m)."),
        up: str = typer.Option(
            "auto",
            "--up",
            help="Lab vertical (x, y, z, -y …); auto = the file's metadata, else chest marker order.",
        ),
    ) -> None:
        """Project, differentiate, segment and normalise a recording into gestures."""
        import warnings

        from ictus.cli._progress import console
        from ictus.errors import ParameterError, QualityWarning
        from ictus.io.atomic import refuse_overwrite_inputs
        from ictus.io.csv_export import gestures_to_csv
        from ictus.io.npz import save_gestures
        from ictus.io.readers import read_recording
        from ictus.preprocess import preprocess

        if out.suffix != ".npz":
            raise ParameterError(f"--out {out} must end in .npz")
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
        rec = read_recording(recording, meter=meter, **{k: v for k, v in options.items() if v is not None})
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
            con.print(f"[yellow]warning:[/] {w.message}")
        save_gestures(gestures, out)
        if csv is not None:
            gestures_to_csv(gestures, csv)
        excluded = gestures.metadata["preprocess"]["excluded_bars"]
        dropped = ", ".join(f"{b} ({r})" for b, r in excluded.items()) or "none"
        con.print(
            f"[bold]gestures[/] {gestures.shape} ({gestures.normalisation}, channels {', '.join(gestures.channels)}) "
            f"from {rec.n_bars} bars; dropped bars: {dropped}"
        )
        con.print(f"  wrote {out}" + (f" and {csv}" if csv is not None else ""))
