"""The robot body (issue 13): the demo's conducted piece on every robot, a binding case, the video and the bag.

Run: ``nice -n 10 .venv/bin/python -m benchmarks.bench_robot`` → ``benchmarks/results/bench_robot.json``
(and ``docs/figures/robot_joint_speeds_<robot>.png``, ``docs/figures/robot_video_frame.png``).

Targets (issue 13): on the demo piece at the default placement, ``limit_violations`` 0, tracking RMSE ≤ 3 mm,
goal-point |error| median ≤ 10 ms and ``realtime_factor`` ≥ 5 at 1 kHz, for the Panda and a second robot; a case
where the limits bind (180 BPM, scale 1.5) is scaled with the scaling reported, or refused naming the joint, beat
and speed. Timings are wall-clock on a shared 2-core machine: indicative, usually pessimistic.
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results" / "bench_robot.json"
FIGURES = Path(__file__).resolve().parent.parent / "docs" / "figures"
KEYS = ("tracking_rmse_mm", "tracking_max_mm", "goal_error_ms_median", "goal_error_ms_p95",
        "goal_error_ms_mean_signed", "joint_speed_peak_ratio", "joint_speed_peak_joint", "limit_violations",
        "effort_saturated_ticks", "amplitude_scale", "limit_note", "realtime_factor", "realtime_factor_cpu",
        "simulation_seconds", "simulation_cpu_seconds",
        "plan_seconds", "robot", "engine", "controller", "placement")  # fmt: skip


def _load():
    return os.getloadavg()[0] if hasattr(os, "getloadavg") else None


def demo_performance(folder: Path) -> Path:
    """The conducted piece of ``make demo`` (30 s synthesised music, learned model-1 gesture), with conduct.mp4."""
    from ictus.conduct.demo import run_demo

    run_demo(folder, seed=0, video=True, html=False)
    return folder / "music" / "conduct"


def fast_piece(gesture_path: Path, folder: Path, *, bpm: float = 180.0, seconds: float = 12.0) -> Path:
    """The demo's learned gesture conducted to a steady ``bpm`` (the binding case), as targets.json."""
    from ictus.conduct.adapt import adapt
    from ictus.learn.gesture import GeneralisedGesture
    from ictus.music.types import Beats
    from ictus.robot.export import write_targets_json

    g = GeneralisedGesture.load(gesture_path)
    bt = 0.5 + np.arange(int((seconds - 0.5) * bpm / 60)) * 60.0 / bpm
    beats = Beats(times=bt, beat_in_bar=(np.arange(bt.size) % 4) + 1, meter=4, source="file")
    write_targets_json(folder / "targets.json", adapt(g, beats, rate=100.0, t_end=seconds))
    return folder


def main() -> dict:
    from ictus.errors import DataError
    from ictus.render.robot_figures import plot_joint_speeds
    from ictus.robot.models import robot_names
    from ictus.robot.rosbag import JOINT_TOPIC, read_bag, write_bag
    from ictus.robot.run import run_robot, write_robot_outputs
    from ictus.robot.targets import load_targets

    out: dict = {
        "machine": {
            "python": sys.version.split()[0],
            "platform": platform.platform(),
            "cpus": os.cpu_count(),
        },
        "load_average_start": _load(),
    }
    work = Path(tempfile.mkdtemp(prefix="ictus-bench-robot-"))
    try:
        perf = demo_performance(work / "demo")
        traj = load_targets(perf)
        out["piece"] = {"seconds": float(traj.t[-1]), "beats": int(traj.beats.n_beats),
                        "tempo_bpm": [float(b) for b in (traj.beats.tempo_bpm.min(), traj.beats.tempo_bpm.max())]
                        if traj.beats.tempo_bpm.size else None}  # fmt: skip
        runs = {}
        for robot in robot_names():
            for controller in ("joint", "cartesian") if robot == "panda" else ("joint",):
                res = run_robot(traj, robot, controller=controller, rate=1000.0)
                key = robot if controller == "joint" else f"{robot}_cartesian"
                runs[key] = {k: res.report[k] for k in KEYS} | {"load_average": _load()}
                print(key, {k: runs[key][k] for k in KEYS[:8]}, flush=True)
                if controller == "joint":
                    plot_joint_speeds(
                        FIGURES / f"robot_joint_speeds_{robot}.png", res.run.t, res.run.qd,
                        np.asarray(res.report["limits"]["velocity"]), beat_times=traj.beats.times,
                        planned_qd=res.limited.plan.qd,
                        title=f"{res.report['robot_title']}, demo piece: {res.limited.note}",
                    )  # fmt: skip
                if robot == "panda" and controller == "joint":
                    panda = res
        out["demo"] = runs

        # the binding case: 180 BPM, scale 1.5, scaled and refused
        fast = fast_piece(work / "demo" / "model1" / "gesture.json", work / "fast")
        ftraj = load_targets(fast)
        binding = {}
        for robot in ("panda", "iiwa14"):
            res = run_robot(ftraj, robot, placement=_scaled(robot, 1.5), on_limit="scale")
            binding[f"{robot}_scale"] = {k: res.report[k] for k in KEYS}
            try:
                run_robot(ftraj, robot, placement=_scaled(robot, 1.5), on_limit="refuse")
                binding[f"{robot}_refuse"] = "not refused"
            except DataError as exc:
                binding[f"{robot}_refuse"] = str(exc)
            print(robot, binding[f"{robot}_scale"]["limit_note"], "|", binding[f"{robot}_refuse"], flush=True)
        out["binding_180bpm_scale1.5"] = binding

        # the whole output folder of the Panda run, with robot.mp4 (timed), and the bag read back
        folder = work / "panda_out"
        folder.mkdir()
        t0 = time.perf_counter()
        info = write_robot_outputs(folder, panda, audio=perf / "conduct.mp4", video=True)
        t_write = time.perf_counter() - t0
        from ictus.render.video import probe_media

        media = probe_media(folder / "robot.mp4")
        t0 = time.perf_counter()
        msgs = read_bag(folder / "robot_bag")
        t_read = time.perf_counter() - t0
        t0 = time.perf_counter()
        write_bag(work / "bag_timing", panda.run.t, panda.limited.plan.q, panda.limited.plan.qd,
                  panda.limited.target_position, joint_names=panda.report["joint_names"])  # fmt: skip
        t_bag = time.perf_counter() - t0
        music = probe_media(perf / "conduct.mp4")
        out["outputs"] = {
            "write_all_seconds": t_write, "video_seconds": info.seconds, "video_frames": info.n_frames,
            "video_frames_per_second": info.frames_per_second, "video_duration": media["duration"],
            "music_duration": music["duration"], "video_audio_codec": media["audio_codec"],
            "bag_write_seconds": t_bag, "bag_read_seconds": t_read,
            "bag_joint_messages": len(msgs[JOINT_TOPIC]), "control_ticks": int(panda.run.t.size),
            "bag_bytes": sum(p.stat().st_size for p in (folder / "robot_bag").iterdir()),
        }  # fmt: skip
        _still(folder / "robot.mp4", FIGURES / "robot_video_frame.png", at=10.0)
        print(out["outputs"], flush=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    out["load_average_end"] = _load()
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(out, indent=1) + "\n")
    return out


def _scaled(robot: str, scale: float):
    from ictus.robot.models import get_robot
    from ictus.robot.placement import Placement

    return Placement(centre=get_robot(robot).centre, scale=scale)


def _still(video: Path, png: Path, *, at: float) -> None:
    """One frame of the video as a PNG (through the bundled ffmpeg)."""
    import subprocess

    from ictus.render.video import ffmpeg_exe

    png.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run([ffmpeg_exe(), "-y", "-loglevel", "error", "-ss", f"{at}", "-i", str(video), "-frames:v", "1",
                    str(png)], check=True)  # fmt: skip


if __name__ == "__main__":
    main()
