"""Video rendering speed: a 3-minute synthesised piece at 30 fps, conducted by the learned model-1 gesture.

Run: ``.venv/bin/python benchmarks/bench_video.py`` → ``benchmarks/results/bench_video.json``.
Goal (ANCHORS.md): a 3-minute piece at 30 fps in under 60 s (naive matplotlib redraws: ~20 frames/s).
"""

from __future__ import annotations

import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results" / "bench_video.json"
FIGURES = Path(__file__).resolve().parent.parent / "docs" / "figures"


def learned_gesture():
    """The model-1 gesture learned from simulated demonstrations (what ``make demo`` uses)."""
    from ictus.learn.generaliser import KeypointGeneraliser
    from ictus.preprocess import preprocess
    from ictus.simulate import simulate

    return (
        KeypointGeneraliser(random_state=0).fit(preprocess(simulate(model=1, n_bars=20).recording)).gesture_
    )


def main(duration: float = 180.0, fps: float = 30.0) -> dict:
    import soundfile as sf

    from ictus.conduct import conduct
    from ictus.music.synth import synthesise_demo
    from ictus.render.video import probe_media, render_video

    gesture = learned_gesture()
    demo = synthesise_demo(duration=duration, sr=22050, random_state=0)
    with tempfile.TemporaryDirectory() as tmp:
        wav = Path(tmp) / "demo.wav"
        sf.write(wav, demo.y, demo.sr)
        perf = conduct(wav, gesture, beats=demo.beats)
        t0 = time.perf_counter()
        info = render_video(Path(tmp) / "bench.mp4", perf.trajectory, audio=perf.audio, fps=fps,
                            outline=perf.outline()[:, :2], goal_points=perf.goal_points()[:, :2])  # fmt: skip
        wall = time.perf_counter() - t0
        probe = probe_media(info.path)
        size = info.path.stat().st_size
    # a still for the docs: the frame just after a beat, with its flash
    from matplotlib.image import imsave

    from ictus.render.video import FrameRenderer

    frames = FrameRenderer(perf.trajectory, duration=perf.duration, fps=fps, outline=perf.outline()[:, :2],
                           goal_points=perf.goal_points()[:, :2], title="ictus — synthesised demo, model 1")  # fmt: skip
    k = int(np.ceil(perf.beats.times[41] * fps))
    FIGURES.mkdir(parents=True, exist_ok=True)
    imsave(FIGURES / "conduct_video_frame.png", frames.frame(k))
    result = {
        "benchmark": "bench_video",
        "piece_s": duration,
        "fps": fps,
        "frames": info.n_frames,
        "size_px": [info.width, info.height],
        "wall_s": round(wall, 2),
        "frames_per_s": round(info.n_frames / wall, 1),
        "x_real_time": round(duration / wall, 2),
        "goal_s": 60.0,
        "meets_goal": wall < 60.0,
        "mp4_bytes": size,
        "mp4_duration_s": probe["duration"],
        "streams": [probe["video_codec"], probe["audio_codec"]],
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, shared and loaded",
        "python": sys.version.split()[0],
    }
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(result, indent=1) + "\n")
    return result


if __name__ == "__main__":
    print(json.dumps(main(), indent=1))
