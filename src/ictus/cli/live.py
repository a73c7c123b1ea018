"""`ictus live`: conduct music as it plays (a file at real-time pace, replayed, or a capture device) and stream
the hand over OSC and to a live web page; on exit write what happened."""

from __future__ import annotations

from pathlib import Path

import typer


def register(app: typer.Typer) -> None:
    """Add ``ictus live`` to ``app``."""

    @app.command("live")
    def live_cmd(
        song: Path | None = typer.Argument(None, help="The music: WAV, FLAC, OGG or MP3 (not with --input)."),
        gesture: Path | None = typer.Option(
            None, "--gesture", "-g", help="Learned gesture JSON (ictus learn)."
        ),
        replay: bool = typer.Option(False, "--replay", help="As fast as the CPU allows (same causal code)."),
        speed: float | None = typer.Option(
            None, "--speed", help="Play the file at this many times real time."
        ),
        input_device: str | None = typer.Option(
            None, "--input", help="Capture device: 'default', a name or an index (needs ictus[live])."
        ),
        list_devices: bool = typer.Option(False, "--list-devices", help="List audio devices and exit."),
        osc: str = typer.Option("127.0.0.1:9000", "--osc", help="OSC destination HOST:PORT (UDP)."),
        no_osc: bool = typer.Option(False, "--no-osc", help="Send no OSC."),
        rate: float = typer.Option(
            100.0, "--rate", help="Control (tick) rate of the hand in Hz, up to 1000."
        ),
        serve: bool = typer.Option(False, "--serve", help="Serve the live page on 127.0.0.1."),
        port: int = typer.Option(0, "--port", help="Port of the live page (0 picks a free one)."),
        out: Path | None = typer.Option(
            None, "--out", "-o", help="Folder for trajectory.csv, beats.txt, live_report.json."
        ),
        reference: Path | None = typer.Option(None, "--reference", help="Annotated beats to score against."),
        report: Path | None = typer.Option(None, "--report", help="Write the live report JSON here too."),
        meter: str | None = typer.Option(
            None, "--meter", help="Time signature, e.g. 4/4 (default: the gesture's)."
        ),
        first_downbeat: float | None = typer.Option(None, "--first-downbeat", help="Time (s) of a downbeat."),
        method: str = typer.Option(
            "pointer", "--method", help="Phase tracker: pointer (default), score or pll."
        ),
        no_loudness: bool = typer.Option(False, "--no-loudness", help="Keep the amplitude constant."),
        mute: bool = typer.Option(False, "--mute", help="Do not play the file on the sound card."),
        no_realtime: bool = typer.Option(
            False, "--no-realtime", help="Stay at normal scheduling priority (a live run asks for SCHED_RR)."
        ),
        block: int = typer.Option(512, "--block", help="Samples per audio block."),
        sample_rate: float | None = typer.Option(None, "--sample-rate", help="Capture rate in Hz (--input)."),
        seconds: float | None = typer.Option(None, "--seconds", help="Stop after this much audio (s)."),
        robot: str | None = typer.Option(
            None,
            "--robot",
            help="Also stream this robot arm's joint targets (OSC /ictus/joints; --out: robot_bag/).",
        ),
    ) -> None:
        """Conduct SONG live: follow the beat causally, stream the hand (OSC, --serve) and write --out on exit."""
        from ictus.errors import ParameterError

        if list_devices:
            from ictus.conduct.live_run import list_devices as devices

            for d in devices():
                typer.echo(
                    f"{d['index']:3d}  {d['name']}  (in {d['inputs']}, out {d['outputs']}, {d['sample_rate']:g} Hz)"
                )
            return
        # -- validate everything before any audio is touched or anything is written ---------------------------
        from ictus._validate import positive_float
        from ictus.cli._checks import check_output_file, check_output_folder
        from ictus.cli.conduct import parse_meter
        from ictus.conduct.live import MAX_RATE, MIN_RATE
        from ictus.music.live_beats import METHODS

        if gesture is None:
            raise ParameterError("--gesture is required: the learned gesture JSON written by ictus learn")
        if (song is None) == (input_device is None):
            raise ParameterError(
                "give either SONG (a file) or --input DEVICE (a capture device), not both or neither"
            )
        if input_device is not None and (replay or speed is not None):
            raise ParameterError("--replay and --speed apply to a file, not to --input")
        if replay and speed is not None:
            raise ParameterError("give --replay (as fast as possible) or --speed X, not both")
        if speed is not None and not 0.01 <= positive_float(speed, "--speed") <= 1000:
            raise ParameterError(f"--speed must lie in 0.01..1000, got {speed:g}")
        if not MIN_RATE <= positive_float(rate, "--rate") <= MAX_RATE:
            raise ParameterError(f"--rate must lie in {MIN_RATE:g}..{MAX_RATE:g} Hz, got {rate:g}")
        if not 32 <= block <= 16384:
            raise ParameterError(f"--block must lie in 32..16384 samples, got {block}")
        if method not in METHODS:
            raise ParameterError(f"--method must be one of {', '.join(METHODS)}, got {method!r}")
        if seconds is not None:
            positive_float(seconds, "--seconds")
        if first_downbeat is not None and not first_downbeat >= 0:
            raise ParameterError(f"--first-downbeat must be a time >= 0 s, got {first_downbeat!r}")
        check_output_folder(out, "--out")
        check_output_file(report, "--report", (".json",))
        if robot is not None:
            from ictus.robot.models import get_robot

            robot = get_robot(robot).name
        from ictus.conduct.live_report import BEATS_TXT, REPORT_JSON, TRAJECTORY_CSV
        from ictus.conduct.offline import load_gesture
        from ictus.io.atomic import refuse_overwrite_inputs

        inputs = [p for p in (song, gesture, reference) if p is not None]
        for target in [
            *(
                out / n
                for n in (TRAJECTORY_CSV, BEATS_TXT, REPORT_JSON, *(["robot_bag"] if robot else []))
                if out
            ),
            *([report] if report else []),
        ]:
            refuse_overwrite_inputs(target, inputs)
        g = load_gesture(gesture)
        m = parse_meter(meter)
        if m is not None and m != g.meter:
            raise ParameterError(
                f"--meter {meter} differs from the gesture's {g.meter}/4; learn a gesture for that meter"
            )
        ref_times = None
        if reference is not None:
            from ictus.music.beatfile import read_beats

            ref_times = read_beats(reference, meter=g.meter).times
        from ictus.cli._progress import console
        from ictus.conduct.live import LiveConductor
        from ictus.conduct.live_run import DeviceSource, FileSource, LiveSession, Speaker

        con = console()
        source = FileSource(song, block=block) if song is not None else None
        sinks = []
        page = None
        joints = None
        try:
            if not no_osc:
                from ictus.conduct.osc import OscSink, parse_host_port

                sinks.append(OscSink(*parse_host_port(osc)))
            if robot is not None:
                joints = _joint_stream(robot, g, sinks[0] if sinks else None, record=out is not None)
                sinks.append(joints)
            if source is None:
                source = DeviceSource(input_device, block=block, sample_rate=sample_rate)
            if serve:
                from ictus.render.live_server import LivePageSink

                page = LivePageSink(_hello(g, song or input_device), port=port, rate=rate)
                sinks.append(page)
            speaker = None
            if song is not None and not replay and speed in (None, 1.0) and not mute:
                try:
                    speaker = Speaker(source.sr, block)
                except ParameterError as exc:
                    con.print(f"(silent: {exc})")
            conductor = LiveConductor(
                g, sr=source.sr, rate=rate, sinks=sinks, loudness=not no_loudness, first_downbeat=first_downbeat,
                method=method, record=out is not None,
            )  # fmt: skip
        except BaseException:
            for s in sinks:
                s.close()
            raise
        pace = None if replay else (speed if speed is not None else 1.0)
        # real-time priority only where a listener follows the music's own clock: a device, or a file at most at
        # real-time pace (faster, the loop sleeps ever less and would hold a core at that priority)
        realtime = not no_realtime and (input_device is not None or (pace is not None and pace <= 1.0))
        session = LiveSession(
            conductor, source, speed=None if input_device else pace, speaker=speaker, max_s=seconds,
            realtime=realtime,
        )  # fmt: skip
        if not replay and not realtime and not no_realtime:
            session.scheduling = "normal (faster than real time)"
        where = [f"OSC → {osc}" if not no_osc else None, f"live page {page.url}" if page else None]
        con.print(f"conducting {song or input_device} live ({'replay' if replay else f'{pace or 1:g}× real time'}"
                  f"; {', '.join(w for w in where if w) or 'no output stream'}; Ctrl+C stops)")  # fmt: skip
        failure = None
        try:
            session.run()
        except KeyboardInterrupt:
            session.ended = "interrupted (Ctrl+C)"
            failure = KeyboardInterrupt()
        except Exception as exc:
            session.ended = f"stopped: {exc}"
            failure = exc
        except BaseException as exc:  # SIGTERM (the CLI raises it in the main thread) or SystemExit
            session.ended = "stopped by a signal"
            failure = exc
        finally:
            session.stop()
        result = session.report(ref_times)
        if out is not None:
            from ictus.conduct.live_report import write_live_outputs

            write_live_outputs(out, conductor, result, song=str(song or input_device))
            if joints is not None and joints.rows:
                joints.write_bag(out / "robot_bag")
        if joints is not None:
            con.print(f"robot {robot}: {joints.n_ticks} joint targets streamed"
                      f"{' over OSC /ictus/joints' if not no_osc else ''}, {joints.clipped} ticks speed-clipped to "
                      f"90 % of the limits" + (f"; wrote {out / 'robot_bag'}" if out is not None and joints.rows else ""))  # fmt: skip
        if report is not None:
            from ictus.conduct.live_report import write_report

            write_report(report, result)
        _summary(con, result, out, report)
        if failure is not None:
            raise failure


def _joint_stream(robot: str, gesture, osc_sink, *, record: bool):
    """The live sink that turns each hand tick into the robot's joint targets (and sends them over OSC)."""
    from ictus.conduct.adapt import pattern_centre
    from ictus.robot.stream import JointStream

    send = None
    if osc_sink is not None:

        def send(t, q, qd):
            osc_sink.send_message("/ictus/joints", float(t), *map(float, q), *map(float, qd))

    return JointStream(robot, origin=pattern_centre(gesture), send=send, record=record)


def _hello(gesture, name) -> dict:
    """What the live page draws under the hand: the outline and goal points at unit gain."""
    import numpy as np

    t = np.arange(240) * gesture.period / 240
    return {"meter": gesture.meter, "outline": np.round(gesture.position(t)[:, :2], 6).tolist(),
            "goal_points": np.round(gesture.position(gesture.goal_times)[:, :2], 6).tolist(),
            "title": f"ictus live — {Path(str(name)).name}"}  # fmt: skip


def _summary(con, r: dict, out, report) -> None:
    def f(key, fmt="{:.3f}"):
        v = r.get(key)
        return "–" if v is None else fmt.format(v)

    con.print(f"{r['ended']}: {r['audio_s']:.1f} s of audio in {r['wall_s']:.2f} s, {r['n_beats']} beats, "
              f"final tempo {f('bpm_final', '{:.1f}')} BPM")  # fmt: skip
    if r.get("f_measure") is not None:
        con.print(f"against the reference: F {f('f_measure')}, CMLt {f('cmlt')}, AMLt {f('amlt')}, lock after "
                  f"{r['lock_beats'] if r['lock_beats'] is not None else 'never'} beats, goal error median "
                  f"{f('goal_error_ms_median', '{:.1f}')} ms (p95 {f('goal_error_ms_p95', '{:.1f}')} ms)")  # fmt: skip
    con.print(f"per block {f('block_ms_median', '{:.2f}')} ms median, {f('block_ms_p99', '{:.2f}')} ms p99; latency "
              f"p99 {f('latency_ms_p99', '{:.2f}')} ms; peak jerk {r['jerk_peak']:.0f} m/s³")  # fmt: skip
    sched = r.get("scheduling", "normal")
    if sched.startswith("normal (") or "not given back" in sched:  # not what was asked for: say why
        con.print(f"scheduling: {r['scheduling']}")
    written = [str(p) for p in (out, report) if p is not None]
    if written:
        con.print(f"wrote {', '.join(written)}")
