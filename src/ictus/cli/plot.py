"""`ictus plot`: the paper's Fig. 4 (all normalised cycles), Fig. 3 (the two normalisations) and the heat-map."""

from __future__ import annotations

from pathlib import Path

import typer


def register(app: typer.Typer) -> None:
    """Add ``ictus plot`` to ``app``."""

    @app.command("plot", short_help="Plot gestures (Fig. 4, Fig. 3) or their heat-map.")
    def plot_cmd(
        source: Path | None = typer.Argument(
            None, help="Gestures (.npz from `ictus preprocess`) or a recording (.npz); omit with --models."
        ),
        out: Path | None = typer.Option(
            None, "--out", "-o", help="Fig. 4 to write (.png); Fig. 3 goes beside it."
        ),
        models: bool = typer.Option(False, "--models", help="Draw the five simulator models instead."),
        subjects: str | None = typer.Option(
            None, "--subjects", help="Draw one simulator model by these subjects instead, e.g. 1,2,3,4."
        ),
        model: str = typer.Option("1", "--model", help="The model for --subjects: 1–7 or a key like 3/4-1."),
        heatmap: Path | None = typer.Option(
            None, "--heatmap", help="Also (or only) draw the gesture heat-map there (.png)."
        ),
        feature: str = typer.Option(
            "speed", "--feature", help="Heat-map feature: speed (m/s), jerk (m/s³) or deviation (m)."
        ),
        gesture: Path | None = typer.Option(
            None, "--gesture", help="Learned gesture JSON: drawn on the heat-map; needed for deviation."
        ),
        outlier_threshold: float = typer.Option(
            3.5, "--outlier-threshold", help="Robust z-score of the outliers flagged on the heat-map."
        ),
    ) -> None:
        """Plot gestures: OUT is Fig. 4, OUT-normalisation.png is Fig. 3 (when the raw cycles are known);
        --heatmap draws a local feature along every cycle."""
        from ictus.cli._progress import console, esc
        from ictus.errors import ParameterError
        from ictus.io.atomic import atomic_outputs
        from ictus.render import preprocess_figures as figs

        con = console()
        for name, target in (("--out", out), ("--heatmap", heatmap)):
            if target is not None and target.suffix.lower() != ".png":
                raise ParameterError(f"{name} {target} must end in .png")
        from ictus.cli._checks import check_output_file

        check_output_file(out, "--out")
        check_output_file(heatmap, "--heatmap")
        if out is None and heatmap is None:
            raise ParameterError("give --out FIG.png and/or --heatmap HEAT.png")
        if subjects is not None or models:
            flag = "--subjects" if subjects is not None else "--models"
            if out is None:
                raise ParameterError(f"{flag} needs --out FIG.png")
            if heatmap is not None:
                raise ParameterError(f"--heatmap draws gestures from a file; it does not go with {flag}")
        if subjects is not None:
            try:
                chosen = [int(v) for v in subjects.split(",") if v.strip()]
            except ValueError:
                raise ParameterError(
                    f"--subjects must be comma-separated integers like 1,2,3,4, got {subjects!r}"
                ) from None
            if not chosen or min(chosen) < 0:
                raise ParameterError(f"--subjects must list subjects >= 0, got {subjects!r}")
            from ictus.simulate.models import get_model

            mdl = get_model(int(model) if model.strip().isdigit() else model)
            with atomic_outputs() as staged:
                figs.plot_subjects(staged.file(out), model=mdl.number, subjects=chosen)
            con.print(f"wrote {esc(out)}")
            return
        if models:
            with atomic_outputs() as staged:
                figs.plot_models(staged.file(out))
            con.print(f"wrote {esc(out)}")
            return
        if source is None:
            raise ParameterError("give a gestures or recording .npz to plot (or --models)")
        from ictus.io.kinds import sniff

        if sniff(source) == "take":
            raise ParameterError(
                f"{source} is a motion-capture take; run `ictus preprocess {source} --out gestures.npz` first and "
                "plot gestures.npz"
            )
        inputs = [source] + ([gesture] if gesture is not None else [])
        fig3 = None if out is None else figs.normalisation_path(out)
        if fig3 is not None:
            check_output_file(fig3, "Fig. 3 (beside --out)")
        if heatmap is not None:
            from ictus.render.heatmap import check_feature

            check_feature(feature, gesture)
            if not outlier_threshold > 0:
                raise ParameterError(
                    f"--outlier-threshold must be a positive z-score, got {outlier_threshold:g}"
                )
        targets = [t for t in (out, fig3, heatmap) if t is not None]
        if len({t.resolve() for t in targets}) < len(targets):
            raise ParameterError("--out, its Fig. 3 and --heatmap must be different files")
        if gesture is not None:
            from ictus.learn.gesture import GeneralisedGesture

            loaded_gesture = GeneralisedGesture.load(gesture)  # fail on a bad gesture before drawing
        else:
            loaded_gesture = None
        lines = []
        # every figure is staged and committed together: a failure in a later one leaves no earlier one behind
        with atomic_outputs(inputs=inputs) as staged:
            staged_out = None if out is None else staged.file(out)
            staged_fig3 = None if fig3 is None else staged.file(fig3)
            staged_heat = None if heatmap is None else staged.file(heatmap)
            if staged_heat is not None:
                from ictus.render.heatmap import plot_heatmap_file

                _, bars = plot_heatmap_file(
                    source, staged_heat, feature=feature, gesture=loaded_gesture, threshold=outlier_threshold
                )
                flagged = ", ".join(str(b) for b in bars) or "none"
                lines.append(f"wrote {esc(heatmap)} ({esc(feature)}; outlier bars flagged: {flagged})")
            if staged_out is not None:
                written = figs.plot_file(source, staged_out, normalisation=staged_fig3)
                lines.append(f"wrote {esc(out)}")
                if len(written) == 1:
                    staged.release(staged_fig3)
                    lines.append(
                        "[yellow]note:[/] Fig. 3 needs the raw cycles (cycle-mean gestures or a recording); skipped"
                    )
                else:
                    lines.append(f"wrote {esc(fig3)}")
        for line in lines:
            con.print(line)
