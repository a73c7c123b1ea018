"""The whole robot run behind ``ictus robot``: read targets → place → plan within limits → simulate → report,
and the writer of its output folder.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ictus.errors import ParameterError
from ictus.music.types import Trajectory
from ictus.robot.placement import Placement

logger = logging.getLogger(__name__)

Progress = Callable[[str, int, int], None] | None

ENGINE = "pybullet"
REPORT_JSON = "robot_report.json"
JOINTS_CSV = "joints.csv"
BAG_DIR = "robot_bag"
SPEEDS_PNG = "joint_speeds.png"
VIDEO_MP4 = "robot.mp4"
MIN_RATE, MAX_RATE = 100.0, 10_000.0


@dataclass(frozen=True, eq=False)
class RobotResult:
    """A simulated performance: the targets, the limited plan, the physics run and the report."""

    trajectory: Trajectory
    limited: Any  # LimitedPlan
    run: Any  # RobotRun
    report: dict[str, Any]
    robot: str
    plan_seconds: float


def engine_version() -> str:
    """``pybullet <version>`` as the installed distribution names it."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return f"{ENGINE} {version('pybullet')}"
    except PackageNotFoundError:  # pragma: no cover - pybullet imported but not installed as a distribution
        return ENGINE


def run_robot(
    trajectory: Trajectory,
    robot: str,
    *,
    placement: Placement | None = None,
    rate: float = 1000.0,
    controller: str = "joint",
    kappa_p: float | None = None,
    kappa_v: float | None = None,
    on_limit: str = "scale",
    speed_margin: float = 0.9,
    progress: Progress = None,
) -> RobotResult:
    """Plan and simulate ``robot`` conducting ``trajectory``.

    Parameters
    ----------
    trajectory : Trajectory
        Targets of ``ictus conduct`` (2-D or 3-D).
    robot : str
        A name of :func:`ictus.robot.models.robot_names`.
    placement : Placement, optional
        Default: the robot's own centre, scale 1, frontal plane.
    rate : float
        Control rate (Hz), 100..10000.
    controller : {"joint", "cartesian"}
    kappa_p, kappa_v : float, optional
        PD gains (1/s², 1/s); default 2500 and 100.
    on_limit : {"scale", "refuse"}
    speed_margin : float
        Fraction of the velocity limits the plan may use.

    Returns
    -------
    RobotResult
    """
    from ictus.robot.arm import Arm
    from ictus.robot.limits import plan_within_limits
    from ictus.robot.models import get_robot
    from ictus.robot.report import robot_report
    from ictus.robot.simulate import CONTROLLERS, KAPPA_P, KAPPA_V, simulate_robot

    spec = get_robot(robot)
    if not (np.isfinite(rate) and MIN_RATE <= rate <= MAX_RATE):
        raise ParameterError(f"--rate must be {MIN_RATE:g}..{MAX_RATE:g} Hz, got {rate!r}")
    if not isinstance(controller, str) or controller not in CONTROLLERS:
        raise ParameterError(f"--controller must be one of {', '.join(CONTROLLERS)}; got {controller!r}")
    kp = KAPPA_P if kappa_p is None else float(kappa_p)
    kv = KAPPA_V if kappa_v is None else float(kappa_v)
    if not (np.isfinite(kp) and kp > 0 and np.isfinite(kv) and kv > 0):
        raise ParameterError(f"--kp and --kv must be positive, got {kp!r} and {kv!r}")
    if kp / rate**2 > 0.25:  # ω dt > 1: the explicit loop is unstable
        raise ParameterError(
            f"--kp {kp:g} is too stiff for {rate:g} Hz control; keep κp ≤ {0.25 * rate**2:g}"
        )
    placement = placement or Placement(centre=spec.centre)
    if progress:
        progress("planning", 0, 3)
    t0 = time.perf_counter()
    with Arm(spec) as planner:
        limited = plan_within_limits(
            planner, trajectory, placement, rate=rate, on_limit=on_limit, speed_margin=speed_margin
        )
    plan_seconds = time.perf_counter() - t0
    if progress:
        progress("simulating", 1, 3)
    with Arm(spec) as body:
        run = simulate_robot(
            body, limited.plan, target_position=limited.target_position,
            target_velocity=limited.target_velocity, controller=controller, kappa_p=kp, kappa_v=kv,
        )  # fmt: skip
        report = robot_report(run, limited, body, trajectory.beats, engine=engine_version())
    report["plan_seconds"] = plan_seconds
    if progress:
        progress("simulating", 2, 3)
    return RobotResult(
        trajectory=trajectory,
        limited=limited,
        run=run,
        report=report,
        robot=spec.name,
        plan_seconds=plan_seconds,
    )


def output_names(*, video: bool) -> list[str]:
    """The files (and the bag folder) ``write_robot_outputs`` writes."""
    return [REPORT_JSON, JOINTS_CSV, BAG_DIR, SPEEDS_PNG, *([VIDEO_MP4] if video else [])]


def write_robot_outputs(
    folder: Path,
    result: RobotResult,
    *,
    audio: str | os.PathLike | None = None,
    video: bool = True,
    fps: float = 30.0,
    progress: Progress = None,
):
    """Write every output of ``result`` into ``folder`` (an empty temporary folder); returns the VideoInfo."""
    import json

    from ictus.io.csv_export import trajectory_to_csv
    from ictus.render.robot_figures import plot_joint_speeds
    from ictus.robot.rosbag import write_bag

    run, limited = result.run, result.limited
    plan = limited.plan
    nj = plan.q.shape[1]
    names = [f"q{j + 1}" for j in range(nj)] + [f"qd{j + 1}" for j in range(nj)]
    # joints.csv: the simulated (measured) joint state at every control tick
    trajectory_to_csv(folder / JOINTS_CSV, run.t, np.hstack([run.q, run.qd]), names)
    write_bag(folder / BAG_DIR, plan.t, plan.q, plan.qd, limited.target_position,
              joint_names=result.report["joint_names"])  # fmt: skip
    plot_joint_speeds(
        folder / SPEEDS_PNG, run.t, run.qd, np.asarray(result.report["limits"]["velocity"]),
        beat_times=result.trajectory.beats.times, planned_qd=plan.qd,
        title=f"{result.report['robot_title']}: joint speeds vs limits ({limited.note})",
    )  # fmt: skip
    info = None
    if video:
        from ictus.render.robot_video import render_robot_video
        from ictus.robot.camera import RobotCamera

        cam = RobotCamera(result.robot, look_at=limited.placement.centre)
        try:
            info = render_robot_video(
                folder / VIDEO_MP4, t=run.t, q=run.q, hand=run.hand, target=limited.target_position,
                beats=result.trajectory.beats, image=cam.image, to_pixels=cam.to_pixels, audio=audio, fps=fps,
                progress=progress,
            )  # fmt: skip
        finally:
            cam.close()
    from ictus.io.atomic import atomic_open

    with atomic_open(folder / REPORT_JSON, "w") as fh:
        json.dump(result.report, fh, indent=1, allow_nan=False)
        fh.write("\n")
    return info
