"""`ictus beats SONG`: track the beats of an audio file, print them with the tempo, score them against a reference."""

from __future__ import annotations

from pathlib import Path

import typer

BEAT_SUFFIXES = (".beats", ".txt", ".tsv", ".csv")


def parse_meter(text: str) -> int:
    """``"4"`` or ``"4/4"`` → 4 (beats per bar); raises :class:`~ictus.errors.ParameterError` otherwise."""
    from ictus.errors import ParameterError

    head = str(text).strip().split("/", 1)[0]
    try:
        meter = int(head)
    except ValueError:
        raise ParameterError(f"--meter must be beats per bar such as 4 or 3/4, got {text!r}") from None
    if not 1 <= meter <= 16:
        raise ParameterError(f"--meter must be between 1 and 16 beats per bar, got {text!r}")
    return meter


def register(app: typer.Typer) -> None:
    """Add the ``beats`` command to ``app``."""

    @app.command("beats")
    def beats_command(
        song: Path = typer.Argument(..., help="Audio file (WAV, FLAC, OGG, MP3)."),
        reference: Path | None = typer.Option(
            None, "--reference", "-r", help="Reference beat file (one time per line, or 'time beat_in_bar')."
        ),
        meter: str = typer.Option("4", "--meter", "-m", help="Beats per bar: 2, 3, 4 (or 2/4, 3/4, 4/4)."),
        first_downbeat: float | None = typer.Option(
            None, "--first-downbeat", help="Time (s) of a downbeat; overrides the estimated bar phase."
        ),
        out: Path | None = typer.Option(
            None, "--out", "-o", help="Write the beats here ('time<TAB>beat_in_bar')."
        ),
        min_bpm: float = typer.Option(40.0, "--min-bpm", help="Slowest beat tempo to consider (BPM)."),
        max_bpm: float = typer.Option(200.0, "--max-bpm", help="Fastest beat tempo to consider (BPM)."),
        limit: int = typer.Option(16, "--limit", help="Beats to list in the table (0 = all)."),
    ) -> None:
        """Track beats (tempo-following, at the conducting level) and print them with the local tempo."""
        import numpy as np

        from ictus.cli._checks import check_output_file
        from ictus.cli._progress import console, esc, progress_bar
        from ictus.io.atomic import refuse_overwrite_inputs
        from ictus.music.audio import load_audio
        from ictus.music.beatfile import read_beats, write_beats
        from ictus.music.beats import track_beats
        from ictus.music.evaluate import evaluate_beats

        n_meter = parse_meter(meter)
        if out is not None:  # naming an input as the output is the more important mistake to report
            refuse_overwrite_inputs(out, [song, *([reference] if reference else [])])
        check_output_file(out, "--out", BEAT_SUFFIXES)
        ref = read_beats(reference, meter=n_meter) if reference is not None else None
        audio = load_audio(song)
        if first_downbeat is not None and first_downbeat > audio.duration:
            from ictus.errors import ParameterError

            raise ParameterError(
                f"--first-downbeat {first_downbeat:g} s is after the end of {song.name} ({audio.duration:.2f} s); "
                "give the time of a downbeat inside the piece"
            )
        with progress_bar() as cb:
            beats = track_beats(
                y=audio.y,
                sr=audio.sr,
                meter=n_meter,
                first_downbeat=first_downbeat,
                min_bpm=min_bpm,
                max_bpm=max_bpm,
                progress=cb,
            )
        scores = None
        min_beat_time = 5.0
        if ref is not None:
            # mir_eval ignores the first 5 s; a clip whose reference ends sooner is scored on all its beats
            if int(np.sum(ref.times >= min_beat_time)) < 2:
                min_beat_time = 0.0
            scores = evaluate_beats(ref.times, beats.times, min_beat_time=min_beat_time)
        if out is not None:
            write_beats(out, beats, header=f"beats of {song.name} tracked by ictus ({n_meter} per bar)")

        from rich.table import Table

        con = console()
        bpm = beats.tempo_bpm
        con.print(
            f"[bold]{esc(song.name)}[/]: {audio.duration:.1f} s, {beats.n_beats} beats, "
            f"tempo {np.median(bpm):.1f} BPM (range {bpm.min():.1f}–{bpm.max():.1f}), "
            f"{n_meter} per bar, confidence {beats.confidence:.2f}"
        )
        con.print(
            f"octave decision: {esc(beats.metadata.get('octave'))}; bar phase {esc(beats.metadata.get('bar_phase_source'))}; "
            f"{100 * beats.metadata.get('snapped_fraction', 0.0):.0f}% of beats snapped to an onset"
        )
        table = Table(title="beats" if limit == 0 or beats.n_beats <= limit else f"first {limit} beats")
        table.add_column("#", justify="right")
        table.add_column("time (s)", justify="right")
        table.add_column("beat in bar", justify="right")
        table.add_column("local tempo (BPM)", justify="right")
        local = np.interp(beats.times, beats.tempo_times, beats.tempo_bpm)
        shown = beats.n_beats if limit <= 0 else min(limit, beats.n_beats)
        for i in range(shown):
            table.add_row(
                str(i + 1), f"{beats.times[i]:.3f}", str(int(beats.beat_in_bar[i])), f"{local[i]:.1f}"
            )
        con.print(table)
        if scores is not None:
            scope = "beats after 5 s" if min_beat_time > 0 else "all beats: reference ends before 5 s"
            score_table = Table(title=f"against {esc(reference.name)} (mir_eval, {scope})")
            for name in ("F-measure", "Cemgil", "CMLt", "AMLt"):
                score_table.add_column(name, justify="right")
            score_table.add_row(*(f"{scores[k]:.3f}" for k in ("f_measure", "cemgil", "cmlt", "amlt")))
            con.print(score_table)
        if out is not None:
            con.print(f"wrote {esc(out)}")
