"""Metronome beat times for a motion-capture take: from a beat file, from a tempo, or from a recorded click track.

Motion-capture files do not store the metronome, so ``ictus preprocess take.csv`` needs one of these
(``--beats FILE`` — a text file or an audio file —, or ``--bpm`` with ``--first-beat``). Clicks in an audio
file are found by a detector the caller passes (:func:`ictus.music.metronome.beats_from_audio`), so that
``io`` never imports the music side.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ictus._validate import positive_int
from ictus.errors import DataError, FormatError, ParameterError
from ictus.io.inputs import require_file

logger = logging.getLogger(__name__)

#: fastest tempo accepted (beats/min): the real 1 s C3D test file needs 1000 BPM to hold 3 bars
MAX_BPM = 1000.0
MIN_BPM = 1.0
AUDIO_SUFFIXES = (".wav", ".flac", ".ogg", ".mp3", ".aif", ".aiff")

#: ``detector(path, meter)`` → beat times (s) of the clicks in a recorded metronome track.
BeatDetector = Callable[[Path, int], np.ndarray]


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
    from ictus.io.beatfile import read_beat_file

    table = read_beat_file(path)
    times = np.asarray(table.times, dtype=np.float64)
    if table.beat_in_bar is not None:
        downbeats = np.flatnonzero(table.beat_in_bar == 1)
        if downbeats.size == 0:
            raise FormatError(f"{path}: no beat is numbered 1 (a downbeat); cannot find the bar lines")
        times = times[downbeats[0] :]
    return times


def check_bpm(bpm: Any) -> float:
    """A metronome tempo in BPM as a float: finite, positive and within ``MIN_BPM``-``MAX_BPM``.

    Examples
    --------
    >>> check_bpm("120")
    120.0
    >>> check_bpm(float("inf"))
    Traceback (most recent call last):
    ...
    ictus.errors.ParameterError: --bpm must be a positive number of beats per minute, got inf
    """
    if isinstance(bpm, bool):
        raise ParameterError(f"bpm must be a number, got {bpm!r}")
    try:
        bpm = float(bpm)
    except (TypeError, ValueError):
        raise ParameterError(f"bpm must be a number, got {bpm!r}") from None
    if not np.isfinite(bpm) or bpm <= 0:
        raise ParameterError(f"--bpm must be a positive number of beats per minute, got {bpm:g}")
    if not MIN_BPM <= bpm <= MAX_BPM:
        raise ParameterError(
            f"--bpm {bpm:g} is not a metronome tempo; use 20-400 BPM ({MIN_BPM:g}-{MAX_BPM:g} is accepted)"
        )
    if not 20 <= bpm <= 400:
        logger.info("a metronome at %g BPM is outside the usual 20-400 BPM", bpm)
    return bpm


def beats_from_bpm(bpm: float, *, duration: float, first_beat: float = 0.0) -> np.ndarray:
    """Beat times of a steady metronome: ``first_beat + k * 60 / bpm`` up to ``duration`` seconds.

    Examples
    --------
    >>> beats_from_bpm(120, duration=2.0).tolist()
    [0.0, 0.5, 1.0, 1.5, 2.0]
    """
    bpm = check_bpm(bpm)
    try:
        first_beat = float(first_beat)
    except (TypeError, ValueError):
        raise ParameterError(f"first_beat must be a number, got {first_beat!r}") from None
    if not np.isfinite(first_beat) or first_beat < 0:
        raise ParameterError(f"--first-beat must be a time >= 0 s, got {first_beat:g}")
    period = 60.0 / bpm  # [s/beat] = [60 s/min] / [beats/min]
    n = int(np.floor((duration - first_beat) / period + 1e-9)) + 1 if duration >= first_beat else 0
    return first_beat + np.arange(max(n, 0)) * period


def resolve_beats(
    *,
    duration: float,
    beats: str | os.PathLike | None = None,
    bpm: float | None = None,
    first_beat: float | None = None,
    meter: int = 4,
    source: str = "take",
    beat_detector: BeatDetector | None = None,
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
    beat_detector : callable(path, meter) -> array, optional
        Finds the clicks in an audio ``beats`` file (``ictus.music.metronome.beats_from_audio``, which the CLI
        passes; ``io`` does not import the music side itself).

    Raises
    ------
    ParameterError
        Neither or both of ``beats`` and ``bpm``, ``first_beat`` without ``bpm``, a bad tempo, an audio
        ``beats`` file without a ``beat_detector``.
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
        if beat_detector is None:
            raise ParameterError(
                f"{beats} is an audio file: finding its clicks needs the beat tracker; pass "
                "beat_detector=ictus.music.metronome.beats_from_audio (the ictus CLI does), or a beat text file"
            )
        times = np.asarray(beat_detector(Path(beats), meter), dtype=np.float64)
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
