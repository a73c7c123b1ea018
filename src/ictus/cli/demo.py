"""`ictus demo`: run everything on the embedded default (simulated demonstrations, synthesised music)."""

from __future__ import annotations

from pathlib import Path

import typer


def register(app: typer.Typer) -> None:
    """Add ``ictus demo`` to ``app``."""

    @app.command("demo")
    def demo(
        out: Path = typer.Option(Path("out/demo"), "--out", "-o", help="Output folder."),
        seed: int = typer.Option(0, help="Seed of every random step."),
        bars: int = typer.Option(40, help="Bars per simulated recording."),
        music_seconds: float = typer.Option(
            30.0, "--music-seconds", help="Length of the synthesised piece (s)."
        ),
        video: bool = typer.Option(True, "--video/--no-video", help="Render the MP4."),
        html: bool = typer.Option(True, "--html/--no-html", help="Write the web player."),
    ) -> None:
        """Simulate five models, learn them, and conduct ictus's own music with the model-1 gesture."""
        from ictus.cli._checks import check_output_folder
        from ictus.cli._progress import console, progress_bar
        from ictus.conduct.demo import run_demo

        check_output_folder(out, "--out")

        with progress_bar() as cb:
            summary = run_demo(
                out, seed=seed, n_bars=bars, music_seconds=music_seconds, video=video, html=html, progress=cb
            )
        _print_summary(console(), summary)


def _print_summary(con, summary) -> None:
    from rich.table import Table

    table = Table(title="learned models (simulated, known truth)")
    for col in ("model", "cycles", "states", "fit s", "pos RMSE vs truth (mm)"):
        table.add_column(col, justify="right")
    for model, info in summary.models.items():
        table.add_row(
            str(model),
            str(info["cycles"]),
            str(info["n_states"]),
            f"{info['fit_seconds']:.3f}",
            f"{1000 * info['position_rmse_vs_truth_m']:.1f}",
        )
    con.print(table)
    music = summary.music
    if music:
        con.print(
            f"demo music: {music.get('beats_tracked')} beats tracked of {music.get('beats_true')} true, "
            f"F-measure {music.get('f_measure', float('nan')):.3f}, CMLt {music.get('cmlt', float('nan')):.3f}"
        )
    from ictus.cli._progress import esc

    con.print(f"wrote {len(summary.files)} files under {esc(summary.out)}")
