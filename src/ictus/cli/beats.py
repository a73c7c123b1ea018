"""`ictus beats SONG`: track the beats of an audio file, print them with the tempo, score them against a reference."""

from __future__ import annotations

import math
from pathlib import Path

import typer

BEAT_SUFFIXES = (".beats", ".txt", ".tsv", ".csv")


def parse_meter(text: str | None):
    """``"3/4"``, ``"6/8"``, ``"4"`` (= 4/4) → :class:`ictus.meter.TimeSignature`; ``None`` or ``"auto"`` → ``None``."""
    if text is None or str(text).strip().lower() == "auto":
        return None
    from ictus.meter import parse_meter as parse

    return parse(text, name="--meter")


def describe_octave(beats) -> str:
    """The tempo-octave decision and the evidence it rests on, in one line."""
    from ictus.music import beats as tracker
    from ictus.music import octave, tempo

    meta = beats.metadata
    parts = []
    for i, ev in enumerate(meta.get("octave_evidence", [])):
        where = "piece"
        if i > 0:
            a, b = meta["octave_sections"][i - 1]
            where = f"section {'start' if not math.isfinite(a) else f'{a:.1f} s'}–{'end' if not math.isfinite(b) else f'{b:.1f} s'}"
        items = ", ".join(f"{k.replace('_', ' ')} {v:.2f}" for k, v in ev.items() if math.isfinite(v))
        parts.append(f"{where}: {items or 'too few beats to check'}")
    for a, b, factor in meta.get("tempo_moves", []):
        parts.append(f"tempo path moved x{factor:.2f} at {a:.1f}–{b:.1f} s")
    rule = (
        f"doubled if double ratio >= {octave.DOUBLE_THRESHOLD:.2f}, halved if parity ratio < "
        f"{octave.HALVE_THRESHOLD:.2f} (unless a metronome, or compound >= {octave.COMPOUND_MIN:.2f}: beats in "
        f"threes, or <= -{octave.DIVIDED_MIN:.2f}: beats in twos; below {octave.BARE_HALVE_THRESHOLD:.2f} for bare beats "
        f"from {octave.THIRD_MIN_BPM:.0f} BPM); doubled (bars) if the faster beats fit the bar "
        f"templates by >= {tracker.BAR_FIT_DOUBLE:.2f} "
        f"nats/beat; sections cut where the path jumps, each of >= {octave.MIN_SECTION_BEATS} beats or "
        f">= {octave.MIN_SECTION_SECONDS:.0f} s, leave the piece's level only beyond these by {octave.SECTION_MARGIN:.2f} (or within them, for "
        f"the level nearer the previous section's tempo when the path lands over 3:2 from it); sections "
        f"an octave apart (±{100 * octave.OCTAVE_TOLERANCE:.0f} %) are put on one level, the one nearer the tempo prior; "
        f"the path is moved by 3:2 where for >= {tempo.HEMIOLA_MIN_S:.0f} s its salience is <= {tempo.HEMIOLA_PATH:.2f} "
        f"and that at 3:2 or 2:3 of it >= {tempo.HEMIOLA_ALT:.2f}"
    )
    return f"octave decision: {meta.get('octave')} ({'; '.join(parts)}; rule: {rule})"


def describe_meter(beats) -> str:
    """The meter sections with their confidences, in one line."""
    meta = beats.metadata
    secs = meta.get("meter_sections") or [(0.0, f"{beats.meter}/4")]
    confs = meta.get("meter_section_confidence") or [beats.confidence] * len(secs)
    where = ", ".join(
        f"{label} from {t0:.1f} s (confidence {c:.2f})" for (t0, label), c in zip(secs, confs, strict=True)
    )
    return f"meter ({meta.get('meter_source', 'given')}): {where}"


def register(app: typer.Typer) -> None:
    """Add the ``beats`` command to ``app``."""

    @app.command("beats")
    def beats_command(
        song: Path = typer.Argument(..., help="Audio file (WAV, FLAC, OGG, MP3)."),
        reference: Path | None = typer.Option(
            None, "--reference", "-r", help="Reference beat file (one time per line, or 'time beat_in_bar')."
        ),
        meter: str | None = typer.Option(
            None,
            "--meter",
            help="Time signature: 2/4, 3/4, 4/4, 6/8 (an int N is N/4); default: detected.",
        ),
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
        from ictus.errors import ParameterError
        from ictus.io.atomic import refuse_overwrite_inputs
        from ictus.music.audio import load_audio
        from ictus.music.beatfile import read_beats, write_beats
        from ictus.music.beats import track_beats
        from ictus.music.evaluate import evaluate_beats

        given = parse_meter(meter)
        n_meter = given.beats if given is not None else 4
        if limit < 0:
            raise ParameterError(f"--limit must be 0 (all beats) or a positive number of beats, got {limit}")
        if out is not None:  # naming an input as the output is the more important mistake to report
            refuse_overwrite_inputs(out, [song, *([reference] if reference else [])])
        check_output_file(out, "--out", BEAT_SUFFIXES)
        ref = read_beats(reference, meter=n_meter) if reference is not None else None
        audio = load_audio(song)
        if first_downbeat is not None and first_downbeat > audio.duration:
            raise ParameterError(
                f"--first-downbeat {first_downbeat:g} s is after the end of {song.name} ({audio.duration:.2f} s); "
                "give the time of a downbeat inside the piece"
            )
        import warnings

        from ictus.errors import QualityWarning

        with progress_bar() as cb, warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", QualityWarning)
            beats = track_beats(
                y=audio.y,
                sr=audio.sr,
                meter=given,
                first_downbeat=first_downbeat,
                min_bpm=min_bpm,
                max_bpm=max_bpm,
                progress=cb,
            )
        scores = None
        min_beat_time = 5.0
        if ref is not None:
            from ictus.music.evaluate import check_reference

            check_reference(ref.times, audio.duration, source=str(reference))
            # mir_eval ignores the first 5 s; a clip whose reference ends sooner is scored on all its beats
            if int(np.sum(ref.times >= min_beat_time)) < 2:
                min_beat_time = 0.0
            scores = evaluate_beats(ref.times, beats.times, min_beat_time=min_beat_time)
        if out is not None:
            secs = "; ".join(f"{label} from {t0:.3f} s" for t0, label in beats.metadata["meter_sections"])
            write_beats(
                out,
                beats,
                header=f"beats of {song.name} tracked by ictus; meter {secs}\ncolumns: time_s beat_in_bar",
            )

        from rich.table import Table

        con = console()
        for w in caught:
            if issubclass(w.category, QualityWarning):
                con.print(f"[yellow]warning:[/] {esc(str(w.message))}")
            else:  # not ours to judge: pass it on
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        bpm = beats.tempo_bpm
        con.print(
            f"[bold]{esc(song.name)}[/]: {audio.duration:.1f} s, {beats.n_beats} beats, "
            f"tempo {np.median(bpm):.1f} BPM (range {bpm.min():.1f}–{bpm.max():.1f}), "
            f"meter {beats.metadata['time_signature']}, confidence {beats.confidence:.2f}"
        )
        con.print(describe_meter(beats))
        con.print(describe_octave(beats))
        ratio = beats.metadata.get("subdivision_ratio", float("nan"))
        con.print(
            f"bar phase {esc(beats.metadata.get('bar_phase_source'))}; beats placed with tightness "
            f"{beats.metadata.get('tightness', 400.0):g} (off-beats/beats {ratio:.2f}); "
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
