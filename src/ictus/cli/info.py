"""`ictus info FILE`: what a recording, take, gestures or gesture file holds (format, frames, rate, markers, gaps)."""

from __future__ import annotations

from pathlib import Path

import typer


def _gap_lines(take) -> list[str]:
    import numpy as np

    from ictus.io.body import marker_summary

    gaps = take.gaps()
    stats = marker_summary(take)
    width = max([len("marker"), *(len(n) for n in take.marker_names)])
    lines = [
        f"  {'marker':<{width}}  gaps  missing frames  longest gap          "
        "mean x, y, z (m)      range x, y, z (m)"
    ]
    for name in take.marker_names:
        runs = gaps[name]
        missing = sum(g.n_frames for g in runs)
        longest = max((g.n_frames for g in runs), default=0)
        longest_txt = f"{longest} frames ({longest / take.sample_rate:.2f} s)" if longest else "-"
        pct = f" ({100 * missing / take.n_frames:.0f}%)" if missing else ""
        mean, span = stats[name]
        where = (
            "  ".join(f"{v:6.2f}" for v in mean) + "   " + "  ".join(f"{v:5.2f}" for v in span)
            if np.isfinite(mean).all()
            else "never seen"
        )
        lines.append(f"  {name:<{width}}  {len(runs):>4}  {missing:>8}{pct:<6}  {longest_txt:<19}  {where}")
    return lines


def _guess_lines(take) -> list[str]:
    from ictus.io.body import guess_roles

    hands, chest, why = guess_roles(take)
    lines = []
    if hands:
        lines.append(f"hand-like:    {', '.join(hands)} ({why})")
    if chest:
        lines.append(f"chest-like:   {', '.join(chest)} (landmark names; the default --chest)")
    return lines


_FORMAT_NAMES = {
    "motive": "OptiTrack Motive CSV",
    "qualisys": "Qualisys QTM TSV",
    "c3d": "C3D",
    "plain_csv": "plain CSV (ictus)",
    "npz": "ictus recording (.npz)",
    "mocap_toolbox": "MoCap Toolbox .mat",
    "bvh": "BVH (Biovision Hierarchy; joints by forward kinematics)",
}


def describe_take(take, *, beats=None) -> list[str]:
    """Lines describing a :class:`~ictus.io.take.Take` (and optionally its recording's beats)."""
    fmt = _FORMAT_NAMES.get(take.format, take.format)
    version = take.metadata.get("format_version")
    lines = [
        f"file:         {take.source}",
        f"format:       {fmt}" + (f" (format version {version})" if version else ""),
    ]
    if len(take.metadata.get("takes", [])) > 1:
        lines.append(
            f"takes:        {', '.join(take.metadata['takes'])} (this: {take.metadata['take']}; --take NAME)"
        )
    lines += [
        f"frames:       {take.n_frames} (first frame {take.first_frame})",
        f"frame rate:   {take.sample_rate:g} Hz",
        f"duration:     {take.duration:.2f} s",
        f"length unit:  {take.unit}"
        + ("" if take.unit == "m" else " (converted to m)")
        + (f"; {take.metadata['unit_guess']}" if take.metadata.get("unit_guess") else ""),
    ]
    if take.rigid_bodies:
        bodies = "; ".join(f"{b} ({len(m)} markers: {', '.join(m)})" for b, m in take.rigid_bodies.items())
        lines.append(f"rigid bodies: {bodies}")
    else:
        lines.append("rigid bodies: none")
    up = take.metadata.get("lab_up")
    lines.append(
        f"lab vertical: {up} ({take.metadata.get('lab_up_source', 'declared')})"
        if up
        else "lab vertical: not declared"
    )
    if take.format != "npz":
        from ictus.io.body import body_vertical

        lines.append(f"body check:   {body_vertical(take).note.removeprefix('lab vertical: ')}")
    if beats is not None:
        lines.append(f"beats:        {beats}")
    if take.metadata.get("truncated"):
        lines.append(f"warning:      {take.metadata['truncated']}")
    missing = take.missing()
    lines.append(
        f"markers:      {take.n_markers}; {int(missing.sum())} missing marker-frames "
        f"({100 * missing.mean():.1f}%)"
    )
    lines += _guess_lines(take)
    lines += _gap_lines(take)
    return lines


def _describe_mat(path: Path, *, unit: str | None, take: str | None) -> list[str]:
    from ictus.io.mocap_toolbox import list_takes, read_mocap_toolbox

    takes = list_takes(path)
    if take is None and len(takes) > 1:
        lines = [
            f"file:         {path}",
            f"format:       {_FORMAT_NAMES['mocap_toolbox']}, {len(takes)} recordings (pick one with --take NAME)",
        ]
        lines += [f"  {t.describe()}" for t in takes]
        return lines
    return describe_take(read_mocap_toolbox(path, unit=unit, take=take))


def describe_file(path: Path, *, unit: str | None = None, take: str | None = None) -> list[str]:
    """Lines describing any file ``ictus`` reads, ending with what the file is for."""
    from ictus.io.kinds import KINDS, sniff

    lines = _describe(path, unit=unit, take=take)
    kind = sniff(path)
    if kind in KINDS:
        first = lines[0]
        width = len(first) - len(first[first.index(":") + 1 :].lstrip())
        lines.append(f"{'used by:':<{width}}{KINDS[kind][1]}")
    return lines


def _describe(path: Path, *, unit: str | None = None, take: str | None = None) -> list[str]:
    from ictus.io.inputs import require_file

    require_file(path)
    if path.suffix.lower() == ".json":
        from ictus.learn.gesture import GeneralisedGesture

        g = GeneralisedGesture.load(path)
        return [
            f"file:         {path}",
            "format:       ictus generalised gesture (JSON)",
            f"method:       {g.method}",
            f"period:       {g.period:g} s ({g.meter} beats per bar)",
            f"channels:     {', '.join(g.channels)}",
            f"key points:   {g.keypoint_times.size} at {', '.join(f'{t:.3f}' for t in g.keypoint_times)} s",
            f"periodic:     {'yes' if g.periodic else 'no'}; velocity target: {g.velocity_source}",
        ]
    from ictus.io.kinds import sniff
    from ictus.io.readers import detect_format, read_take

    if sniff(path) == "audio":
        from ictus.music.audio import load_audio

        audio = load_audio(path, mono=False, min_duration=0.0)
        return [
            f"file:         {path}",
            "format:       audio",
            f"duration:     {audio.duration:.2f} s at {audio.sr} Hz, {audio.y.shape[0]} channel(s)",
        ]
    fmt = detect_format(path)
    if fmt == "mocap_toolbox":
        return _describe_mat(path, unit=unit, take=take)
    if take is not None:
        from ictus.errors import ParameterError

        raise ParameterError(f"--take picks one recording of a MoCap Toolbox .mat file; {path} is {fmt}")
    if fmt == "npz":
        from ictus.io.npz import GESTURES_FORMAT, read_npz

        kind, _arrays = read_npz(path)
        if kind == GESTURES_FORMAT:
            from ictus.io.npz import load_gestures

            g = load_gestures(path)
            return [
                f"file:          {path}",
                "format:        ictus gestures (.npz)",
                f"cycles:        {g.n_cycles} x {g.n_samples} samples x {g.n_dims} channels",
                f"channels:      {', '.join(g.channels)}",
                f"bar duration:  {g.bar_duration:.3f} s ({g.meter} beats per bar)",
                f"normalisation: {g.normalisation}",
                f"bars kept:     {', '.join(str(int(b)) for b in g.bars)}",
            ]
        from ictus.io.npz import load_recording
        from ictus.io.readers import take_from_recording

        rec = load_recording(path)
        beats = (
            f"{rec.beat_times.size} ({rec.n_bars} bars of {rec.meter}), first at {rec.beat_times[0]:.3f} s"
        )
        return describe_take(take_from_recording(rec, source=str(path)), beats=beats)
    return describe_take(read_take(path, unit=unit, format=fmt))


def register(app: typer.Typer) -> None:
    """Add the command(s) of this module to ``app``."""

    @app.command("info")
    def info(
        file: Path = typer.Argument(
            ..., help="A take (.csv Motive/plain, .tsv, .c3d, .mat, .bvh, .npz) or a gesture .json."
        ),
        unit: str = typer.Option(None, "--unit", help="Override the file's length unit (mm, cm, m, inch)."),
        take: str = typer.Option(None, "--take", help="The recording to describe in a .mat holding several."),
    ) -> None:
        """Print what FILE holds: format, frames, frame rate, duration, unit, rigid bodies, markers and gaps."""
        if unit is not None:  # checked even for files that carry their own unit
            from ictus.io.take import unit_scale

            unit_scale(unit, source="--unit")
        lines = describe_file(file, unit=unit, take=take)
        typer.echo("\n".join(lines))
