"""Conduct a piece of music with a learned gesture: audio → beats → loudness → adapted trajectory (paper §4).

:func:`conduct` is the library-level pipeline behind ``ictus conduct``; it validates everything and returns a
:class:`Performance` that the writers (CSV/JSON targets, Fig. 13, video, web player) take as it is.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ictus._validate import positive_float, positive_int
from ictus.conduct.adapt import TIMINGS, adapt, goal_errors, pattern_centre
from ictus.errors import DataError, ParameterError
from ictus.learn.gesture import GeneralisedGesture
from ictus.music.types import Beats, Trajectory

logger = logging.getLogger(__name__)

Progress = Callable[[str, int, int], None] | None

#: Amplitude gain at the quietest and loudest passages (fraction of the learned amplitude).
MIN_GAIN, MAX_GAIN = 0.6, 1.0
#: Loudness smoothing (s): about a bar, so the amplitude swells with the phrase instead of twitching per beat.
LOUDNESS_SMOOTH_S = 2.0
#: Beats may run this far past the end of the audio (s) before a beat file counts as another piece's.
_BEAT_SLACK_S = 0.5


@dataclass(frozen=True, eq=False)
class Performance:
    """A conducted piece: the music, the beats used, the loudness and the adapted trajectory.

    Parameters
    ----------
    audio : ictus.music.audio.Audio
        The decoded music (mono).
    gesture : GeneralisedGesture
        The learned bar that was adapted.
    beats : Beats
        Beat times (s) and ``beat_in_bar`` the goal points were mapped onto.
    trajectory : Trajectory
        Targets from 0 s to the end of the audio at ``rate`` Hz.
    loudness : ictus.music.loudness.Loudness or None
        The envelope that scaled the amplitude (``None`` with ``loudness=False``).
    goal_error : array, shape (n_beats,)
        Distance (m) between the sampled trajectory and the (gain-scaled) goal point at each beat.
    timing : str
        ``"linear"`` or ``"smooth"``.
    model : str
        Name for players and reports (``"model 1"`` … from the gesture's metadata, else its method).
    """

    audio: Any
    gesture: GeneralisedGesture
    beats: Beats
    trajectory: Trajectory
    loudness: Any
    goal_error: np.ndarray
    timing: str
    model: str
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def duration(self) -> float:
        """Length of the music in seconds."""
        return float(self.audio.duration)

    def outline(self, n_samples: int = 240) -> np.ndarray:
        """One bar of the gesture at the median gain, about the pattern centre, shape (n_samples, n_spatial)."""
        t = np.arange(n_samples) * self.gesture.period / n_samples
        c = pattern_centre(self.gesture)
        return c + float(np.median(self.trajectory.gain)) * (self.gesture.position(t) - c)

    def goal_points(self) -> np.ndarray:
        """Goal-point positions at the median gain, shape (meter, n_spatial)."""
        c = pattern_centre(self.gesture)
        return c + float(np.median(self.trajectory.gain)) * (
            self.gesture.position(self.gesture.goal_times) - c
        )


def load_gesture(gesture: GeneralisedGesture | str | os.PathLike) -> GeneralisedGesture:
    """A :class:`GeneralisedGesture` as given, or read from its JSON file."""
    if isinstance(gesture, GeneralisedGesture):
        return gesture
    if isinstance(gesture, str | os.PathLike):
        return GeneralisedGesture.load(gesture)
    raise ParameterError(
        f"gesture must be a GeneralisedGesture or a gesture JSON path, got {type(gesture).__name__}"
    )


def relabel_bars(beats: Beats, first_downbeat: float) -> Beats:
    """The same beat times with the beat nearest ``first_downbeat`` (s) and every ``meter``-th from it as beat 1."""
    from ictus.music.downbeat import assign_bars

    phase = int(np.argmin(np.abs(beats.times - float(first_downbeat)))) % beats.meter
    return Beats(
        times=beats.times, beat_in_bar=assign_bars(beats.n_beats, meter=beats.meter, phase=phase),
        meter=beats.meter, tempo_times=beats.tempo_times, tempo_bpm=beats.tempo_bpm,
        confidence=beats.confidence, source=beats.source,
        metadata={**beats.metadata, "first_downbeat": float(first_downbeat)},
    )  # fmt: skip


def _model_name(gesture: GeneralisedGesture, source: Any = None) -> str:
    """``model <n>`` from the gesture's metadata, else the gesture file's stem, else its method."""
    meta = gesture.metadata
    if "model" in meta:
        return f"model {meta['model']}"
    if isinstance(source, str | os.PathLike):
        return Path(source).stem
    return str(gesture.method)


def conduct(
    audio_path: str | os.PathLike,
    gesture: GeneralisedGesture | str | os.PathLike,
    *,
    beats: Beats | str | os.PathLike | None = None,
    meter: int = 4,
    first_downbeat: float | None = None,
    timing: str = "linear",
    rate: float = 100.0,
    loudness: bool = True,
    progress: Progress = None,
) -> Performance:
    """Beat time to a piece of music with a learned gesture.

    Parameters
    ----------
    audio_path : path-like
        The music (WAV, FLAC, OGG, MP3), at least 1 s long and not silent.
    gesture : GeneralisedGesture or path-like
        The learned bar (or its JSON); its ``meter`` must equal ``meter``.
    beats : Beats, path-like or None
        Beats to use as they are (a :class:`Beats` or a beat file: one time per line, optionally
        ``time beat_in_bar``); ``None`` tracks them with :func:`ictus.music.beats.track_beats`.
    meter : int
        Beats per bar.
    first_downbeat : float, optional
        Time (s) of a downbeat; overrides the estimated (or file's) bar phase.
    timing : {"linear", "smooth"}
        Time mapping between goal points (see :func:`ictus.conduct.adapt.adapt`).
    rate : float
        Trajectory sampling rate in Hz.
    loudness : bool
        Scale the amplitude between 0.6× (quiet) and 1× (loud) of the learned gesture by the RMS loudness.
    progress : callable(description, completed, total), optional

    Returns
    -------
    Performance

    Raises
    ------
    FormatError
        Unreadable audio, gesture or beat file.
    DataError
        Silent or too short audio, fewer than 2 beats, beats far past the end of the audio.
    ParameterError
        Bad ``timing``, ``rate``, ``meter`` (or one that differs from the gesture's), ``first_downbeat``.

    Examples
    --------
    >>> perf = conduct("song.wav", "gesture.json")  # doctest: +SKIP
    >>> float(perf.goal_error.max()) < 1e-3  # doctest: +SKIP
    True
    """
    from ictus.music.audio import load_audio

    if timing not in TIMINGS:
        raise ParameterError(f"timing must be one of {TIMINGS}, got {timing!r}")
    rate = positive_float(rate, "rate")
    meter = positive_int(meter, "meter")
    if first_downbeat is not None and (not np.isfinite(first_downbeat) or first_downbeat < 0):
        raise ParameterError(f"first_downbeat must be a time >= 0 s, got {first_downbeat!r}")
    source = gesture
    gesture = load_gesture(gesture)
    if gesture.meter != meter:
        raise ParameterError(
            f"the gesture beats {gesture.meter} per bar but meter is {meter}; pass meter={gesture.meter} "
            f"or learn a gesture in {meter}/4"
        )
    steps = 4
    if progress:
        progress("conducting", 0, steps)
    audio = load_audio(audio_path)
    if first_downbeat is not None and first_downbeat > audio.duration:
        raise ParameterError(
            f"first_downbeat {first_downbeat:g} s is after the end of the audio ({audio.duration:.2f} s); "
            "give the time of a downbeat inside the piece"
        )
    if progress:
        progress("conducting", 1, steps)
    if beats is None:
        from ictus.music.beats import track_beats

        beats_used = track_beats(
            y=audio.y, sr=audio.sr, meter=meter, first_downbeat=first_downbeat, progress=progress
        )
    else:
        if isinstance(beats, Beats):
            beats_used = beats
        else:
            from ictus.music.beatfile import read_beats

            beats_used = read_beats(beats, meter=meter)
        if beats_used.meter != meter:
            raise ParameterError(
                f"the beats have meter {beats_used.meter} but meter is {meter}; fix the beat file's beat_in_bar"
            )
        if first_downbeat is not None:
            beats_used = relabel_bars(beats_used, first_downbeat)
        if beats_used.times[-1] > audio.duration + _BEAT_SLACK_S:
            raise DataError(
                f"beats run to {beats_used.times[-1]:.2f} s but the audio lasts {audio.duration:.2f} s; "
                "is the beat file for this piece?"
            )
    if beats_used.n_beats < 2:
        raise DataError(f"found {beats_used.n_beats} beat(s) in {audio_path}; need at least 2 to conduct")
    if progress:
        progress("conducting", 2, steps)
    loud = None
    gain = None
    if loudness:
        from ictus.music.loudness import loudness_envelope

        loud = loudness_envelope(y=audio.y, sr=audio.sr, smooth_s=LOUDNESS_SMOOTH_S)
        gain = loud.gain_function(min_gain=MIN_GAIN, max_gain=MAX_GAIN)  # C¹: no velocity kinks

    trajectory = adapt(
        gesture, beats_used, rate=rate, timing=timing, gain=gain, gain_limits=(MIN_GAIN, MAX_GAIN),
        t_end=audio.duration,
    )  # fmt: skip
    if progress:
        progress("conducting", 3, steps)
    errors = goal_errors(trajectory, gesture)
    if progress:
        progress("conducting", 4, steps)
    logger.info(
        "conducted %s: %d beats, %s timing, max goal error %.2g m",
        audio_path, beats_used.n_beats, timing, np.nanmax(errors) if errors.size else float("nan"),
    )  # fmt: skip
    return Performance(
        audio=audio,
        gesture=gesture,
        beats=beats_used,
        trajectory=trajectory,
        loudness=loud,
        goal_error=errors,
        timing=timing,
        model=_model_name(gesture, source),
        metadata={"audio_path": str(Path(audio_path)), "rate": rate, "loudness": bool(loudness)},
    )
