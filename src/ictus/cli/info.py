"""`ictus info FILE`: what a recording, take, gestures or gesture file holds (format, frames, rate, markers, gaps)."""

from __future__ import annotations

from pathlib import Path

import typer


def _gap_lines(take) -> list[str]:
    gaps = take.gaps()
    width = max([len("marker"), *(len(n) for n in take.marker_names)])
    lines = [f"  {'marker':<{width}}  gaps  missing frames  longest gap"]
    for name in take.marker_names:
        runs = gaps[name]
        missing = sum(g.n_frames for g in runs)
        longest = max((g.n_frames for g in runs), default=0)
        longest_txt = f"{longest} frames ({longest / take.sample_rate:.2f} s)" if longest else "-"
        pct = f" ({100 * missing / take.n_frames:.0f}%)" if missing else ""
        lines.append(f"  {name:<{width}}  {len(runs):>4}  {missing:>8}{pct:<6}  {longest_txt}")
    return lines


_FORMAT_NAMES = {
    "motive": "OptiTrack Motive CSV",
    "qualisys": "Qualisys QTM TSV",
    "c3d": "C3D",
    "plain_csv": "plain CSV (ictus)",
    "npz": "ictus recording (.npz)",
}


def describe_take(take, *, beats=None) -> list[str]:
    """Lines describing a :class:`~ictus.io.take.Take` (and optionally its recording's beats)."""
    fmt = _FORMAT_NAMES.get(take.format, take.format)
    version = take.metadata.get("format_version")
    lines = [
        f"file:         {take.source}",
        f"format:       {fmt}" + (f" (format version {version})" if version else ""),
        f"frames:       {take.n_frames} (first frame {take.first_frame})",
        f"frame rate:   {take.sample_rate:g} Hz",
        f"duration:     {take.duration:.2f} s",
        f"length unit:  {take.unit}" + ("" if take.unit == "m" else " (converted to m)"),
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
    if beats is not None:
        lines.append(f"beats:        {beats}")
    if take.metadata.get("truncated"):
        lines.append(f"warning:      {take.metadata['truncated']}")
    missing = take.missing()
    lines.append(
        f"markers:      {take.n_markers}; {int(missing.sum())} missing marker-frames "
        f"({100 * missing.mean():.1f}%)"
    )
    lines += _gap_lines(take)
    return lines


def describe_file(path: Path, *, unit: str | None = None) -> list[str]:
    """Lines describing any file ``ictus`` reads, ending with what the file is for."""
    from ictus.io.kinds import KINDS, sniff

    lines = _describe(path, unit=unit)
    kind = sniff(path)
    if kind in KINDS:
        first = lines[0]
        width = len(first) - len(first[first.index(":") + 1 :].lstrip())
        lines.append(f"{'used by:':<{width}}{KINDS[kind][1]}")
    return lines


def _describe(path: Path, *, unit: str | None = None) -> list[str]:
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
            ..., help="A take (.csv Motive/plain, .tsv, .c3d, .npz) or a gesture .json."
        ),
        unit: str = typer.Option(None, "--unit", help="Override the file's length unit (mm, cm, m)."),
    ) -> None:
        """Print what FILE holds: format, frames, frame rate, duration, unit, rigid bodies, markers and gaps."""
        if unit is not None:  # checked even for files that carry their own unit
            from ictus.io.take import unit_scale

            unit_scale(unit, source="--unit")
        lines = describe_file(file, unit=unit)
        typer.echo("\n".join(lines))
