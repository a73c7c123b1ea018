"""`ictus plot`: the paper's Fig. 4 (all normalised cycles) and Fig. 3 (the two normalisations)."""

from __future__ import annotations

from pathlib import Path

import typer


def register(app: typer.Typer) -> None:
    """Add ``ictus plot`` to ``app``."""

    @app.command("plot")
    def plot_cmd(
        source: Path | None = typer.Argument(
            None, help="Gestures (.npz from `ictus preprocess`) or a recording (.npz); omit with --models."
        ),
        out: Path = typer.Option(..., "--out", "-o", help="Figure to write (.png); Fig. 3 goes beside it."),
        models: bool = typer.Option(False, "--models", help="Draw the five simulator models instead."),
    ) -> None:
        """Plot gestures: OUT is Fig. 4, OUT-normalisation.png is Fig. 3 (when the raw cycles are known)."""
        from ictus.cli._progress import console
        from ictus.errors import ParameterError
        from ictus.io.atomic import refuse_overwrite_inputs
        from ictus.render import preprocess_figures as figs

        con = console()
        if out.suffix.lower() != ".png":
            raise ParameterError(f"--out {out} must end in .png")
        if models:
            figs.plot_models(out)
            con.print(f"wrote {out}")
            return
        if source is None:
            raise ParameterError("give a gestures or recording .npz to plot (or --models)")
        fig3 = figs.normalisation_path(out)
        refuse_overwrite_inputs(out, [source])
        refuse_overwrite_inputs(fig3, [source])
        written = figs.plot_file(source, out)
        for path in written:
            con.print(f"wrote {path}")
        if len(written) == 1:
            con.print(
                "[yellow]note:[/] Fig. 3 needs the raw cycles (cycle-mean gestures or a recording); skipped"
            )
