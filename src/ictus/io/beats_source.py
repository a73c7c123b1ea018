"""Metronome beat times for a motion-capture take: from a beat file, from a tempo, or from a recorded click track.

Motion-capture files do not store the metronome, so ``ictus preprocess take.csv`` needs one of these
(``--beats FILE`` — a text file or an audio file —, or ``--bpm`` with ``--first-beat``).
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ictus._validate import positive_int
from ictus.errors import DataError, FormatError, ParameterError
from ictus.io.inputs import require_file

logger = logging.getLogger(__name__)

#: fastest tempo accepted (beats/min): the real 1 s C3D test file needs 1000 BPM to hold 3 bars
MAX_BPM = 1000.0
MIN_BPM = 1.0
AUDIO_SUFFIXES = (".wav", ".flac", ".ogg", ".mp3", ".aif", ".aiff")


@dataclass(frozen=True, eq=False)
class BeatSource:
    """Beat times (s from the take's first frame) and where they came from (``file``, ``bpm``, ``audio``)."""

    times: np.ndarray
    origin: str
    description: str


def beats_from_file(path: str | os.PathLike, *, meter: int = 4) -> np.ndarray:
    """Beat times in seconds from a text beat file (one time per line, or ``time beat_in_bar``, ``#`` comments).

    When the file numbers the beats in the bar, beats before the first downbeat are dropped, so the first
    returned beat is a downbeat (a :class:`~ictus.data.Recording` requires it).

    Raises
    ------
    FormatError
        Not a readable beat file (the message names the line).
    """
    path = require_file(path, "beat file")
    from ictus.music.beatfile import read_beats

    beats = read_beats(path, meter=meter)
    times = np.asarray(beats.times, dtype=np.float64)
    if beats.metadata.get("has_beat_in_bar"):
        downbeats = np.flatnonzero(beats.beat_in_bar == 1)
        if downbeats.size == 0:
            raise FormatError(f"{path}: no beat is numbered 1 (a downbeat); cannot find the bar lines")
        times = times[downbeats[0] :]
    return times


def beats_from_bpm(bpm: float, *, duration: float, first_beat: float = 0.0) -> np.ndarray:
    """Beat times of a steady metronome: ``first_beat + k * 60 / bpm`` up to ``duration`` seconds.

    Examples
    --------
    >>> beats_from_bpm(120, duration=2.0).tolist()
    [0.0, 0.5, 1.0, 1.5, 2.0]
    """
    try:
        bpm = float(bpm)
        first_beat = float(first_beat)
    except (TypeError, ValueError):
        raise ParameterError(f"bpm and first_beat must be numbers, got {bpm!r} and {first_beat!r}") from None
    if not np.isfinite(bpm) or bpm <= 0:
        raise ParameterError(f"--bpm must be a positive number of beats per minute, got {bpm:g}")
    if not np.isfinite(first_beat) or first_beat < 0:
        raise ParameterError(f"--first-beat must be a time >= 0 s, got {first_beat:g}")
    if not MIN_BPM <= bpm <= MAX_BPM:
        raise ParameterError(
            f"--bpm {bpm:g} is not a metronome tempo; use 20-400 BPM ({MIN_BPM:g}-{MAX_BPM:g} is accepted)"
        )
    if not 20 <= bpm <= 400:
        logger.info("a metronome at %g BPM is outside the usual 20-400 BPM", bpm)
    period = 60.0 / bpm  # [s/beat] = [60 s/min] / [beats/min]
    n = int(np.floor((duration - first_beat) / period + 1e-9)) + 1 if duration >= first_beat else 0
    return first_beat + np.arange(max(n, 0)) * period


def beats_from_audio(path: str | os.PathLike, *, meter: int = 4) -> np.ndarray:
    """Beat times detected in a recorded metronome track (audio on the take's clock).

    The first detected click is taken as a downbeat (a metronome starts on a bar line). Uses :func:`ictus.music.audio.load_audio` and :func:`ictus.music.beats.track_beats`.

    Raises
    ------
    ParameterError
        If ictus's beat tracker is not available in this installation.
    FormatError, DataError
        Unreadable, silent or too short audio.
    """
    try:
        from ictus.music.audio import load_audio
        from ictus.music.beats import track_beats
    except ImportError as exc:
        raise ParameterError(
            f"{path}: detecting beats in audio needs ictus.music.beats ({exc}); pass a beat text file or --bpm"
        ) from None
    audio = load_audio(path)
    # a metronome starts on a bar line: the first click is beat 1, whatever the tracker thinks of the phase
    beats = track_beats(y=audio.y, sr=audio.sr, meter=meter)
    return np.asarray(beats.times, dtype=np.float64)


def resolve_beats(
    *,
    duration: float,
    beats: str | os.PathLike | None = None,
    bpm: float | None = None,
    first_beat: float | None = None,
    meter: int = 4,
    source: str = "take",
) -> BeatSource:
    """Beat times for a take of ``duration`` seconds from exactly one of ``beats`` (file) or ``bpm``.

    Beats outside ``[0, duration]`` are dropped. A :class:`~ictus.data.Recording` needs at least 3 whole
    bars (``3 * meter + 1`` beats) inside the take.

    Parameters
    ----------
    duration : float
        Time of the take's last frame in seconds (``(n_frames - 1) / rate``): a beat after it has no data.
    beats : path, optional
        A text beat file, or an audio file (``.wav``, ``.flac``, ``.ogg``, ``.mp3`` …) holding the metronome.
    bpm, first_beat : float, optional
        Metronome tempo (beats/min) and time of its first beat (s, default 0), instead of ``beats``.
    meter : int
        Beats per bar.
    source : str
        The take's file name, for messages.

    Raises
    ------
    ParameterError
        Neither or both of ``beats`` and ``bpm``, ``first_beat`` without ``bpm``, a bad tempo.
    DataError
        Fewer than 3 whole bars of beats inside the take.
    """
    meter = positive_int(meter, "meter")
    if beats is not None and bpm is not None:
        raise ParameterError("give either --beats FILE or --bpm, not both")
    if first_beat is not None and bpm is None:
        raise ParameterError("--first-beat needs --bpm (with --beats FILE the file gives the first beat)")
    if beats is None and bpm is None:
        raise ParameterError(
            f"{source} holds no metronome beats; pass --beats FILE (beat times or a metronome recording) "
            "or --bpm BPM [--first-beat SECONDS]"
        )
    if bpm is not None:
        times = beats_from_bpm(bpm, duration=duration, first_beat=first_beat or 0.0)
        origin, description = "bpm", f"{float(bpm):g} BPM from {float(first_beat or 0.0):g} s"
    elif Path(beats).suffix.lower() in AUDIO_SUFFIXES:
        times = beats_from_audio(beats, meter=meter)
        origin, description = "audio", f"detected in {beats}"
    else:
        times = beats_from_file(beats, meter=meter)
        origin, description = "file", str(beats)
    inside = times[(times >= 0) & (times <= duration + 1e-9)]
    if inside.size < times.size:
        logger.info(
            "%s: %d beat(s) outside the take's %.2f s dropped", source, times.size - inside.size, duration
        )
    if (inside.size - 1) // meter < 3:
        raise DataError(
            f"{source}: only {inside.size} beat(s) ({description}) fall inside the take's {duration:.2f} s; "
            f"a recording needs at least 3 whole bars ({3 * meter + 1} beats in {meter}/4)"
        )
    return BeatSource(times=inside, origin=origin, description=description)
