"""Synthesised music in several styles and meters with exactly known beats, for developing the beat tracker:
percussive (drum kit and bass), strings (legato, bowed attacks), piano (oom-pah accompaniment) and sparse.

Unlike :func:`ictus.music.synth.synthesise_demo` (one arrangement, for the demo), each style here puts the
meter into the sound the way that style does: the bass and a harmony change on beat 1, accompaniment on the
other beats, subdivisions in twos (2/4, 3/4, 4/4) or threes (6/8, beaten at the dotted quarter).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ictus._validate import check_random_state, positive_float, positive_int
from ictus.errors import ParameterError
from ictus.meter import TimeSignature, parse_meter
from ictus.music.synth import (
    _CHORDS,
    _PENTATONIC,
    DemoMusic,
    _add,
    _hihat,
    _kick,
    _midi_hz,
    _pluck,
    _snare,
    beat_times_from_tempo,
)
from ictus.music.types import Beats

STYLES = ("percussive", "strings", "piano", "sparse")


def _bowed(
    sr: int, note: float, dur_s: float, *, attack_s: float = 0.06, vibrato: float = 0.004
) -> np.ndarray:
    """A bowed-string-like note: band-limited sawtooth with vibrato, slow attack, held, released."""
    n = max(1, int(dur_s * sr))
    k = np.arange(n) / sr
    f = _midi_hz(note) * (1.0 + vibrato * np.sin(2 * np.pi * 5.5 * k))
    phase = 2 * np.pi * np.cumsum(f) / sr
    wave = sum(np.sin(h * phase) / h for h in range(1, 7))
    env = np.minimum(1.0, k / attack_s) * np.clip((dur_s - k) / 0.08, 0.0, 1.0)
    return wave * env * (1.0 + 0.3 * np.exp(-k / 0.15))  # a little bow accent at the start


def _piano(sr: int, note: float, dur_s: float) -> np.ndarray:
    """A piano-like note: sharp hammer attack, slightly inharmonic partials that decay faster when higher."""
    n = max(1, int(dur_s * sr))
    k = np.arange(n) / sr
    f = _midi_hz(note)
    wave = np.zeros(n)
    for h in range(1, 7):
        fh = f * h * np.sqrt(1 + 0.0004 * h * h)
        if fh > sr / 2.2:
            break
        wave += np.sin(2 * np.pi * fh * k) * np.exp(-k * (1.5 + 1.2 * h)) / h
    return wave * np.minimum(1.0, k / 0.002) * np.clip((dur_s - k) / 0.05, 0.0, 1.0)


def _tempo_curve(tempo: Sequence[tuple[float, float]] | float, grid: np.ndarray) -> np.ndarray:
    if np.isscalar(tempo):
        return np.full(grid.size, float(tempo))
    arr = np.asarray(tempo, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 2 or not np.isfinite(arr).all() or (np.diff(arr[:, 0]) < 0).any():
        raise ParameterError(
            f"tempo must be a BPM or a list of increasing (time_s, bpm) pairs, got {tempo!r}"
        )
    return np.interp(grid, arr[:, 0], arr[:, 1])


def _rubato(grid: np.ndarray, amount: float, rng: np.random.Generator) -> np.ndarray:
    """Smooth relative tempo modulation: a sum of slow sinusoids (2–8 s periods), RMS ``amount``."""
    if amount <= 0:
        return np.ones(grid.size)
    mod = np.zeros(grid.size)
    for _ in range(4):
        period = rng.uniform(2.0, 8.0)
        mod += np.sin(2 * np.pi * grid / period + rng.uniform(0, 2 * np.pi))
    mod *= amount / max(float(np.std(mod)), 1e-9)
    return np.exp(mod)


def synthesise_style(
    *,
    style: str = "percussive",
    meter: str | int | TimeSignature = "4/4",
    tempo: Sequence[tuple[float, float]] | float = 100.0,
    duration: float = 24.0,
    sr: int = 22050,
    rubato: float = 0.0,
    first_beat: float = 0.5,
    random_state: Any = 0,
) -> DemoMusic:
    """Synthesise a piece in one of :data:`STYLES` with its exact beats and bar lines.

    Parameters
    ----------
    style : {"percussive", "strings", "piano", "sparse"}
        Percussive: kick on 1 (and 3 in 4/4), snare on the backbeats, hi-hat on every subdivision, plucked
        bass on every beat. Strings: legato bowed chords (one per bar), a bass note per bar and a melody that
        changes note on the beats or moves in their subdivisions (attacks of 40–60 ms: no sharp onset anywhere). Piano: bass note on beat 1,
        chords on the other beats (oom-pah-pah), melody in subdivisions. Sparse: piano notes on beat 1 and on
        about 60 % of the other beats (rests on the others), now and then a note inside a beat.
    meter : str, int or TimeSignature
        ``"2/4"``, ``"3/4"``, ``"4/4"`` or ``"6/8"`` (two dotted-quarter beats of three eighths).
    tempo : float or sequence of (time_s, bpm)
        Beat tempo in BPM (dotted quarters in 6/8), constant or piecewise linear in time (held outside).
    duration : float
        Length in seconds.
    sr : int
        Sampling rate in Hz.
    rubato : float
        RMS of a smooth random log-tempo modulation (0.05 = ±5 %), on top of ``tempo``.
    first_beat : float
        Time of the first beat (a downbeat), seconds.
    random_state : int, Generator or None
        Seed for the melody, rubato and noise.

    Returns
    -------
    DemoMusic
        ``beats.meter`` is the beats per bar (2 for 6/8) and ``beats.metadata["time_signature"]`` its label.

    Examples
    --------
    >>> music = synthesise_style(style="piano", meter="6/8", tempo=60.0, duration=6.0, sr=8000)
    >>> music.beats.meter, music.beats.metadata["time_signature"], music.beats.times[:3].tolist()
    (2, '6/8', [0.5, 1.5, 2.5])
    """
    if not isinstance(style, str) or style not in STYLES:
        raise ParameterError(f"style must be one of {', '.join(STYLES)}, got {style!r}")
    ts = parse_meter(meter)
    duration = positive_float(duration, "duration")
    sr = positive_int(sr, "sr", minimum=4000)
    rng = check_random_state(random_state)
    grid = np.arange(0.0, duration + 0.001, 0.001)
    bpm = _tempo_curve(tempo, grid) * _rubato(grid, float(rubato), rng)
    if (bpm <= 0).any() or (bpm > 400).any():
        raise ParameterError("tempo must stay within (0, 400] BPM")
    times = beat_times_from_tempo(grid, bpm, first_beat=first_beat, end=duration - 0.05)
    m, sub = ts.beats, ts.subdivision
    bib = np.arange(times.size) % m + 1
    ibi = np.diff(np.append(times, times[-1] + 60.0 / np.interp(times[-1], grid, bpm)))
    out = np.zeros(round(duration * sr))
    kick, snare, hat = _kick(sr), _snare(sr, rng), _hihat(sr, rng)
    backbeats = {4: (2, 4), 3: (2, 3), 2: (2,)}.get(m, tuple(range(2, m + 1, 2)))
    melody = 2
    bar = -1
    root, triad = _CHORDS[0]
    for i, (bt, b) in enumerate(zip(times, bib, strict=True)):
        start = round(bt * sr)
        step = ibi[i] / sub
        if b == 1:
            bar += 1
            root, triad = _CHORDS[bar % len(_CHORDS)]
        bar_len = float(ibi[i : i + m - b + 1].sum())
        if style == "percussive":
            if b == 1 or (m == 4 and b == 3):
                _add(out, start, (1.0 if b == 1 else 0.75) * kick)
            if b in backbeats:
                _add(out, start, 0.9 * snare)
            for s in range(sub):
                _add(out, start + round(s * step * sr), (1.0 if s == 0 else 0.55) * hat)
            _add(out, start, (0.5 if b == 1 else 0.3) * _pluck(sr, root, min(0.9 * ibi[i], 0.5)))
        elif style == "strings":
            if b == 1:
                for note in triad:
                    _add(out, start, 0.10 * _bowed(sr, note, bar_len, attack_s=0.09))
                _add(out, start, 0.22 * _bowed(sr, root + 12, bar_len, attack_s=0.05))
            # the melody holds the beat, or moves in its subdivisions (twos or threes) half of the time
            n_notes = sub if rng.random() < 0.5 else 1
            for s in range(n_notes):
                melody = int(np.clip(melody + rng.integers(-2, 3), 0, len(_PENTATONIC) - 1))
                gain = (0.16 if b == 1 else 0.12) if s == 0 else 0.09
                note = _bowed(sr, _PENTATONIC[melody], ibi[i] / n_notes, attack_s=0.04)
                _add(out, start + round(s * step * sr), gain * note)
        elif style == "piano":
            if b == 1:
                _add(out, start, 0.5 * _piano(sr, root + 12, bar_len))
            else:
                for note in triad:
                    _add(out, start, 0.13 * _piano(sr, note - 12, 0.9 * ibi[i]))
            for s in range(sub):
                if s == 0 or rng.random() < 0.4:
                    melody = int(np.clip(melody + rng.integers(-2, 3), 0, len(_PENTATONIC) - 1))
                    _add(
                        out,
                        start + round(s * step * sr),
                        (0.2 if s == 0 else 0.12) * _piano(sr, _PENTATONIC[melody], 2 * step),
                    )
        else:  # sparse
            if b == 1:
                _add(out, start, 0.5 * _piano(sr, root + 12, bar_len))
                _add(out, start, 0.2 * _piano(sr, triad[2], bar_len))
            elif rng.random() < 0.6:
                melody = int(np.clip(melody + rng.integers(-2, 3), 0, len(_PENTATONIC) - 1))
                _add(out, start, 0.2 * _piano(sr, _PENTATONIC[melody], ibi[i]))
            if rng.random() < 0.3:  # now and then a note inside the beat (in twos or threes)
                s = int(rng.integers(1, sub))
                _add(out, start + round(s * step * sr), 0.1 * _piano(sr, _PENTATONIC[melody], step))
    out += 1e-4 * rng.standard_normal(out.size)  # a noise floor, as any recording has
    out *= 0.9 / max(float(np.max(np.abs(out))), 1e-9)
    beats = Beats(
        times=times,
        beat_in_bar=bib.astype(np.int64),
        meter=m,
        tempo_times=grid[::10],
        tempo_bpm=bpm[::10],
        confidence=1.0,
        source="synthesised",
        metadata={"generator": "synthesise_style", "style": style, "time_signature": ts.label},
    )
    dyn_t = np.arange(0.0, duration, 0.01)
    return DemoMusic(
        y=out.astype(np.float32), sr=sr, beats=beats, dynamics_t=dyn_t, dynamics=np.ones_like(dyn_t),
        metadata={"style": style, "time_signature": ts.label, "rubato": float(rubato)},
    )  # fmt: skip
