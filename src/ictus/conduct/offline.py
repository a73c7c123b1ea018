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

from ictus._validate import positive_float
from ictus.conduct.adapt import TIMINGS, goal_errors, pattern_centre
from ictus.errors import DataError, ParameterError
from ictus.learn.gesture import GeneralisedGesture
from ictus.meter import TimeSignature, parse_meter
from ictus.music.types import Beats, Trajectory

logger = logging.getLogger(__name__)

Progress = Callable[[str, int, int], None] | None

#: Trajectory sampling rates conduct() accepts (Hz): from a slow plotter to a fast robot controller.
MIN_RATE, MAX_RATE = 1.0, 10_000.0
#: Where the goal points sit: on the beats after the strokes' extrema (paper), or at the extrema themselves.
GOAL_POINTS = ("beats", "extrema")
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
    gestures : dict
        Every gesture by time signature that the piece's meter sections used (``gesture`` is the first's).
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
    gestures: dict[str, GeneralisedGesture] = field(default_factory=dict)

    def __repr__(self) -> str:
        return (
            f"Performance({self.model}, {self.duration:.1f} s of music, {self.beats.times.size} beats, "
            f"timing {self.timing}, {self.trajectory.t.size} samples at {self.trajectory.rate:g} Hz)"
        )

    @property
    def duration(self) -> float:
        """Length of the music in seconds."""
        return float(self.audio.duration)

    def outline(self, n_samples: int = 240, gesture: GeneralisedGesture | None = None) -> np.ndarray:
        """One bar of the gesture (default: the first section's) at the median gain, about the pattern centre,
        shape (n_samples, n_spatial)."""
        g = self.gesture if gesture is None else gesture
        t = np.arange(n_samples) * g.period / n_samples
        c = pattern_centre(g)
        return c + float(np.median(self.trajectory.gain)) * (g.position(t) - c)

    def pattern_outlines(self, n_samples: int = 240) -> list[dict[str, Any]]:
        """Every pattern conducted with its drawing: :attr:`patterns` entries plus ``outline`` (n_samples,
        n_spatial) and ``goal_points`` (meter, n_spatial), at the median gain like :meth:`outline`."""
        out = []
        for p in self.patterns:
            g = self.gestures.get(p["time_signature"], self.gesture)
            out.append(
                {
                    **p,
                    "outline": self.outline(n_samples, gesture=g),
                    "goal_points": self.goal_points(gesture=g),
                }
            )
        return out

    @property
    def patterns(self) -> list[dict[str, Any]]:
        """The patterns conducted: ``[{"start_s", "time_signature", "model"}, …]`` (one per meter section)."""
        from ictus.conduct.builtin import gesture_time_signature

        return list(self.metadata.get("patterns", [])) or [
            {"start_s": 0.0, "time_signature": gesture_time_signature(self.gesture), "model": self.model}
        ]

    @property
    def meter_label(self) -> str:
        """``"3/4"``, or the sections' meters joined by arrows (``"4/4 → 3/4"``)."""
        return " → ".join(p["time_signature"] for p in self.patterns)

    def first_section(self) -> tuple[GeneralisedGesture, Trajectory]:
        """The first pattern's gesture and the trajectory restricted to its beats (for Fig. 13)."""
        if len(self.patterns) < 2:
            return self.gesture, self.trajectory
        from dataclasses import replace

        g = self.gestures[self.patterns[0]["time_signature"]]
        stop = int(np.searchsorted(self.beats.times, self.patterns[1]["start_s"] - 1e-9))
        sub = Beats(
            times=self.beats.times[:stop], beat_in_bar=(self.beats.beat_in_bar[:stop] - 1) % g.meter + 1,
            meter=g.meter, source=self.beats.source,
        )  # fmt: skip
        return g, replace(self.trajectory, beats=sub)

    def goal_points(self, gesture: GeneralisedGesture | None = None) -> np.ndarray:
        """Goal-point positions of the gesture (default: the first section's) at the median gain, shape
        (meter, n_spatial)."""
        g = self.gesture if gesture is None else gesture
        c = pattern_centre(g)
        return c + float(np.median(self.trajectory.gain)) * (g.position(g.goal_times) - c)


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
    if "builtin" in meta:
        return f"built-in {meta['builtin']}"
    if "model" in meta:
        return f"model {meta['model']}"
    if isinstance(source, str | os.PathLike):
        return Path(source).stem
    return str(gesture.method)


def _single_gesture(gesture: Any) -> bool:
    """One gesture (object or JSON file), not a folder, list or mapping of them."""
    if isinstance(gesture, GeneralisedGesture):
        return True
    return isinstance(gesture, str | os.PathLike) and not Path(gesture).is_dir()


def conduct(
    audio_path: str | os.PathLike,
    gesture: Any = None,
    *,
    beats: Beats | str | os.PathLike | None = None,
    meter: str | int | TimeSignature | None = None,
    first_downbeat: float | None = None,
    timing: str = "linear",
    rate: float = 100.0,
    loudness: bool = True,
    goal_points: str = "beats",
    progress: Progress = None,
) -> Performance:
    """Beat time to a piece of music with a learned gesture, or with the built-in gesture of each meter.

    Parameters
    ----------
    audio_path : path-like
        The music (WAV, FLAC, OGG, MP3), at least 1 s long and not silent.
    gesture : GeneralisedGesture, path, folder, list or {time signature: gesture}, optional
        One gesture (its meter is then the music's, as before); or several, one per meter, or a folder of
        gesture JSON files; ``None`` uses the built-in gestures (:mod:`ictus.conduct.builtin`). With several or
        none, the meter is estimated section by section and each section is conducted with its meter's
        gesture, switching at the bar line (:mod:`ictus.conduct.meters`).
    beats : Beats, path-like or None
        Beats to use as they are (a :class:`Beats` or a beat file: one time per line, optionally
        ``time beat_in_bar``); ``None`` tracks them with :func:`ictus.music.beats.track_beats`.
    meter : str, int or TimeSignature, optional
        ``"3/4"``, ``"6/8"`` … (an int N is N/4); default the single gesture's meter, else estimated.
    first_downbeat : float, optional
        Time (s) of a downbeat; overrides the estimated (or file's) bar phase.
    timing : {"linear", "smooth"}
        Time mapping between goal points (see :func:`ictus.conduct.adapt.adapt`).
    rate : float
        Trajectory sampling rate in Hz.
    goal_points : {"beats", "extrema"}
        ``"beats"`` (the paper): the gesture's goal points, about 0.25 s after each stroke's extremum as people
        beat, land on the beats. ``"extrema"`` (beyond the paper): the bar is delayed so that the extrema land on
        the beats (:func:`ictus.conduct.extrema.at_extrema`), which a musician watching a player may prefer.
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
        Bad ``timing``, ``rate``, ``meter`` (or one that differs from the single gesture's), ``first_downbeat``.

    Examples
    --------
    >>> perf = conduct("waltz.wav")  # doctest: +SKIP
    >>> perf.meter_label, perf.beats.beat_in_bar[:4].tolist()  # doctest: +SKIP
    ('3/4', [1, 2, 3, 1])
    """
    from ictus.conduct.builtin import gesture_time_signature
    from ictus.conduct.meters import conduct_sections, gestures_by_meter
    from ictus.music.audio import load_audio

    if not isinstance(timing, str) or timing not in TIMINGS:
        raise ParameterError(f"timing must be one of {TIMINGS}, got {timing!r}")
    rate = positive_float(rate, "rate")
    if not MIN_RATE <= rate <= MAX_RATE:
        raise ParameterError(f"rate must be between {MIN_RATE:g} and {MAX_RATE:g} Hz, got {rate:g}")
    given = parse_meter(meter) if meter is not None else None
    if first_downbeat is not None:
        try:
            first_downbeat = float(first_downbeat)
        except (TypeError, ValueError):
            raise ParameterError(
                f"first_downbeat must be a time in seconds, got {first_downbeat!r}"
            ) from None
        if not np.isfinite(first_downbeat) or first_downbeat < 0:
            raise ParameterError(f"first_downbeat must be a time >= 0 s, got {first_downbeat!r}")
    if not isinstance(loudness, bool | np.bool_):
        raise ParameterError(f"loudness must be True or False, got {loudness!r}")
    if not isinstance(goal_points, str) or goal_points not in GOAL_POINTS:
        raise ParameterError(f"goal_points must be one of {GOAL_POINTS}, got {goal_points!r}")
    source = gesture
    if _single_gesture(gesture):
        one = load_gesture(gesture)
        label = gesture_time_signature(one)
        if given is None:
            given = parse_meter(label)
        if given.label != label and not (given.beats == one.meter and "time_signature" not in one.metadata):
            raise ParameterError(
                f"the gesture ({label}) beats {one.meter} per bar but meter is {given.label}; pass "
                f"meter={label!r} or learn a gesture in {given.label}"
            )
        gestures = {given.label: one}
    else:
        gestures = gestures_by_meter(gesture)
    if goal_points == "extrema":
        from ictus.conduct.extrema import at_extrema

        gestures = {label: at_extrema(g) for label, g in gestures.items()}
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
            y=audio.y, sr=audio.sr, meter=given, first_downbeat=first_downbeat, progress=progress
        )
    else:
        n_meter = given.beats if given is not None else 4
        if isinstance(beats, Beats):
            beats_used = beats
        else:
            from ictus.music.beatfile import read_beats

            beats_used = read_beats(beats, meter=n_meter)
        if given is not None and beats_used.meter != given.beats:
            raise ParameterError(
                f"the beats have meter {beats_used.meter} but meter is {given.label}; fix the beat file's "
                "beat_in_bar"
            )
        if "time_signature" not in beats_used.metadata:
            label = given.label if given is not None else f"{beats_used.meter}/4"
            beats_used = Beats(
                times=beats_used.times, beat_in_bar=beats_used.beat_in_bar, meter=beats_used.meter,
                tempo_times=beats_used.tempo_times, tempo_bpm=beats_used.tempo_bpm,
                confidence=beats_used.confidence, source=beats_used.source,
                metadata={**beats_used.metadata, "time_signature": label},
            )  # fmt: skip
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

    if len(gestures) == 1 and given is not None:
        beats_used = _with_sections(beats_used, given.label)
    trajectory, sections = conduct_sections(
        gestures, beats_used, rate=rate, timing=timing, gain=gain, gain_limits=(MIN_GAIN, MAX_GAIN),
        t_end=audio.duration,
    )  # fmt: skip
    if progress:
        progress("conducting", 3, steps)
    used = {sec.time_signature: gestures[sec.time_signature] for sec in sections}
    first = used[sections[0].time_signature]
    errors = np.concatenate([_section_errors(trajectory, used[sec.time_signature], sec) for sec in sections])
    if progress:
        progress("conducting", 4, steps)
    logger.info(
        "conducted %s: %d beats, %s timing, patterns %s, max goal error %.2g m",
        audio_path, beats_used.n_beats, timing, [sec.time_signature for sec in sections],
        np.nanmax(errors) if errors.size else float("nan"),
    )  # fmt: skip
    return Performance(
        audio=audio,
        gesture=first,
        beats=beats_used,
        trajectory=trajectory,
        loudness=loud,
        goal_error=errors,
        timing=timing,
        model=_model_name(first, source if _single_gesture(source) else None),
        metadata={
            "audio_path": str(Path(audio_path)), "rate": rate, "loudness": bool(loudness),
            "patterns": trajectory.metadata["patterns"],
        },
        gestures=used,
    )  # fmt: skip


def _with_sections(beats: Beats, label: str) -> Beats:
    """``beats`` in one meter section of ``label`` (a given meter overrides what the tracker found)."""
    if beats.metadata.get("meter_sections") == [(0.0, label)]:
        return beats
    return Beats(
        times=beats.times, beat_in_bar=beats.beat_in_bar, meter=beats.meter, tempo_times=beats.tempo_times,
        tempo_bpm=beats.tempo_bpm, confidence=beats.confidence, source=beats.source,
        metadata={**beats.metadata, "time_signature": label, "meter_sections": [(0.0, label)]},
    )  # fmt: skip


def _section_errors(trajectory: Trajectory, gesture: GeneralisedGesture, sec) -> np.ndarray:
    """Goal errors (m) of the beats of one pattern section."""
    from dataclasses import replace

    b = trajectory.beats
    sub = Beats(
        times=b.times[sec.start : sec.stop], beat_in_bar=(b.beat_in_bar[sec.start : sec.stop] - 1) % gesture.meter + 1,
        meter=gesture.meter, source=b.source,
    )  # fmt: skip
    if sub.n_beats < 2:
        return np.full(sub.n_beats, np.nan)
    meta = {k: v for k, v in trajectory.metadata.items() if k != "centre"}  # each pattern has its own centre
    return goal_errors(replace(trajectory, beats=sub, metadata=meta), gesture)
