"""`ictus preprocess`: a recording → normalised basic gestures (paper §3.2)."""

from __future__ import annotations

from pathlib import Path

import typer

from ictus.cli._preprocess_options import preprocess_options


def register(app: typer.Typer) -> None:
    """Add ``ictus preprocess`` to ``app``."""

    @app.command("preprocess")
    @preprocess_options
    def preprocess_cmd(
        recording: Path = typer.Argument(
            ..., help="The take: .npz, Motive .csv, Qualisys .tsv, .c3d, MoCap Toolbox .mat, .bvh …"
        ),
        out: Path = typer.Option(..., "--out", "-o", help="Gestures to write (.npz)."),
        csv: Path | None = typer.Option(None, "--csv", help="Also write the gestures as CSV (long format)."),
        options: dict | None = None,
    ) -> None:
        """Project, differentiate, segment and normalise a recording into gestures (--bpm auto: tempo from the motion)."""
        from ictus.cli import _preprocess_options as shared
        from ictus.cli._checks import check_output_file
        from ictus.cli._progress import console, esc
        from ictus.errors import ParameterError
        from ictus.io.atomic import atomic_outputs, refuse_overwrite_inputs

        check_output_file(out, "--out", (".npz",))
        check_output_file(csv, "--csv", (".csv",))
        shared.library_options(options)  # every option checked before anything is read or written
        inputs = [recording, *shared.input_paths(options)]
        for target in (out, csv):
            if target is not None:
                refuse_overwrite_inputs(target, inputs)
        if csv is not None and csv.resolve() == out.resolve():
            raise ParameterError("--out and --csv must be different files")
        from ictus.io.csv_export import gestures_to_csv
        from ictus.io.npz import save_gestures

        con = console()
        result = shared.run(recording, options, con)
        with atomic_outputs(inputs=inputs) as staged:  # both outputs, or neither
            save_gestures(result.gestures, staged.file(out))
            if csv is not None:
                gestures_to_csv(result.gestures, staged.file(csv))
        con.print(f"  wrote {esc(out)}" + (f" and {esc(csv)}" if csv is not None else ""))
