"""Clicks of a recorded metronome track, for the beats of a motion-capture take (``--beats clicks.wav``)."""

from __future__ import annotations

import os

import numpy as np


def beats_from_audio(path: str | os.PathLike, meter: int = 4) -> np.ndarray:
    """Beat times (s) detected in a recorded metronome track (audio on the take's clock), shape (n_beats,).

    The beat detector that :func:`ictus.io.beats_source.resolve_beats` takes: :func:`ictus.music.audio.load_audio`
    then :func:`ictus.music.beats.track_beats` (a metronome starts on a bar line, so the first click is taken as
    a downbeat by the caller, whatever the tracker thinks of the phase).

    Raises
    ------
    FormatError, DataError
        Unreadable, silent or too short audio.
    """
    from ictus.music.audio import load_audio
    from ictus.music.beats import track_beats

    audio = load_audio(path)
    beats = track_beats(y=audio.y, sr=audio.sr, meter=meter)
    return np.asarray(beats.times, dtype=np.float64)
