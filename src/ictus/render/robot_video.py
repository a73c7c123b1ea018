"""MP4 of the simulated arm conducting, with the music and the beat flashes (like conduct.mp4).

Each frame is a software-rendered picture of the arm (any callable ``image(q)``), plus, composited with numpy:
the hand target's fading trail, the beat flash (a ring on the goal point and the beat number), a progress bar
with a tick per beat and a clock. Encoding and muxing are :func:`ictus.render.video.encode_frames`'.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable

import numpy as np

from ictus._validate import positive_float
from ictus.music.types import Beats
from ictus.render.video import (
    _BAR_RGB,
    _FLASH_RGB,
    _HAND_RGB,
    _TEXT_RGB,
    _TRAIL_RGB,
    Progress,
    VideoInfo,
    _audio_input,
    _blend,
    _disc,
    _fmt_time,
    _Glyphs,
    encode_frames,
)

BAR_PX = 36  # height of the progress strip under the picture


def render_robot_video(
    path: str | os.PathLike,
    *,
    t: np.ndarray,
    q: np.ndarray,
    hand: np.ndarray,
    target: np.ndarray,
    beats: Beats,
    image: Callable[[np.ndarray], np.ndarray],
    to_pixels: Callable[[np.ndarray], np.ndarray],
    audio=None,
    fps: float = 30.0,
    trail: float = 0.6,
    flash: float = 0.25,
    progress: Progress = None,
) -> VideoInfo:
    """Write the video of the arm following ``q`` (n, n_joints) at times ``t`` (n,).

    Parameters
    ----------
    hand, target : arrays, shape (n, 3)
        The simulated hand and its target (m), drawn as a red dot and a blue trail.
    beats : Beats
        Beat times (s) and numbers for the flashes and the bar ticks.
    image : callable(q) -> uint8 array (height, width, 3)
        Renders the arm at joint angles q.
    to_pixels : callable(points (..., 3)) -> (..., 2) (row, col)
        The camera's projection.
    audio : path-like, Audio-like or None
        The music (its length sets the video's); ``None``: silent, as long as ``t``.
    """
    fps = positive_float(fps, "fps")
    audio_file, tmpdir, duration = _audio_input(audio, float(t[-1]))
    try:
        t0 = time.perf_counter()
        n_frames = max(1, int(np.ceil(duration * fps - 1e-9)))
        frame_t = np.arange(n_frames) / fps
        first = image(q[0])
        h, w = first.shape[:2]
        height = h + BAR_PX
        n_trail = max(8, round(trail * 100))
        trail_t = frame_t[:, None] - trail * (1.0 - np.arange(n_trail + 1) / n_trail)[None, :]
        trail_t = np.clip(trail_t, t[0], t[-1])

        def interp(series: np.ndarray, tq: np.ndarray) -> np.ndarray:
            return np.stack([np.interp(tq, t, series[:, i]) for i in range(series.shape[1])], axis=-1)

        trail_px = to_pixels(interp(target, trail_t))  # (frames, n_trail + 1, 2)
        hand_px = to_pixels(interp(hand, frame_t))
        beat_px = to_pixels(interp(target, beats.times))
        idx = np.clip(np.searchsorted(t, frame_t), 0, t.size - 1)
        last_beat = np.searchsorted(beats.times, frame_t, side="right") - 1
        trail_masks = [_disc(r) for r in np.linspace(1.0, 3.0, n_trail + 1)]
        alphas = (np.linspace(0.05, 0.8, n_trail + 1) ** 1.5).tolist()
        hand_mask, ring = _disc(6.0), _disc(13.0) - _disc(10.0, half=14)
        glyphs, big = _Glyphs("0123456789:/", 14), _Glyphs("123456789", 48)
        strip = np.full((BAR_PX, w, 3), 250, np.uint8)
        c0, c1 = 10, w - 10
        r0, r1 = 8, BAR_PX - 12
        strip[r0 - 1 : r1 + 1, c0 - 1 : c1 + 1] = 120
        strip[r0:r1, c0:c1] = 255
        for tb, bib in zip(beats.times.tolist(), beats.beat_in_bar.tolist(), strict=True):
            col = c0 + round((c1 - c0) * min(tb / duration, 1.0))
            strip[r1 - (r1 - r0 if bib == 1 else (r1 - r0) // 2) : r1, col] = 60 if bib == 1 else 150
        total = _fmt_time(duration)
        canvas = np.empty((height, w, 3), np.uint8)

        def frame(k: int) -> np.ndarray:
            canvas[:h] = image(q[idx[k]])
            canvas[h:] = strip
            tk = frame_t[k]
            pts = trail_px[k].tolist()
            for j in range(n_trail + 1):
                _blend(canvas, trail_masks[j], pts[j][0], pts[j][1], _TRAIL_RGB, alphas[j])
            _blend(canvas, hand_mask, hand_px[k, 0], hand_px[k, 1], _HAND_RGB, 1.0)
            fill = c0 + round((c1 - c0) * min(tk / duration, 1.0))
            if fill > c0:
                region = canvas[h + r0 : h + r1, c0:fill]
                region[...] = (region * 0.55 + _BAR_RGB * 0.45).astype(np.uint8)
            b = last_beat[k]
            if b >= 0 and tk - beats.times[b] < flash:
                a = 1.0 - (tk - beats.times[b]) / flash
                _blend(canvas, ring, beat_px[b, 0], beat_px[b, 1], _FLASH_RGB, a)
                num = big.text(str(int(beats.beat_in_bar[b]) % 10))
                _blend(canvas, num, 0.14 * h, 0.9 * w, _FLASH_RGB, a)
                bx = c0 + round((c1 - c0) * min(beats.times[b] / duration, 1.0))
                canvas[h + r0 : h + r1, max(bx - 1, 0) : bx + 2] = _FLASH_RGB.astype(np.uint8)
            label = glyphs.text(f"{_fmt_time(tk)}/{total}")
            _blend(canvas, label, 0.08 * h, 12 + label.shape[1] / 2, _TEXT_RGB, 1.0)
            return canvas

        return encode_frames(
            path, frame, n_frames=n_frames, size=(w, height), fps=fps, audio_file=audio_file,
            progress=progress, started=t0,
        )  # fmt: skip
    finally:
        if tmpdir is not None:
            tmpdir.cleanup()
