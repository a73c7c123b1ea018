"""`ictus robot`: a real robot arm in a physics simulation conducts the targets of `ictus conduct`."""

from __future__ import annotations

from pathlib import Path

import typer


def register(app: typer.Typer) -> None:
    """Add the command(s) of this module to ``app``."""

    @app.command("robot")
    def robot_cmd(
        perf: Path | None = typer.Argument(
            None, help="An `ictus conduct` output folder, or its targets.json."
        ),
        robot: str = typer.Option(..., "--robot", "-r", help="Robot name, or `list` to list them."),
        out: Path | None = typer.Option(
            None, "--out", "-o", help="Output folder (created; its files replaced)."
        ),
        centre: str | None = typer.Option(
            None,
            "--centre",
            help="Centre of the gesture plane x,y,z in the base frame (m); default per robot.",
        ),
        scale: float = typer.Option(1.0, "--scale", help="Amplitude factor of the gesture."),
        plane: str = typer.Option(
            "frontal", "--plane", help="Gesture plane: frontal, horizontal or sagittal."
        ),
        on_limit: str = typer.Option(
            "scale", "--on-limit", help="A joint too fast: scale the amplitude down, or refuse."
        ),
        speed_margin: float = typer.Option(
            0.9, "--speed-margin", help="Fraction of each joint's velocity limit the plan may use."
        ),
        rate: float = typer.Option(
            1000.0, "--rate", help="Control rate (Hz); joints.csv and the bag use it."
        ),
        controller: str = typer.Option(
            "joint", "--controller", help="PD in joint space, or cartesian (Eq. 1)."
        ),
        kp: float | None = typer.Option(None, "--kp", help="Stiffness κp (1/s²), default 2500."),
        kv: float | None = typer.Option(None, "--kv", help="Damping κv (1/s), default 100."),
        music: Path | None = typer.Option(
            None, "--music", help="Sound track of robot.mp4 (default: PERF's conduct.mp4 if there)."
        ),
        fps: float = typer.Option(30.0, "--fps", help="Video frame rate."),
        no_video: bool = typer.Option(False, "--no-video", help="Skip robot.mp4."),
    ) -> None:
        """Simulate a robot arm conducting PERF: robot_report.json, joints.csv, a ROS 2 bag, a figure, robot.mp4."""
        from ictus.cli._checks import check_output_folder
        from ictus.cli._progress import console, progress_bar
        from ictus.errors import ParameterError
        from ictus.robot.models import ROBOTS, get_robot

        con = console()
        if robot.strip().lower() == "list":
            for spec in ROBOTS.values():
                c = ",".join(f"{v:g}" for v in spec.centre)
                con.print(
                    f"[bold]{spec.name}[/]  {spec.title}; default --centre {c}; limits: {spec.limits_source}"
                )
            return
        spec = get_robot(robot)
        if perf is None:
            raise ParameterError("give PERF: an `ictus conduct` output folder or its targets.json")
        if out is None:
            raise ParameterError("give --out DIR for the robot's outputs")
        if not (0 < fps <= 120):
            raise ParameterError(f"--fps must be in (0, 120], got {fps:g}")
        check_output_folder(out, "--out")
        from ictus.io.atomic import atomic_folder, refuse_overwrite_inputs
        from ictus.robot.placement import Placement, parse_centre
        from ictus.robot.run import output_names, run_robot, write_robot_outputs
        from ictus.robot.targets import load_targets, targets_path

        placement = Placement(
            centre=parse_centre(centre) if centre is not None else spec.centre, scale=scale, plane=plane
        )
        src = targets_path(perf)
        audio = None
        if not no_video:
            if music is not None:
                if not music.is_file():
                    raise ParameterError(f"--music {music}: no such file")
                audio = music
            elif perf.is_dir() and (perf / "conduct.mp4").is_file():
                audio = perf / "conduct.mp4"
        names = output_names(video=not no_video)
        for name in names:
            refuse_overwrite_inputs(out / name, [src, *([audio] if audio else [])])
        trajectory = load_targets(perf)

        inputs = [src, *([audio] if audio else [])]
        with progress_bar() as cb, atomic_folder(out, command="ictus robot", inputs=inputs) as tmp:
            result = run_robot(
                trajectory, spec.name, placement=placement, rate=rate, controller=controller, kappa_p=kp,
                kappa_v=kv, on_limit=on_limit, speed_margin=speed_margin, progress=cb,
            )  # fmt: skip
            info = write_robot_outputs(tmp, result, audio=audio, video=not no_video, fps=fps, progress=cb)
        r = result.report
        con.print(f"[bold]{spec.title}[/] ({r['engine']}, {r['controller']} PD κp={r['kappa_p']:g}/s², "
                  f"κv={r['kappa_v']:g}/s, {r['rate']:g} Hz): {result.limited.note}")  # fmt: skip
        con.print(
            f"tracking RMSE {r['tracking_rmse_mm']:.2f} mm (max {r['tracking_max_mm']:.2f}); goal points vs beats "
            f"|error| median {r['goal_error_ms_median']:.1f} ms, p95 {r['goal_error_ms_p95']:.1f} ms over "
            f"{r['goal_beats']} beats"
            if r["goal_error_ms_median"] is not None
            else f"tracking RMSE {r['tracking_rmse_mm']:.2f} mm (max {r['tracking_max_mm']:.2f}); no beat to time"
        )
        con.print(
            f"joint speed peak {r['joint_speed_peak_ratio']:.0%} of the limit (joint "
            f"{r['joint_speed_peak_joint']}); limit violations {r['limit_violations']}; effort at its limit "
            f"on {r['effort_saturated_ticks']} ticks; simulated {r['realtime_factor']:.1f}× real time"
        )
        if info is not None:
            con.print(f"video: {info.n_frames} frames in {info.seconds:.1f} s"
                      + ("" if audio else " (silent: no --music and no conduct.mp4 beside the targets)"))  # fmt: skip
        con.print(f"wrote {out}/: {', '.join(names)}")
