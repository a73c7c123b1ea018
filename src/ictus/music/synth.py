"""Synthesise demo music with exactly known beats: drums, bass, chord pad and melody under an expressive tempo
and dynamics curve, and a click-and-tone tempo glide for testing that a tracker follows tempo changes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ictus._validate import check_random_state, positive_float, positive_int
from ictus.errors import ParameterError
from ictus.music.types import Beats

#: Default tempo profile of :func:`synthesise_demo`: (fraction of the duration, BPM), linear in between —
#: steady, accelerando, steady, ritardando, a tempo.
DEFAULT_TEMPO = (
    (0.0, 96.0),
    (0.2, 96.0),
    (0.4, 124.0),
    (0.6, 124.0),
    (0.8, 84.0),
    (0.88, 84.0),
    (1.0, 100.0),
)
#: Shortest time span (s) the tempo profile's fractions refer to: a piece shorter than this plays the beginning
#: of the profile at the pace of a 30-s piece instead of squeezing all of it in (at 10 s the default profile
#: would change by 40 BPM within 2 s, 3 beats, with no tempo held longer than 2 s).
MIN_TEMPO_SPAN_S = 30.0
#: Default dynamics of :func:`synthesise_demo`: (fraction of the duration, level in [0, 1]); level 0 is
#: -24 dB, level 1 is 0 dB — piano, crescendo, forte, diminuendo, mezzo-forte.
DEFAULT_DYNAMICS = ((0.0, 0.3), (0.15, 0.3), (0.45, 1.0), (0.6, 1.0), (0.85, 0.15), (1.0, 0.6))
#: Dynamic range in dB between level 0 and level 1.
DYNAMIC_RANGE_DB = 24.0

# chord progression (I vi IV V in C): root MIDI note of the bass and the pad's triad
_CHORDS = ((36, (60, 64, 67)), (33, (57, 60, 64)), (29, (53, 57, 60)), (31, (55, 59, 62)))
_PENTATONIC = (72, 74, 76, 79, 81, 84)


@dataclass(frozen=True, eq=False)
class DemoMusic:
    """Synthesised music and its exact ground truth.

    Parameters
    ----------
    y : array of float32, shape (n_samples,)
        Mono audio in [-1, 1].
    sr : int
        Sampling rate in Hz.
    beats : Beats
        The exact beat times (s), ``beat_in_bar`` and the instantaneous tempo curve (``source='synthesised'``).
    dynamics_t, dynamics : arrays, shape (n,)
        Loudness level in [0, 1] over time (s) that scaled the instruments (0 = -24 dB, 1 = 0 dB).
    """

    y: np.ndarray
    sr: int
    beats: Beats
    dynamics_t: np.ndarray
    dynamics: np.ndarray
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def duration(self) -> float:
        return self.y.size / self.sr


def _profile(points: Sequence[tuple[float, float]], name: str) -> tuple[np.ndarray, np.ndarray]:
    arr = np.asarray(points, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 1 or not np.isfinite(arr).all():
        raise ParameterError(f"{name} must be a list of (fraction, value) pairs, got {points!r}")
    if (np.diff(arr[:, 0]) < 0).any() or arr[0, 0] < 0 or arr[-1, 0] > 1:
        raise ParameterError(f"{name} fractions must increase within [0, 1], got {arr[:, 0].tolist()}")
    return arr[:, 0], arr[:, 1]


def beat_times_from_tempo(t: np.ndarray, bpm: np.ndarray, *, first_beat: float, end: float) -> np.ndarray:
    """Beat instants of a tempo curve: times where the beat phase ``∫ bpm/60 dt`` (from ``first_beat``) is whole.

    Parameters
    ----------
    t : array, shape (n,)
        Fine time grid in seconds (increasing, covering ``[first_beat, end]``).
    bpm : array, shape (n,)
        Instantaneous tempo in beats per minute on that grid.
    first_beat, end : float
        Time of beat 0 and the last time a beat may fall (s).

    Returns
    -------
    array, shape (n_beats,)
        Beat times in seconds.
    """
    phase = np.concatenate([[0.0], np.cumsum(0.5 * (bpm[1:] + bpm[:-1]) / 60.0 * np.diff(t))])
    phase = phase - np.interp(first_beat, t, phase)
    n = int(np.floor(np.interp(end, t, phase))) + 1
    return np.interp(np.arange(n, dtype=float), phase, t)


def _env(n: int, sr: int, attack_s: float, decay_s: float) -> np.ndarray:
    k = np.arange(n) / sr
    a = np.minimum(1.0, k / max(attack_s, 1e-4))
    return a * np.exp(-k / decay_s)


def _midi_hz(note: float) -> float:
    return 440.0 * 2.0 ** ((note - 69.0) / 12.0)


def _add(out: np.ndarray, start: int, sound: np.ndarray) -> None:
    if start >= out.size:
        return
    end = min(out.size, start + sound.size)
    out[start:end] += sound[: end - start]


def _kick(sr: int) -> np.ndarray:
    n = int(0.35 * sr)
    k = np.arange(n) / sr
    freq = 45.0 + 85.0 * np.exp(-k / 0.04)
    phase = 2 * np.pi * np.cumsum(freq) / sr
    return np.sin(phase) * _env(n, sr, 0.001, 0.12)


def _snare(sr: int, rng: np.random.Generator) -> np.ndarray:
    n = int(0.2 * sr)
    k = np.arange(n) / sr
    noise = rng.standard_normal(n)
    noise = np.diff(noise, prepend=0.0)  # tilt towards highs
    tone = np.sin(2 * np.pi * 190.0 * k)
    return (0.35 * noise * _env(n, sr, 0.0005, 0.06) + 0.5 * tone * _env(n, sr, 0.0005, 0.05)) * 0.8


def _hihat(sr: int, rng: np.random.Generator) -> np.ndarray:
    n = int(0.06 * sr)
    noise = np.diff(np.diff(rng.standard_normal(n + 2)))
    return 0.12 * noise * _env(n, sr, 0.0003, 0.015)


def _pluck(sr: int, note: float, dur_s: float, bright: float = 3) -> np.ndarray:
    n = int(dur_s * sr)
    k = np.arange(n) / sr
    f = _midi_hz(note)
    wave = sum(np.sin(2 * np.pi * f * h * k) / h for h in range(1, int(bright) + 1))
    return wave * _env(n, sr, 0.003, dur_s / 3)


def _pad(sr: int, notes: Sequence[int], dur_s: float) -> np.ndarray:
    n = int(dur_s * sr)
    k = np.arange(n) / sr
    wave = np.zeros(n)
    for note in notes:
        f = _midi_hz(note)
        for detune in (0.997, 1.003):
            wave += np.sin(2 * np.pi * f * detune * k) + 0.3 * np.sin(4 * np.pi * f * detune * k)
    env = np.minimum(1.0, k / 0.08) * np.minimum(1.0, (dur_s - k) / 0.15).clip(0, 1)
    return wave * env / (2 * len(notes))


def synthesise_demo(
    *,
    duration: float = 30.0,
    sr: int = 22050,
    meter: int = 4,
    tempo: Sequence[tuple[float, float]] = DEFAULT_TEMPO,
    dynamics: Sequence[tuple[float, float]] = DEFAULT_DYNAMICS,
    first_beat: float = 0.5,
    tempo_span: float | None = None,
    random_state: Any = 0,
) -> DemoMusic:
    """Synthesise a short piece with drums, bass, chord pad and melody, and return it with its exact beats.

    The tempo follows ``tempo`` (accelerando and ritardando by default) and all instruments follow the
    ``dynamics`` level (crescendo and diminuendo by default). Kick on beat 1 (and 3 in 4/4), snare on the
    other beats' backbeat (2 and 4 in 4/4, 2 and 3 in 3/4, 2 in 2/4), hi-hat on every eighth, a bass note on
    every beat (the bar's root, accented on beat 1), a sustained chord per bar (I–vi–IV–V) and a pentatonic
    melody drawn from ``random_state``. Every event starts on its exact (sample-rounded) time.

    Parameters
    ----------
    duration : float
        Length in seconds.
    sr : int
        Sampling rate in Hz.
    meter : int
        Beats per bar (2, 3 or 4 are typical).
    tempo : sequence of (fraction, bpm)
        Tempo profile: BPM at fractions of ``tempo_span``, linear in between, held outside.
    dynamics : sequence of (fraction, level)
        Loudness level in [0, 1] at fractions of ``duration`` (0 = −24 dB, 1 = 0 dB).
    first_beat : float
        Time of the first beat (a downbeat) in seconds.
    tempo_span : float, optional
        Seconds that the fractions of ``tempo`` refer to. Default ``max(duration, 30)``
        (:data:`MIN_TEMPO_SPAN_S`): tempo changes never come faster than in a 30-s piece (the default
        accelerando 96→124 BPM takes 6 s, about 3 bars), and a shorter piece plays the profile's beginning.
        ``tempo_span=duration`` squeezes the whole profile into the piece.
    random_state : int, Generator or None
        Seed for the melody and the drum noise.

    Returns
    -------
    DemoMusic

    Raises
    ------
    ParameterError
        For non-positive duration/sr/meter, tempos outside (0, 400] BPM, levels outside [0, 1], or a
        profile that is not (fraction, value) pairs.

    Examples
    --------
    >>> demo = synthesise_demo(duration=10.0, sr=8000)
    >>> demo.beats.times[:2].round(3).tolist(), demo.beats.beat_in_bar[:5].tolist()
    ([0.5, 1.125], [1, 2, 3, 4, 1])
    """
    duration = positive_float(duration, "duration")
    sr = positive_int(sr, "sr", minimum=4000)
    meter = positive_int(meter, "meter")
    if not 0 <= first_beat < duration:
        raise ParameterError(f"first_beat must lie in [0, duration={duration:g}) s, got {first_beat!r}")
    tf, tv = _profile(tempo, "tempo")
    if (tv <= 0).any() or (tv > 400).any():
        raise ParameterError(f"tempo BPM values must lie in (0, 400], got {tv.tolist()}")
    df, dv = _profile(dynamics, "dynamics")
    if (dv < 0).any() or (dv > 1).any():
        raise ParameterError(f"dynamics levels must lie in [0, 1], got {dv.tolist()}")
    span = max(duration, MIN_TEMPO_SPAN_S) if tempo_span is None else positive_float(tempo_span, "tempo_span")
    rng = check_random_state(random_state)

    grid = np.arange(0.0, duration + 0.001, 0.001)
    bpm = np.interp(grid, tf * span, tv)
    times = beat_times_from_tempo(grid, bpm, first_beat=first_beat, end=duration - 0.05)
    n_beats = times.size
    bib = np.arange(n_beats) % meter + 1
    ibi = np.diff(np.append(times, times[-1] + 60.0 / np.interp(times[-1], grid, bpm)))

    n = round(duration * sr)
    out = np.zeros(n)
    kick, snare, hat = _kick(sr), _snare(sr, rng), _hihat(sr, rng)
    backbeats = {4: (2, 4), 3: (2, 3), 2: (2,)}.get(meter, tuple(range(2, meter + 1, 2)))
    kick_beats = (1, 3) if meter == 4 else (1,)
    bar = -1
    melody_note = 2
    for i, (bt, b) in enumerate(zip(times, bib, strict=True)):
        start = round(bt * sr)
        if b == 1:
            bar += 1
            root, triad = _CHORDS[bar % len(_CHORDS)]
            bar_len = float(ibi[i : i + meter].sum())
            _add(out, start, 0.22 * _pad(sr, triad, bar_len))
        if b in kick_beats:
            _add(out, start, (1.0 if b == 1 else 0.8) * kick)
        if b in backbeats:
            _add(out, start, snare)
        _add(out, start, (1.2 if b == 1 else 0.8) * hat)
        _add(out, start + round(0.5 * ibi[i] * sr), 0.5 * hat)
        _add(out, start, (0.45 if b == 1 else 0.3) * _pluck(sr, root, min(0.9 * ibi[i], 0.6)))
        # melody: a note on most beats, stepping through the pentatonic scale, sometimes an off-beat eighth
        if rng.random() < 0.8:
            melody_note = int(np.clip(melody_note + rng.integers(-2, 3), 0, len(_PENTATONIC) - 1))
            _add(out, start, 0.12 * _pluck(sr, _PENTATONIC[melody_note], min(0.8 * ibi[i], 0.5), bright=2))
        if rng.random() < 0.25:
            note = _PENTATONIC[int(np.clip(melody_note + rng.integers(-1, 2), 0, len(_PENTATONIC) - 1))]
            _add(out, start + round(0.5 * ibi[i] * sr), 0.08 * _pluck(sr, note, 0.4 * ibi[i], bright=2))

    t_samples = np.arange(n) / sr
    level = np.interp(t_samples, df * duration, dv)
    out *= 10.0 ** (DYNAMIC_RANGE_DB * (level - 1.0) / 20.0)
    out *= 0.9 / max(np.max(np.abs(out)), 1e-9)
    dyn_t = np.arange(0.0, duration, 0.01)
    beats = _exact_beats(times, bib, meter, grid, bpm, "synthesise_demo")
    return DemoMusic(
        y=out.astype(np.float32),
        sr=sr,
        beats=beats,
        dynamics_t=dyn_t,
        dynamics=np.interp(dyn_t, df * duration, dv),
        metadata={"tempo": [tuple(p) for p in np.column_stack([tf, tv]).tolist()], "tempo_span": span},
    )


def _exact_beats(
    times: np.ndarray, bib: np.ndarray, meter: int, grid: np.ndarray, bpm: np.ndarray, generator: str
) -> Beats:
    """The synthesised beats, known exactly, with the tempo curve every 10 ms of its 1 ms ``grid``."""
    return Beats(
        times=times,
        beat_in_bar=bib.astype(np.int64),
        meter=meter,
        tempo_times=grid[::10],
        tempo_bpm=bpm[::10],
        confidence=1.0,
        source="synthesised",
        metadata={"generator": generator},
    )


def synthesise_glide(
    *,
    duration: float = 60.0,
    sr: int = 22050,
    bpm_low: float = 90.0,
    bpm_high: float = 140.0,
    meter: int = 4,
    first_beat: float = 0.5,
    random_state: Any = 0,
) -> DemoMusic:
    """Clicks and tones whose tempo glides from ``bpm_low`` up to ``bpm_high`` and back (a cosine sweep).

    Each beat is a short click plus a 60 ms sine tone (1320 Hz plus a 110 Hz thump on downbeats, 880 Hz otherwise); the tempo is
    ``bpm_low`` at the start and end and ``bpm_high`` in the middle. A tracker that assumes one fixed tempo
    cannot follow it.

    Parameters
    ----------
    duration : float
        Length in seconds (default 60 s).
    sr : int
        Sampling rate in Hz.
    bpm_low, bpm_high : float
        Tempo range in BPM.
    meter : int
        Beats per bar (the accented tone marks beat 1).
    first_beat : float
        Time of the first beat in seconds.
    random_state : int, Generator or None
        Seed of the click noise.

    Returns
    -------
    DemoMusic
        With constant dynamics (level 1).
    """
    duration = positive_float(duration, "duration")
    sr = positive_int(sr, "sr", minimum=4000)
    meter = positive_int(meter, "meter")
    lo, hi = positive_float(bpm_low, "bpm_low"), positive_float(bpm_high, "bpm_high")
    rng = check_random_state(random_state)
    grid = np.arange(0.0, duration + 0.001, 0.001)
    bpm = lo + (hi - lo) * 0.5 * (1.0 - np.cos(2 * np.pi * grid / duration))
    times = beat_times_from_tempo(grid, bpm, first_beat=first_beat, end=duration - 0.1)
    bib = np.arange(times.size) % meter + 1
    n = round(duration * sr)
    out = np.zeros(n)
    n_click = int(0.004 * sr)
    click = rng.standard_normal(n_click) * np.exp(-np.arange(n_click) / (0.001 * sr))
    n_tone = int(0.06 * sr)
    k = np.arange(n_tone) / sr
    tone_env = np.minimum(1.0, k / 0.002) * np.exp(-k / 0.02)
    tones = {f: np.sin(2 * np.pi * f * k) * tone_env for f in (880.0, 1320.0)}
    # the downbeat also gets a low 110 Hz "woodblock" so that bars are audible
    boom = np.sin(2 * np.pi * 110.0 * k) * np.minimum(1.0, k / 0.002) * np.exp(-k / 0.04)
    for bt, b in zip(times, bib, strict=True):
        start = round(bt * sr)
        _add(out, start, 0.5 * click)
        _add(out, start, (0.6 if b == 1 else 0.4) * tones[1320.0 if b == 1 else 880.0])
        if b == 1:
            _add(out, start, 0.5 * boom)
    out *= 0.9 / max(np.max(np.abs(out)), 1e-9)
    beats = _exact_beats(times, bib, meter, grid, bpm, "synthesise_glide")
    dyn_t = np.arange(0.0, duration, 0.01)
    return DemoMusic(
        y=out.astype(np.float32), sr=sr, beats=beats, dynamics_t=dyn_t, dynamics=np.ones_like(dyn_t)
    )
