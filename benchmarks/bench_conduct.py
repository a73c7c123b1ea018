"""Conducting speed and memory: beat tracking + loudness + adaptation of a 3-minute synthesised piece.

Also measures the peak jerk at tempo changes under linear and smooth timing and draws the figures in
``docs/figures/``. Run: ``.venv/bin/python -m benchmarks.bench_conduct`` → ``benchmarks/results/bench_conduct.json``.
"""

from __future__ import annotations

import json
import os
import platform
import resource
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results" / "bench_conduct.json"
FIGURES = ROOT / "docs" / "figures"


def _timed(fn, *args, **kwargs):
    """Wall time of one untraced call, then peak traced memory (MiB) of a second call under tracemalloc.

    Timing under tracemalloc is wrong by up to 10× for code that allocates many small objects (imports,
    Python loops), which is how an earlier version of this benchmark reported 8.4 s for beat tracking.
    """
    t0 = time.perf_counter()
    out = fn(*args, **kwargs)
    wall = time.perf_counter() - t0
    tracemalloc.start()
    fn(*args, **kwargs)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return out, wall, peak / 2**20


COLD = """
import json, sys, time
t0 = time.perf_counter()
from ictus.music.audio import load_audio
from ictus.music.beats import track_beats
from ictus.music.loudness import loudness_envelope
audio = load_audio(sys.argv[1])
t1 = time.perf_counter()
beats = track_beats(y=audio.y, sr=audio.sr, meter=4)
t2 = time.perf_counter()
loudness_envelope(y=audio.y, sr=audio.sr, smooth_s=2.0)
t3 = time.perf_counter()
print(json.dumps({"import_and_load_s": t1 - t0, "track_beats_s": t2 - t1, "loudness_s": t3 - t2, "total_s": t3 - t0}))
"""


def cold_process(wav: Path) -> dict[str, float]:
    """Import + load + track + loudness in a fresh interpreter (what one ``ictus conduct`` run pays)."""
    import subprocess

    out = subprocess.run([sys.executable, "-c", COLD, str(wav)], capture_output=True, text=True, check=True)
    return {k: round(v, 3) for k, v in json.loads(out.stdout.strip().splitlines()[-1]).items()}


def step_tempo_beats():
    """Abrupt tempo changes 100 → 130 → 70 → 100 BPM, 8 beats each (the worst case for linear timing)."""
    from ictus.music.types import Beats

    ibi = np.r_[np.full(8, 0.6), np.full(8, 60 / 130), np.full(8, 60 / 70), np.full(8, 0.6)]
    times = 0.5 + np.r_[0.0, np.cumsum(ibi)]
    return Beats(times=times, beat_in_bar=np.arange(times.size) % 4 + 1, meter=4, source="file")


def main(duration: float = 180.0) -> dict:
    import soundfile as sf

    from ictus.conduct.adapt import adapt
    from ictus.music.audio import load_audio
    from ictus.music.beats import track_beats
    from ictus.music.evaluate import evaluate_beats
    from ictus.music.loudness import loudness_envelope
    from ictus.music.synth import synthesise_demo
    from ictus.render.conduct_figures import plot_goal_mapping, plot_timing_jerk
    from ictus.robot.pd import simulate_pd, timing_jerk

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_video import learned_gesture

    gesture = learned_gesture()
    demo = synthesise_demo(duration=duration, sr=22050, random_state=0)
    stages: dict[str, dict[str, float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        wav = Path(tmp) / "demo.wav"
        sf.write(wav, demo.y, demo.sr)
        audio, w, m = _timed(load_audio, wav)
        stages["load_audio"] = {"wall_s": w, "peak_mib": m}
        cold = cold_process(wav)
    track_beats(y=audio.y[: 10 * audio.sr], sr=audio.sr)  # warm-up (first-call costs are in `cold`)
    beats, w, m = _timed(track_beats, y=audio.y, sr=audio.sr, meter=4)
    stages["track_beats"] = {"wall_s": w, "peak_mib": m}
    loud, w, m = _timed(loudness_envelope, y=audio.y, sr=audio.sr, smooth_s=2.0)
    stages["loudness"] = {"wall_s": w, "peak_mib": m}

    def gain(t):
        return loud.gain(t, min_gain=0.6, max_gain=1.0)

    for timing in ("linear", "smooth"):
        for rate in (100.0, 1000.0):
            _traj, w, m = _timed(
                adapt, gesture, beats, rate=rate, timing=timing, gain=gain, t_end=audio.duration
            )
            stages[f"adapt_{timing}_{rate:g}Hz"] = {"wall_s": w, "peak_mib": m}
    traj1k = adapt(gesture, beats, rate=1000.0, gain=gain, t_end=audio.duration)
    pd, w, m = _timed(simulate_pd, traj1k.t, traj1k.position, traj1k.velocity)
    stages["pd_1kHz"] = {"wall_s": w, "peak_mib": m}
    core = ("load_audio", "track_beats", "loudness", "adapt_linear_100Hz")
    total = sum(stages[k]["wall_s"] for k in core)
    scores = evaluate_beats(demo.beats.times, beats.times)

    jerk_demo = timing_jerk(gesture, demo.beats, rate=1000.0, min_change=0.005)  # gradual: 0.5 % per beat
    steps = step_tempo_beats()
    jerk_step = {f"{rate:g}Hz": timing_jerk(gesture, steps, rate=rate) for rate in (100.0, 1000.0)}
    FIGURES.mkdir(parents=True, exist_ok=True)
    plot_timing_jerk(FIGURES / "conduct_jerk.png", gesture, steps, rate=1000.0, summary=jerk_step["1000Hz"])
    plot_goal_mapping(FIGURES / "conduct_fig13.png", gesture, adapt(gesture, beats, gain=gain, t_end=audio.duration),
                      title="Synthesised demo (3 min), model-1 gesture: goal-point mapping (paper Fig. 13)")  # fmt: skip

    result = {
        "benchmark": "bench_conduct",
        "piece_s": duration,
        "stages": {
            k: {"wall_s": round(v["wall_s"], 3), "peak_mib": round(v["peak_mib"], 1)}
            for k, v in stages.items()
        },
        "tracking_plus_adaptation_s": round(total, 2),
        "x_real_time": round(duration / total, 1),
        "peak_traced_mib": round(max(stages[k]["peak_mib"] for k in core), 1),
        "cold_process": cold,
        "cold_x_real_time_track_plus_loudness": round(
            duration / (cold["track_beats_s"] + cold["loudness_s"]), 1
        ),
        "max_rss_mib": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
        "beats_tracked": beats.n_beats,
        "beats_true": demo.beats.n_beats,
        "beat_scores_vs_truth": {k: round(float(v), 3) for k, v in scores.items()},
        "pd_1kHz_rmse_m": round(pd.rmse, 5),
        "pd_1kHz_max_error_m": round(pd.max_error, 5),
        "jerk_demo_1kHz": jerk_demo,
        "jerk_step_tempo": jerk_step,
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, shared and loaded",
    }
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(result, indent=1, allow_nan=False) + "\n")
    return result


if __name__ == "__main__":
    print(json.dumps(main(), indent=1))
