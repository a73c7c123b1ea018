"""`ictus conduct`: beat time to a piece of music with a learned gesture; write targets, Fig. 13 and a video."""

from __future__ import annotations

from pathlib import Path

import typer

from ictus.conduct.outputs import BEATS_TXT, FIGURE_PNG, TARGETS_JSON, TRAJECTORY_CSV, VIDEO_MP4

MAX_FPS = 240.0  # video frames per second
PLAYER_FILES = ("index.html",)  # the rest of the player folder is listed by write_player itself


def parse_meter(text: str | None):
    """``"4/4"``, ``"6/8"`` or ``"4"`` → :class:`ictus.meter.TimeSignature`; ``None`` stays ``None``."""
    if text is None:
        return None
    from ictus.meter import parse_meter as parse

    return parse(text, name="--meter")


def register(app: typer.Typer) -> None:
    """Add the command(s) of this module to ``app``."""

    @app.command(
        "conduct",
        short_help="Conduct a piece of music with a learned gesture (targets, Fig. 13, video, player).",
    )
    def conduct_cmd(
        song: Path = typer.Argument(..., help="The music: WAV, FLAC, OGG or MP3."),
        gesture: list[Path] | None = typer.Option(
            None,
            "--gesture",
            "-g",
            help="Learned gesture JSON (ictus learn); once per meter, or a folder of them. Default: the "
            "built-in gesture of each detected meter (2/4, 3/4, 4/4, 6/8).",
        ),
        out: Path = typer.Option(
            ..., "--out", "-o", help="Output folder (created; files in it are replaced)."
        ),
        beats: Path | None = typer.Option(None, "--beats", help="Beat file to use instead of tracking."),
        meter: str | None = typer.Option(
            None,
            "--meter",
            help="Time signature: 2/4, 3/4, 4/4, 6/8 (default: a single gesture's, else detected per section).",
        ),
        first_downbeat: float | None = typer.Option(None, "--first-downbeat", help="Time (s) of a downbeat."),
        timing: str = typer.Option("linear", "--timing", help="Time mapping: linear (paper) or smooth (C¹)."),
        rate: float = typer.Option(100.0, "--rate", help="Trajectory sampling rate (Hz)."),
        fps: float = typer.Option(30.0, "--fps", help="Video frame rate."),
        no_video: bool = typer.Option(False, "--no-video", help="Skip the MP4."),
        no_loudness: bool = typer.Option(False, "--no-loudness", help="Keep the amplitude constant."),
        goal_points: str = typer.Option(
            "beats",
            "--goal-points",
            help="beats: the beat lands ~0.25 s after each stroke's extremum, as people conduct (paper); "
            "extrema: the extremum lands on the beat (beyond the paper).",
        ),
        html: bool = typer.Option(
            False, "--html", help="Also write the web player (index.html) into the folder."
        ),
    ) -> None:
        """Conduct SONG with a learned gesture: trajectory.csv, beats.txt, targets.json, Fig. 13 and conduct.mp4."""
        import numpy as np

        from ictus._validate import positive_float
        from ictus.cli._progress import console, esc, progress_bar
        from ictus.conduct.offline import MAX_RATE, MIN_RATE, conduct, load_gesture
        from ictus.conduct.outputs import write_outputs
        from ictus.errors import ParameterError
        from ictus.io.atomic import atomic_folder, refuse_overwrite_inputs
        from ictus.robot.pd import simulate_pd

        # -- validate everything before anything is written ------------------------------------------------
        if timing not in ("linear", "smooth"):
            raise ParameterError(f"--timing must be linear or smooth, got {timing!r}")
        if goal_points not in ("beats", "extrema"):
            raise ParameterError(f"--goal-points must be beats or extrema, got {goal_points!r}")
        if not MIN_RATE <= positive_float(rate, "--rate") <= MAX_RATE:
            raise ParameterError(f"--rate must be between {MIN_RATE:g} and {MAX_RATE:g} Hz, got {rate:g}")
        if positive_float(fps, "--fps") > MAX_FPS:
            raise ParameterError(f"--fps must be at most {MAX_FPS:g} frames per second, got {fps:g}")
        from ictus.cli._checks import check_output_folder

        check_output_folder(out, "--out")
        gestures = list(gesture or [])
        if len(gestures) == 1 and not gestures[0].is_dir():
            chosen = gestures[0]
            load_gesture(chosen)  # readable before anything is written
        elif gestures:
            from ictus.conduct.meters import gestures_by_meter

            chosen = gestures_by_meter(gestures)
        else:
            chosen = None
        m = parse_meter(meter) if meter is not None else None
        if out.exists() and not out.is_dir():
            raise ParameterError(f"--out {out} exists and is not a folder; choose another output folder")
        names = [TRAJECTORY_CSV, BEATS_TXT, TARGETS_JSON, FIGURE_PNG]
        if not no_video:
            names.append(VIDEO_MP4)
        if html:
            names += [*PLAYER_FILES, "audio" + song.suffix.lower()]
        inputs = [song, *gestures, *([beats] if beats is not None else [])]
        for name in names:
            refuse_overwrite_inputs(out / name, inputs)

        con = console()
        # the folder is written as a whole: a temporary folder beside it, swapped in at the end (or discarded)
        with progress_bar() as cb, atomic_folder(out, command="ictus conduct", inputs=inputs) as tmp:
            perf = conduct(
                song, chosen, beats=beats, meter=m, first_downbeat=first_downbeat, timing=timing, rate=rate,
                loudness=not no_loudness, goal_points=goal_points, progress=cb,
            )  # fmt: skip
            video_info = write_outputs(
                tmp, perf, song=song, fps=fps, video=not no_video, html=html, progress=cb
            )
            names = sorted(p.name for p in tmp.iterdir())

        b = perf.beats
        bpm = b.tempo_bpm
        tempo = f"{bpm.min():.0f}–{bpm.max():.0f} BPM (median {np.median(bpm):.0f})" if bpm.size else "n/a"
        err = perf.goal_error[np.isfinite(perf.goal_error)]
        con.print(f"[bold]{esc(song.name)}[/]: {perf.duration:.1f} s, {b.n_beats} beats ({b.source}, confidence "
                  f"{b.confidence:.2f}), meter {perf.meter_label}, tempo {tempo}")  # fmt: skip
        for p in perf.patterns:
            con.print(f"pattern from {p['start_s']:.1f} s: {p['time_signature']} ({esc(p['model'])})")
        con.print(
            f"goal points: at every one of {err.size} beats the trajectory is within "
            f"{(err.max() if err.size else float('nan')) * 1000:.3g} mm of the gesture's goal point "
            f"(gain-scaled; {perf.trajectory.rate:g} Hz samples)"
        )
        con.print(f"timing {perf.timing}, loudness {'on' if not no_loudness else 'off'}, "
                  f"gain {perf.trajectory.gain.min():.2f}–{perf.trajectory.gain.max():.2f}")  # fmt: skip
        if video_info is not None:
            con.print(f"video: {video_info.n_frames} frames at {fps:g} fps in {video_info.seconds:.1f} s "
                      f"({video_info.frames_per_second:.0f} frames/s)")  # fmt: skip
        pd = simulate_pd(perf.trajectory.t, perf.trajectory.position, perf.trajectory.velocity)
        con.print(f"robot check (Eq. 1 point mass, κp={pd.kappa_p:g}/s², κv={pd.kappa_v:g}/s): tracking RMSE "
                  f"{pd.rmse * 1000:.2f} mm, max {pd.max_error * 1000:.2f} mm")  # fmt: skip
        con.print(f"wrote {esc(out)}/: {esc(', '.join(names))}")
