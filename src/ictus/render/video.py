"""MP4 of a beating-time gesture with the music as its audio track (paper Fig. 12), drawn fast.

The static picture (pattern outline, goal points, axes, progress-bar frame with beat ticks) is rendered once
with matplotlib/Agg; every frame is that picture plus the trail, the hand, the beat flash and the progress
fill, composited with numpy straight into an RGB array and piped raw to imageio-ffmpeg's bundled ffmpeg,
which encodes H.264 (yuv420p) and muxes the AAC audio in the same call.
"""

from __future__ import annotations

import logging
import os
import subprocess
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ictus._validate import as_float_array, positive_float
from ictus.errors import FormatError, ParameterError
from ictus.io.atomic import atomic_path
from ictus.music.types import Trajectory

logger = logging.getLogger(__name__)

Progress = Callable[[str, int, int], None] | None

_TRAIL_RGB = np.array([31, 119, 180], dtype=np.float32)
_HAND_RGB = np.array([200, 30, 30], dtype=np.float32)
#: Printed under the picture: the beat lands about 0.25 s after each stroke's extremum, as in people (paper §4).
LEAD_NOTE = "The beat falls ~0.25 s after each stroke's lowest point, as people conduct (not a delay)."
#: Printed instead when the goal points were moved to the extrema (``ictus conduct --goal-points extrema``).
EXTREMA_NOTE = "The beat falls on each stroke's lowest point (--goal-points extrema, not the paper's timing)."
_FLASH_RGB = np.array([255, 127, 14], dtype=np.float32)
_BAR_RGB = np.array([44, 160, 44], dtype=np.float32)
_TEXT_RGB = np.array([40, 40, 40], dtype=np.float32)


@dataclass(frozen=True)
class VideoInfo:
    """What :func:`render_video` wrote: path, frame count, rate (fps), duration (s), wall time (s), speed."""

    path: Path
    n_frames: int
    fps: float
    duration: float
    seconds: float
    width: int
    height: int

    @property
    def frames_per_second(self) -> float:
        """Rendering speed: frames written per wall-clock second."""
        return self.n_frames / self.seconds if self.seconds > 0 else float("inf")


def ffmpeg_exe() -> str:
    """Path of imageio-ffmpeg's bundled static ffmpeg."""
    import imageio_ffmpeg

    return imageio_ffmpeg.get_ffmpeg_exe()


def probe_media(path: str | os.PathLike) -> dict[str, Any]:
    """Duration (s), stream kinds and video size of a media file, parsed from ``ffmpeg -i`` (no ffprobe here)."""
    import re

    proc = subprocess.run([ffmpeg_exe(), "-hide_banner", "-i", str(path)], capture_output=True, text=True)
    text = proc.stderr
    m = re.search(r"Duration: (\d+):(\d+):(\d+(?:\.\d+)?)", text)
    duration = int(m[1]) * 3600 + int(m[2]) * 60 + float(m[3]) if m else float("nan")
    video = re.search(r"Stream #\S+.*?: Video: (\w+).*?, (\d{2,5})x(\d{2,5})", text)
    audio = re.search(r"Stream #\S+.*?: Audio: (\w+)", text)
    return {
        "duration": duration,
        "video_codec": video[1] if video else None,
        "width": int(video[2]) if video else None,
        "height": int(video[3]) if video else None,
        "audio_codec": audio[1] if audio else None,
    }


# -- small raster helpers ----------------------------------------------------------------------------------
def _disc(radius: float, half: int | None = None) -> np.ndarray:
    """Anti-aliased disc coverage mask, float32 in [0, 1], shape (2 half + 1,) * 2 (default half = ⌈R⌉ + 1)."""
    r_int = int(np.ceil(radius)) + 1 if half is None else half
    yy, xx = np.mgrid[-r_int : r_int + 1, -r_int : r_int + 1]
    return np.clip(radius + 0.5 - np.hypot(xx, yy), 0.0, 1.0).astype(np.float32)


def _blend(
    frame: np.ndarray, mask: np.ndarray, row: float, col: float, rgb: np.ndarray, alpha: float
) -> None:
    """Alpha-blend ``rgb`` through ``mask`` centred at (row, col) into the uint8 ``frame`` in place (clipped)."""
    h, w = mask.shape
    r0, c0 = int(row + 0.5) - h // 2, int(col + 0.5) - w // 2  # row, col >= 0 on screen: +0.5 rounds
    r1, c1 = r0 + h, c0 + w
    fh, fw = frame.shape[0], frame.shape[1]
    fr0 = r0 if r0 > 0 else 0
    fc0 = c0 if c0 > 0 else 0
    fr1 = r1 if r1 < fh else fh
    fc1 = c1 if c1 < fw else fw
    if fr0 >= fr1 or fc0 >= fc1:
        return
    a = mask[fr0 - r0 : fr1 - r0, fc0 - c0 : fc1 - c0, None] * np.float32(alpha)
    patch = frame[fr0:fr1, fc0:fc1]
    patch[...] = (patch * (1.0 - a) + rgb * a + 0.5).astype(np.uint8)


class _Glyphs:
    """Text masks for a fixed character set, rendered once with matplotlib (DejaVu Sans)."""

    def __init__(self, chars: str, px: int) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.masks: dict[str, np.ndarray] = {}
        size = int(px * 1.6)
        for ch in chars:
            fig = Figure(figsize=(size / 100, size / 100), dpi=100)
            canvas = FigureCanvasAgg(fig)
            fig.text(0.5, 0.5, ch, ha="center", va="center", fontsize=px * 0.72, fontweight="bold")
            canvas.draw()
            gray = np.asarray(canvas.buffer_rgba())[..., 0].astype(np.float32)
            mask = 1.0 - gray / 255.0
            cols = np.flatnonzero(mask.max(axis=0) > 0.02)
            mask = mask[:, cols[0] - 1 : cols[-1] + 2] if cols.size else mask[:, : size // 3]
            self.masks[ch] = mask

    def text(self, s: str) -> np.ndarray:
        return np.hstack([self.masks[c] for c in s])


# -- the static background ---------------------------------------------------------------------------------
def _background(
    width: int,
    height: int,
    xy: np.ndarray,
    outline: np.ndarray | None,
    goal_points: np.ndarray | None,
    beat_times: np.ndarray,
    beat_in_bar: np.ndarray,
    duration: float,
    title: str,
    fit: np.ndarray | None = None,
    note: str | None = LEAD_NOTE,
) -> tuple[np.ndarray, Callable[[np.ndarray], np.ndarray], tuple[int, int, int, int]]:
    """RGB background, data→pixel (row, col) transform, and the progress bar's pixel box (r0, r1, c0, c1).

    The axes fit ``xy``, ``outline`` and ``fit`` (more points, shape (k, 2): the other sections' outlines, so
    that every section's background has the same transform)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width / 100, height / 100), dpi=100)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.12, 0.28, 0.83, 0.63))
    bar = fig.add_axes((0.12, 0.105, 0.83, 0.045))
    pts = xy if outline is None else np.vstack([xy, outline])
    if fit is not None and len(fit):
        pts = np.vstack([pts, fit])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre, half = (lo + hi) / 2, max((hi - lo).max() / 2, 1e-6) * 1.12
    if outline is not None:
        ax.plot(*np.vstack([outline, outline[:1]]).T, color="0.8", lw=2.0, zorder=1)
    if goal_points is not None:
        ax.scatter(*goal_points.T, s=60, facecolors="none", edgecolors="0.55", lw=1.2, zorder=2)
        for k, (gx, gy) in enumerate(goal_points, start=1):
            ax.annotate(str(k), (gx, gy), xytext=(7, 7), textcoords="offset points", color="0.45", fontsize=9)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]", fontsize=8)
    ax.set_ylabel("y [m]", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.set_title(title, fontsize=10)
    bar.set_xlim(0, duration)
    bar.set_ylim(0, 1)
    bar.set_yticks([])
    bar.tick_params(labelsize=7)
    bar.set_xlabel("time [s]", fontsize=8, labelpad=1)
    down = beat_in_bar == 1
    bar.vlines(beat_times[~down], 0, 0.35, color="0.55", lw=0.6)
    bar.vlines(beat_times[down], 0, 0.8, color="0.25", lw=0.9)
    # the legend, and why the beat is not at the bottom of the stroke (people beat ~0.25 s after it)
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], marker="o", ls="", color=_HAND_RGB / 255, label="hand (robot target)"),
        Line2D([], [], color="0.8", lw=2.0, label="learned bar"),
        Line2D([], [], marker="o", ls="", mfc="none", mec="0.55", label="goal point k: beat k lands here"),
    ]
    fig.legend(handles=handles, loc="center", bbox_to_anchor=(0.5, 0.195), ncol=3, fontsize=6.5,
               frameon=False, handlelength=1.2, columnspacing=1.0)  # fmt: skip
    if note:
        fig.text(0.5, 0.005, note, ha="center", va="bottom", fontsize=6.5, color="0.35")
    canvas.draw()
    rgb = np.asarray(canvas.buffer_rgba())[..., :3].copy()
    h_px = rgb.shape[0]
    trans = ax.transData

    def to_pixels(points: np.ndarray) -> np.ndarray:
        disp = trans.transform(points.reshape(-1, 2))
        return np.column_stack([h_px - disp[:, 1], disp[:, 0]]).reshape(points.shape)

    x0, y0, x1, y1 = bar.get_window_extent().extents
    box = (round(h_px - y1) + 1, round(h_px - y0) - 1, round(x0) + 1, round(x1) - 1)
    return rgb, to_pixels, box


def _interp_xy(t: np.ndarray, tq: np.ndarray, xy: np.ndarray) -> np.ndarray:
    return np.stack([np.interp(tq, t, xy[:, 0]), np.interp(tq, t, xy[:, 1])], axis=-1)


def _fmt_time(seconds: float) -> str:
    s = int(seconds)
    return f"{s // 60}:{s % 60:02d}"


# -- the frames ---------------------------------------------------------------------------------------------
class FrameRenderer:
    """Draws frame ``k`` of the video (time ``k / fps``) into one reused RGB array, shape (height, width, 3).

    Everything that does not move is drawn once with matplotlib; :meth:`frame` only composites with numpy.
    """

    def __init__(
        self,
        trajectory: Trajectory,
        *,
        duration: float,
        fps: float = 30.0,
        size: tuple[int, int] = (480, 540),
        outline: np.ndarray | None = None,
        goal_points: np.ndarray | None = None,
        trail: float = 0.6,
        flash: float = 0.25,
        title: str = "ictus — beating time",
        note: str | None = LEAD_NOTE,
        patterns: list[tuple[float, str, np.ndarray, np.ndarray]] | None = None,
    ) -> None:
        self.fps = positive_float(fps, "fps")
        self.trail = positive_float(trail, "trail")
        self.flash = positive_float(flash, "flash")
        self.duration = positive_float(duration, "duration")
        width, height = (int(v) // 2 * 2 for v in size)
        if width < 64 or height < 64:
            raise ParameterError(f"size must be at least 64x64 pixels, got {size!r}")
        self.width, self.height = width, height
        self.n_frames = max(1, int(np.ceil(self.duration * self.fps - 1e-9)))
        t_traj, xy = trajectory.t, trajectory.position[:, :2]
        self.beats = trajectory.beats
        outline_xy = None if outline is None else as_float_array(outline, "outline", shape=(None, 2))
        goals = None if goal_points is None else as_float_array(goal_points, "goal_points", shape=(None, 2))
        # one background per meter section, each with its own pattern (the same axes: they fit every outline)
        sections = [(0.0, "", outline_xy, goals)]
        if patterns:
            sections = [
                (float(t0), str(label), as_float_array(o, "pattern outline", shape=(None, 2)),
                 as_float_array(gp, "pattern goal points", shape=(None, 2)))
                for t0, label, o, gp in patterns
            ]  # fmt: skip
        fit = np.vstack([sec[2] for sec in sections if sec[2] is not None] or [np.zeros((0, 2))])
        self.backgrounds = []
        for _, _, sec_outline, sec_goals in sections:
            bg, self.to_pixels, self.bar_box = _background(
                width, height, xy, sec_outline, sec_goals, self.beats.times, self.beats.beat_in_bar,
                self.duration, title, fit, note=note,
            )  # fmt: skip
            if bg.shape[:2] != (height, width):  # Agg rounds the figure size; crop or pad to the even size
                canvas = np.full((height, width, 3), 255, np.uint8)
                h, w = min(height, bg.shape[0]), min(width, bg.shape[1])
                canvas[:h, :w] = bg[:h, :w]
                bg = canvas
            self.backgrounds.append(bg)
        self.background = self.backgrounds[0]
        self.pattern_starts = np.array([sec[0] for sec in sections])
        self.pattern_labels = [sec[1] for sec in sections]
        self.frame_t = np.arange(self.n_frames) / self.fps
        n_trail = max(8, round(self.trail * 200))  # trail samples at 200 Hz
        trail_t = self.frame_t[:, None] - self.trail * (1.0 - np.arange(n_trail + 1) / n_trail)[None, :]
        self.trail_px = self.to_pixels(_interp_xy(t_traj, np.clip(trail_t, t_traj[0], t_traj[-1]), xy))
        self.visible = trail_t >= min(0.0, t_traj[0])
        self.beat_px = self.to_pixels(_interp_xy(t_traj, self.beats.times, xy))
        self.last_beat = np.searchsorted(self.beats.times, self.frame_t, side="right") - 1
        self.alphas_list = (np.linspace(0.03, 0.85, n_trail + 1) ** 1.5).tolist()
        self.trail_masks = [_disc(r) for r in np.linspace(1.0, 3.5, n_trail + 1)]
        self.hand_mask, self.ring_mask = _disc(7.0), _disc(13.0) - _disc(10.0, half=14)
        self.glyphs = _Glyphs("0123456789:/", 15)
        self.big = _Glyphs("".join(str(k) for k in range(1, 10)), 56)
        self.sig = _Glyphs("0123456789/", 28)
        self.total = _fmt_time(self.duration)
        self._frame = np.empty_like(bg)

    def hand_pixel(self, k: int) -> tuple[float, float]:
        """(row, column) of the hand's centre in frame ``k``."""
        row, col = self.trail_px[k, -1]
        return float(row), float(col)

    def pattern_at(self, t: float) -> int:
        """Index of the meter section (pattern) in use at time ``t`` (s)."""
        return max(0, int(np.searchsorted(self.pattern_starts, t, side="right")) - 1)

    def frame(self, k: int) -> np.ndarray:
        """Frame ``k`` as uint8 RGB, shape (height, width, 3); the array is reused by the next call."""
        frame = self._frame
        t = self.frame_t[k]
        section = self.pattern_at(t)
        np.copyto(frame, self.backgrounds[section])
        br0, br1, bc0, bc1 = self.bar_box
        # progress fill up to the current time
        c = bc0 + round((bc1 - bc0) * min(t / self.duration, 1.0))
        if c > bc0:
            region = frame[br0:br1, bc0:c]
            region[...] = (region * 0.55 + _BAR_RGB * 0.45).astype(np.uint8)
        # fading trail, oldest first, then the hand
        pts = self.trail_px[k].tolist()
        masks, alphas = self.trail_masks, self.alphas_list
        for j in np.flatnonzero(self.visible[k]).tolist():
            _blend(frame, masks[j], pts[j][0], pts[j][1], _TRAIL_RGB, alphas[j])
        _blend(frame, self.hand_mask, pts[-1][0], pts[-1][1], _HAND_RGB, 1.0)
        # beat flash: a ring on the goal point, the beat number and the bar tick, fading over ``flash`` s
        b = self.last_beat[k]
        if b >= 0:
            age = t - self.beats.times[b]
            if age < self.flash:
                a = 1.0 - age / self.flash
                _blend(frame, self.ring_mask, self.beat_px[b, 0], self.beat_px[b, 1], _FLASH_RGB, a)
                num = self.big.text(str(int(self.beats.beat_in_bar[b]) % 10))
                _blend(frame, num, 0.16 * self.height, 0.88 * self.width, _FLASH_RGB, a)
                bx = bc0 + round((bc1 - bc0) * self.beats.times[b] / self.duration)
                frame[br0:br1, max(bx - 1, 0) : bx + 2] = _FLASH_RGB.astype(np.uint8)
        label = self.glyphs.text(f"{_fmt_time(t)}/{self.total}")
        _blend(frame, label, 0.16 * self.height, 0.17 * self.width + label.shape[1] / 2, _TEXT_RGB, 1.0)
        meter = self.pattern_labels[section]
        if meter:  # the time signature of the pattern being beaten, under the clock
            sig = self.sig.text(meter) if set(meter) <= set(self.sig.masks) else self.glyphs.text(meter)
            _blend(frame, sig, 0.16 * self.height + 0.6 * sig.shape[0], 0.17 * self.width + sig.shape[1] / 2,
                   _TEXT_RGB, 1.0)  # fmt: skip
        return frame


# -- the video ---------------------------------------------------------------------------------------------
def render_video(
    path: str | os.PathLike,
    trajectory: Trajectory,
    *,
    audio: Any = None,
    outline: np.ndarray | None = None,
    goal_points: np.ndarray | None = None,
    fps: float = 30.0,
    size: tuple[int, int] = (480, 540),
    trail: float = 0.6,
    flash: float = 0.25,
    title: str = "ictus — beating time",
    note: str | None = LEAD_NOTE,
    patterns: list[tuple[float, str, np.ndarray, np.ndarray]] | None = None,
    crf: int = 23,
    preset: str = "veryfast",
    progress: Progress = None,
) -> VideoInfo:
    """Write an MP4 of the hand following ``trajectory`` with the music as its sound (paper Fig. 12).

    Parameters
    ----------
    path : path-like
        Output ``.mp4``; written atomically.
    trajectory : Trajectory
        Targets over the piece; the first two position columns are drawn (x right, y up), in metres.
    audio : Audio-like (``y``, ``sr``), path-like or None
        The music: a decoded signal (written to a temporary WAV for muxing) or an audio file ffmpeg reads.
        Its length sets the video's. ``None`` makes a silent video as long as the trajectory.
    outline : array, shape (m, 2), optional
        The pattern to draw behind the hand (one bar of the gesture).
    goal_points : array, shape (meter, 2), optional
        Goal-point positions, labelled 1..meter.
    fps : float
        Frames per second.
    size : (int, int)
        Width and height in pixels (rounded down to even numbers for yuv420p).
    trail, flash : float
        Length of the fading trail and of a beat's flash, in seconds.
    title : str
        Title above the pattern.
    patterns : list of (start_s, time_signature, outline (m, 2), goal_points (meter, 2)), optional
        The pattern of each meter section (a piece that changes meter): from ``start_s`` on, its outline and
        goal points are drawn instead of ``outline``/``goal_points``, and its time signature is shown under the
        clock.
    note : str or None
        One line under the picture: :data:`LEAD_NOTE` (the beat ~0.25 s after the stroke's lowest point, the
        paper's goal points) by default, :data:`EXTREMA_NOTE` for goal points at the extrema, ``None`` for none.
    crf, preset :
        libx264 quality (lower = better) and speed preset.
    progress : callable(description, completed, total), optional

    Returns
    -------
    VideoInfo

    Raises
    ------
    ParameterError
        Bad ``fps``/``size``/``trail``.
    FormatError
        The audio file has no audio stream, or ffmpeg failed (its last message is included).

    Examples
    --------
    >>> info = render_video("out.mp4", perf.trajectory, audio=perf.audio)  # doctest: +SKIP
    >>> info.frames_per_second > 90  # doctest: +SKIP
    True
    """
    fps = positive_float(fps, "fps")
    audio_file, tmpdir, duration = _audio_input(audio, float(trajectory.t[-1]))
    try:
        t0 = time.perf_counter()
        frames = FrameRenderer(
            trajectory, duration=duration, fps=fps, size=size, outline=outline, goal_points=goal_points,
            trail=trail, flash=flash, title=title, patterns=patterns, note=note,
        )  # fmt: skip
        info = encode_frames(
            path, frames.frame, n_frames=frames.n_frames, size=(frames.width, frames.height), fps=fps,
            audio_file=audio_file, crf=crf, preset=preset, progress=progress, started=t0,
        )  # fmt: skip
    finally:
        if tmpdir is not None:
            tmpdir.cleanup()
    return info


def encode_frames(
    path: str | os.PathLike,
    frame: Callable[[int], np.ndarray],
    *,
    n_frames: int,
    size: tuple[int, int],
    fps: float,
    audio_file: Path | None = None,
    crf: int = 23,
    preset: str = "veryfast",
    progress: Progress = None,
    started: float | None = None,
) -> VideoInfo:
    """Pipe ``frame(k)`` (uint8 RGB, shape (height, width, 3), even sizes) for k < n_frames to ffmpeg: an
    H.264 MP4 at ``path`` (atomically), with ``audio_file``'s first audio stream as AAC if given."""
    t0 = time.perf_counter() if started is None else started
    width, height = size
    cmd = [
        ffmpeg_exe(), "-y", "-hide_banner", "-loglevel", "error",
        "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{width}x{height}", "-r", f"{fps:g}", "-i", "pipe:0",
    ]  # fmt: skip
    if audio_file is not None:
        cmd += ["-i", str(audio_file), "-map", "0:v:0", "-map", "1:a:0", "-c:a", "aac", "-b:a", "160k"]
    cmd += ["-c:v", "libx264", "-preset", preset, "-crf", str(int(crf)), "-pix_fmt", "yuv420p"]
    cmd += ["-movflags", "+faststart", "-t", f"{n_frames / fps:.6f}"]
    with atomic_path(path, suffix=".mp4") as tmp, tempfile.TemporaryFile() as err:
        proc = subprocess.Popen([*cmd, str(tmp)], stdin=subprocess.PIPE, stderr=err)
        stdin = proc.stdin
        try:
            for k in range(n_frames):
                stdin.write(frame(k).data)
                if progress is not None and (k % 30 == 0 or k == n_frames - 1):
                    progress("rendering video", k + 1, n_frames)
            stdin.close()
        except BrokenPipeError:
            pass
        code = proc.wait()
        if code != 0:
            err.seek(0)
            msg = err.read().decode("utf-8", "replace").strip().splitlines()
            raise FormatError(
                f"ffmpeg failed writing {path} (exit {code}): {msg[-1] if msg else 'no message'}"
            )
    seconds = time.perf_counter() - t0
    info = VideoInfo(Path(path), n_frames, fps, n_frames / fps, seconds, width, height)
    logger.info(
        "wrote %s: %d frames in %.1f s (%.0f frames/s)", path, n_frames, seconds, info.frames_per_second
    )
    return info


def _audio_input(audio: Any, fallback: float) -> tuple[Path | None, Any, float]:
    """(file to mux, temporary directory to clean, duration in s) for the ``audio`` argument."""
    if audio is None:
        return None, None, fallback
    if hasattr(audio, "y") and hasattr(audio, "sr"):
        import soundfile as sf

        y = np.asarray(audio.y, dtype=np.float32)
        tmpdir = tempfile.TemporaryDirectory(prefix="ictus-video-")
        wav = Path(tmpdir.name) / "audio.wav"
        sf.write(wav, y.T if y.ndim == 2 else y, int(audio.sr), subtype="PCM_16")
        return wav, tmpdir, y.shape[-1] / float(audio.sr)
    p = Path(audio)
    if not p.is_file():
        raise FormatError(f"audio file {p} not found; pass an existing file or decoded audio")
    info = probe_media(p)
    if not np.isfinite(info["duration"]) or info["audio_codec"] is None:
        raise FormatError(f"{p}: ffmpeg finds no audio stream in it")
    return p, None, float(info["duration"])
