"""Write every output file of one :class:`~ictus.conduct.Performance` into a folder.

Used by ``ictus conduct`` and by the demo: ``trajectory.csv``, ``beats.txt``, ``targets.json``, the Fig. 13
plot, the MP4 and, on request, the web player.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the CLI imports the file names below without loading the pipeline
    from ictus.conduct.offline import Performance, Progress

TRAJECTORY_CSV = "trajectory.csv"
BEATS_TXT = "beats.txt"
TARGETS_JSON = "targets.json"
FIGURE_PNG = "fig13_mapping.png"
VIDEO_MP4 = "conduct.mp4"


def write_outputs(
    folder: Path,
    perf: Performance,
    *,
    song: Path,
    fps: float = 30.0,
    video: bool = True,
    html: bool = False,
    progress: Progress = None,
):
    """Every output file of one performance into ``folder``; returns the VideoInfo (or None)."""
    from ictus.music.beatfile import write_beats
    from ictus.render.conduct_figures import plot_goal_mapping
    from ictus.robot.export import write_targets_csv, write_targets_json

    traj = perf.trajectory
    write_targets_csv(folder / TRAJECTORY_CSV, traj)
    write_beats(folder / BEATS_TXT, perf.beats, header=f"beats used by ictus conduct for {song.name} "
                f"({perf.beats.source}); columns: time_s beat_in_bar")  # fmt: skip
    write_targets_json(folder / TARGETS_JSON, traj)
    fig_gesture, fig_traj = perf.first_section()  # Fig. 13 maps one pattern: the first section's
    plot_goal_mapping(
        folder / FIGURE_PNG, fig_gesture, fig_traj,
        title=f"{song.name}: goal-point mapping (Fig. 13), {perf.patterns[0]['time_signature']}",
    )  # fmt: skip
    patterns = ", ".join(f"{p['time_signature']} {p['model']}" for p in perf.patterns)
    title = f"ictus — {song.name} — {patterns}"
    info = None
    if video:
        from ictus.music.audio import load_audio
        from ictus.render.video import EXTREMA_NOTE, LEAD_NOTE, render_video

        sound = load_audio(song, mono=False)  # the analysis' own decoder (in sync with the beats), in stereo
        extrema = perf.gesture.metadata.get("goal_points") == "extrema"
        drawn = [
            (p["start_s"], p["time_signature"], p["outline"][:, :2], p["goal_points"][:, :2])
            for p in perf.pattern_outlines()
        ]
        info = render_video(
            folder / VIDEO_MP4, traj, audio=sound, outline=perf.outline()[:, :2],
            goal_points=perf.goal_points()[:, :2], fps=fps, title=title, patterns=drawn, progress=progress,
            note=EXTREMA_NOTE if extrema else LEAD_NOTE,
        )  # fmt: skip
    if html:
        from ictus.render.player import write_player

        write_player(folder, [perf], audio_path=song, title=title)
    return info
