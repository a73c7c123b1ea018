"""`ictus simulate`: write a simulated conducting take (and optionally its ground truth) to disk."""

from __future__ import annotations

from pathlib import Path

import typer


def _parse_params(items: list[str] | None) -> dict:
    """``["warp=0.1", "warm_up=false"]`` → ``{"warp": 0.1, "warm_up": False}``."""
    from ictus.errors import ParameterError

    out: dict = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        key = key.strip().replace("-", "_")
        if not sep or not key:
            raise ParameterError(f"--param must look like name=value, got {item!r}")
        low = value.strip().lower()
        if low in ("true", "yes", "on"):
            out[key] = True
        elif low in ("false", "no", "off"):
            out[key] = False
        elif low in ("none", ""):
            out[key] = None
        else:
            try:
                out[key] = float(value)
            except ValueError:
                raise ParameterError(f"--param {key} needs a number or true/false, got {value!r}") from None
    return out


def register(app: typer.Typer) -> None:
    """Add ``ictus simulate`` to ``app``."""

    @app.command("simulate")
    def simulate_cmd(
        out: Path = typer.Option(..., "--out", "-o", help="Recording to write (.npz)."),
        model: str | None = typer.Option(
            None,
            "--model",
            "-m",
            help="Conducting model: 1–5 (4/4), 6 (3/4), 7 (2/4), or a key such as 3/4-1 (default 1).",
        ),
        meter: str | None = typer.Option(
            None,
            "--meter",
            help="Time signature 4/4, 3/4 or 2/4: the first model of that meter unless --model.",
        ),
        subject: int = typer.Option(1, "--subject", "-s", help="Subject whose style is simulated."),
        bars: int = typer.Option(40, "--bars", help="Number of metronome bars (>= 3)."),
        seed: int = typer.Option(0, "--seed", help="Seed of the take's random variations."),
        tempo: float = typer.Option(120.0, "--bpm", help="Metronome tempo, beats per minute."),
        rate: float = typer.Option(100.0, "--sample-rate", help="Motion-capture frame rate of the take, Hz."),
        lag: float = typer.Option(0.25, "--lag", help="Seconds by which the beat points precede the beats."),
        dropouts: float = typer.Option(
            0.0, "--dropouts", help="Marker drop-outs per second per marker (0 = off)."
        ),
        lab_up: str = typer.Option(
            "z", "--lab-up", help="The lab's vertical: z (Qualisys, C3D) or y (Motive)."
        ),
        ideal: bool = typer.Option(
            False, "--ideal", help="Switch every random variation off (noise-free take)."
        ),
        param: list[str] = typer.Option(
            None,
            "--param",
            metavar="NAME=VALUE",
            help="Any realism parameter as name=value (repeatable), e.g. warp=0.1.",
        ),
        truth: Path | None = typer.Option(
            None, "--truth", help="Also write the ground-truth template (CSV: t,pos_x,pos_y,vel_x,vel_y)."
        ),
        csv: Path | None = typer.Option(
            None, "--csv", help="Also write the markers as CSV (one row per frame)."
        ),
    ) -> None:
        """Simulate a conducting take to a metronome, with its ground truth."""
        from ictus._validate import beats_per_bar
        from ictus.cli._checks import check_output_file, check_seed
        from ictus.cli._progress import console, esc
        from ictus.errors import ParameterError
        from ictus.io.atomic import atomic_outputs
        from ictus.io.csv_export import recording_to_csv, trajectory_to_csv
        from ictus.io.npz import save_recording
        from ictus.simulate import NO_VARIABILITY, simulate

        if out.suffix != ".npz":
            raise ParameterError(f"--out {out} must end in .npz")
        check_output_file(out, "--out", (".npz",))
        check_output_file(truth, "--truth", (".csv",))
        check_output_file(csv, "--csv", (".csv",))
        check_seed(seed)
        outputs = [p for p in (out, truth, csv) if p is not None]
        if len({p.resolve() for p in outputs}) != len(outputs):
            raise ParameterError("--out, --truth and --csv must be different files")
        realism = dict(NO_VARIABILITY) if ideal else {}
        if dropouts:
            realism["dropout_rate"] = dropouts
        realism.update(_parse_params(param))
        model_id: int | str | None = model
        if model is not None and model.strip().isdigit():
            model_id = int(model)
        with atomic_outputs() as staged:  # every output reserved first, all committed together at the end
            tmp_out = staged.file(out)
            tmp_truth = staged.file(truth) if truth is not None else None
            tmp_csv = staged.file(csv) if csv is not None else None
            sim = simulate(
                model=model_id,
                meter=None if meter is None else beats_per_bar(meter, "--meter"),
                lab_up=lab_up,
                subject=subject,
                n_bars=bars,
                tempo_bpm=tempo,
                sample_rate=rate,
                lag=lag,
                random_state=seed,
                **realism,
            )
            save_recording(sim.recording, tmp_out)
            if tmp_truth is not None:
                trajectory_to_csv(tmp_truth, sim.truth.t, sim.truth.template, sim.truth.channels)
            if tmp_csv is not None:
                recording_to_csv(sim.recording, tmp_csv)
        rec = sim.recording
        con = console()
        con.print(
            f"[bold]simulated[/] model {esc(rec.metadata['model'])} ({esc(rec.metadata['model_key'])}, "
            f"{rec.metadata['model_name']}), subject {subject}, "
            f"seed {seed}: {rec.n_bars} bars at {tempo:g} BPM, {rec.n_frames} frames at {rate:g} Hz "
            f"({rec.duration:.1f} s), hand {rec.hand.shape[1]} + chest {rec.chest.shape[1]} markers"
        )
        for path in outputs:
            con.print(f"  wrote {esc(path)}")
