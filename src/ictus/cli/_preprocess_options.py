"""The preprocessing options, defined once for every command that turns a take into gestures.

``ictus preprocess`` and ``ictus learn`` (and any later command) decorate their function with
:func:`preprocess_options`; the options arrive as one dict of :func:`ictus.preprocess.take.preprocess_take`
keyword arguments, so the commands cannot drift apart. Only typer and the standard library are imported here.
"""

from __future__ import annotations

import functools
import inspect
import typing
from pathlib import Path

import typer

#: name → (annotation, typer option); the names are those of the command-line flags
OPTIONS: dict[str, tuple[object, object]] = {
    "hand": (
        str | None,
        typer.Option(None, "--hand", help="Hand rigid body / marker / BVH joint names (comma-separated)."),
    ),
    "chest": (
        str | None,
        typer.Option(
            None, "--chest", help="Chest markers (comma-separated); default: found from their names."
        ),
    ),
    "take": (
        str | None,
        typer.Option(None, "--take", help="The recording to use in a .mat holding several."),
    ),
    "beats": (Path | None, typer.Option(None, "--beats", help="Beat-time file or metronome audio.")),
    "bpm": (
        str | None,
        typer.Option(None, "--bpm", help="Metronome tempo in BPM, or 'auto' to estimate it from the motion."),
    ),
    "first_beat": (
        float | None,
        typer.Option(None, "--first-beat", help="Time of the first downbeat, s (with --bpm, also auto)."),
    ),
    "meter": (
        str | None,
        typer.Option(
            None, "--meter", help="Beats per bar: 4/4, 3/4, 6/8 or N (default 4; estimated with --bpm auto)."
        ),
    ),
    "unit": (
        str | None,
        typer.Option(None, "--unit", help="Override the file's length unit (mm, cm, m, inch)."),
    ),
    "up": (
        str,
        typer.Option(
            "auto",
            "--up",
            help="Lab vertical (x, y, z, -y …); auto = the file's declaration checked against the body; none.",
        ),
    ),
    "samples": (int, typer.Option(200, "--samples", help="Samples per bar.")),
    "normalisation": (
        str,
        typer.Option(
            "cycle-mean", "--normalisation", help="cycle-mean (method 2), detrend-scale (method 1), none."
        ),
    ),
    "three_d": (bool, typer.Option(False, "--3d", help="Keep the depth coordinate (6 channels).")),
    "keep_first": (bool, typer.Option(False, "--keep-first", help="Keep the first (warm-up) bar.")),
    "keep_last": (bool, typer.Option(False, "--keep-last", help="Keep the last (cool-down) bar.")),
    "derivative_window": (
        float,
        typer.Option(0.100, "--window", help="Derivative regression window, seconds."),
    ),
    "max_gap": (float, typer.Option(0.2, "--max-gap", help="Longest marker gap filled by interpolation, s.")),
    "drop_outliers": (
        bool,
        typer.Option(False, "--drop-outliers", help="Drop the outlier cycles (they are always reported)."),
    ),
    "outlier_threshold": (
        float,
        typer.Option(3.5, "--outlier-threshold", help="Robust z-score above which a cycle is an outlier."),
    ),
    "no_outlier_check": (bool, typer.Option(False, "--no-outlier-check", help="Skip the outlier screening.")),
}


def preprocess_options(func):
    """Add every option of :data:`OPTIONS` to a typer command; ``func`` receives them as ``options: dict``."""
    signature = inspect.signature(func)
    hints = typing.get_type_hints(func)
    params = [p for name, p in signature.parameters.items() if name != "options"]
    extra = [
        inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=option, annotation=annotation)
        for name, (annotation, option) in OPTIONS.items()
    ]

    @functools.wraps(func)
    def wrapper(**kwargs):
        given = {name: kwargs.pop(name) for name in OPTIONS}
        return func(**kwargs, options=given)

    wrapper.__signature__ = signature.replace(
        parameters=[p.replace(annotation=hints.get(p.name, p.annotation)) for p in params] + extra
    )
    wrapper.__annotations__ = {
        **{k: v for k, v in hints.items() if k != "options"},
        **{name: annotation for name, (annotation, _) in OPTIONS.items()},
    }
    return wrapper


def defaults() -> dict:
    """Every option's default value."""
    return {name: option.default for name, (_, option) in OPTIONS.items()}


def changed(options: dict) -> list[str]:
    """The flags given a value other than their default (for refusing them where they do not apply)."""
    base = defaults()
    flags = {name: option.param_decls[0] for name, (_, option) in OPTIONS.items()}
    return [flags[k] for k, v in options.items() if v != base[k]]


def library_options(options: dict) -> dict:
    """The command-line values as :func:`ictus.preprocess.take.preprocess_take` keyword arguments (validated)."""
    from ictus.errors import ParameterError

    if options["no_outlier_check"] and options["drop_outliers"]:
        raise ParameterError("--drop-outliers and --no-outlier-check exclude each other; give one")
    if not options["outlier_threshold"] > 0:
        raise ParameterError(
            f"--outlier-threshold must be a positive z-score, got {options['outlier_threshold']:g}"
        )
    if options["unit"] is not None:  # checked even for an .npz recording, which ignores it
        from ictus.io.take import unit_scale

        unit_scale(options["unit"], source="--unit")
    from ictus.preprocess.take import parse_bpm, parse_meter

    outliers = "skip" if options["no_outlier_check"] else "drop" if options["drop_outliers"] else "flag"
    return {
        "hand": options["hand"],
        "chest": options["chest"],
        "take": options["take"],
        "beats": options["beats"],
        "bpm": parse_bpm(options["bpm"]),
        "first_beat": options["first_beat"],
        "meter": parse_meter(options["meter"]),
        "unit": options["unit"],
        "up": options["up"],
        "n_samples": options["samples"],
        "normalisation": options["normalisation"],
        "drop_first": 0 if options["keep_first"] else 1,
        "drop_last": 0 if options["keep_last"] else 1,
        "three_d": options["three_d"],
        "window": options["derivative_window"],
        "max_gap": options["max_gap"],
        "outliers": outliers,
        "outlier_threshold": options["outlier_threshold"],
    }


def input_paths(options: dict) -> list[Path]:
    """The files the options read (outputs must not overwrite them)."""
    return [options["beats"]] if options["beats"] is not None else []


def run(path: Path, options: dict, con):
    """Preprocess ``path`` with ``options`` (the CLI values), printing the warnings and decisions; the
    :class:`~ictus.preprocess.take.TakeResult`."""
    import warnings

    from ictus.errors import QualityWarning
    from ictus.preprocess.take import preprocess_take

    kwargs = library_options(options)
    if kwargs["beats"] is not None:
        from ictus.music.metronome import beats_from_audio

        kwargs["beat_detector"] = beats_from_audio
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", QualityWarning)
        result = preprocess_take(path, **kwargs)
    for w in caught:
        con.print(f"[yellow]warning:[/] {w.message}", markup=True, highlight=False)
    report(result, con)
    return result


def report(result, con) -> None:
    """The lines every command prints after preprocessing: shape, dropped bars, vertical, decisions, outliers."""
    from ictus.cli._progress import esc as escape

    gestures = result.gestures
    pre = gestures.metadata["preprocess"]
    excluded = pre["excluded_bars"]
    dropped = ", ".join(f"{b} ({r})" for b, r in excluded.items()) or "none"
    con.print(
        f"[bold]gestures[/] {gestures.shape} ({gestures.normalisation}, channels {', '.join(gestures.channels)}) "
        f"from {result.recording.n_bars} bars; dropped bars: {dropped}",
        markup=True,
        highlight=False,
    )
    lab_up = pre.get("lab_up", {})
    noted = any(n.startswith("lab vertical:") for n in result.notes)
    if not noted:
        if lab_up.get("used"):
            con.print(escape(f"  lab vertical: {lab_up['used']} ({lab_up['source']})"), highlight=False)
        elif lab_up:
            con.print(escape(f"  lab vertical: unknown ({lab_up['source']})"), highlight=False)
    for note in result.notes:
        con.print(escape(f"  {note}"), highlight=False)
    if result.outliers is not None:
        rep = result.outliers
        colour = "yellow" if rep.n_outliers else "green"
        action = ""
        if rep.n_outliers:
            dropped_now = gestures.metadata.get("outliers", {}).get("dropped")
            action = " — dropped" if dropped_now else " — kept (use --drop-outliers to drop them)"
        con.print(f"  [{colour}]outliers:[/] {escape(rep.summary())}{action}", markup=True, highlight=False)
