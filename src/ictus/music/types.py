"""Data objects of the music side: the :class:`Beats` a gesture is mapped onto and the resulting :class:`Trajectory`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ictus._validate import as_float_array, positive_float, positive_int, strictly_increasing
from ictus.errors import DataError


def _frozen(arr: np.ndarray, dtype: Any = np.float64) -> np.ndarray:
    out = np.array(arr, dtype=dtype, copy=True)
    out.flags.writeable = False
    return out


@dataclass(frozen=True, eq=False)
class Beats:
    """Beat instants of a piece of music with their position in the bar.

    Parameters
    ----------
    times : array, shape (n_beats,)
        Beat times in seconds, strictly increasing.
    beat_in_bar : array of int, shape (n_beats,)
        1 for a downbeat, up to ``meter``.
    meter : int
        Beats per bar.
    tempo_times, tempo_bpm : arrays, shape (n_tempo,)
        Local tempo curve (s, BPM); by default from the inter-beat intervals.
    confidence : float
        Tracker confidence in [0, 1] (1 for beats given by the user or known exactly).
    source : str
        Where they come from: ``"tracked"``, ``"file"``, ``"clicks"``, ``"synthesised"`` …
    """

    times: np.ndarray
    beat_in_bar: np.ndarray
    meter: int = 4
    tempo_times: np.ndarray | None = None
    tempo_bpm: np.ndarray | None = None
    confidence: float = 1.0
    source: str = "tracked"
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        times = as_float_array(self.times, "beat times", ndim=1)
        strictly_increasing(times, "beat times")
        meter = positive_int(self.meter, "meter")
        bib = np.asarray(self.beat_in_bar)
        if bib.shape != times.shape or not np.issubdtype(bib.dtype, np.integer):
            raise DataError(
                f"beat_in_bar must be {times.size} integers, got shape {bib.shape} dtype {bib.dtype}"
            )
        if bib.size and (bib.min() < 1 or bib.max() > meter):
            raise DataError(f"beat_in_bar must lie in 1..{meter}, got {bib.min()}..{bib.max()}")
        if self.tempo_times is None or self.tempo_bpm is None:
            if times.size >= 2:
                ibi = np.diff(times)
                tempo_t, tempo_bpm = 0.5 * (times[1:] + times[:-1]), 60.0 / ibi
            else:
                tempo_t, tempo_bpm = np.zeros(0), np.zeros(0)
        else:
            tempo_t = as_float_array(self.tempo_times, "tempo_times", ndim=1, allow_empty=True)
            tempo_bpm = as_float_array(self.tempo_bpm, "tempo_bpm", shape=(tempo_t.size,), allow_empty=True)
        conf = float(self.confidence)
        if not 0.0 <= conf <= 1.0:
            raise DataError(f"confidence must lie in [0, 1], got {conf}")
        object.__setattr__(self, "times", _frozen(times))
        object.__setattr__(self, "beat_in_bar", _frozen(bib, np.int64))
        object.__setattr__(self, "meter", meter)
        object.__setattr__(self, "tempo_times", _frozen(tempo_t))
        object.__setattr__(self, "tempo_bpm", _frozen(tempo_bpm))
        object.__setattr__(self, "confidence", conf)
        object.__setattr__(self, "metadata", dict(self.metadata))

    def __repr__(self) -> str:
        span = f"{self.times[0]:.2f}–{self.times[-1]:.2f} s" if self.times.size else "none"
        return f"Beats({self.times.size} beats, {span}, meter {self.meter}, {self.source}, confidence {self.confidence:.2f})"

    @property
    def n_beats(self) -> int:
        return int(self.times.size)

    @property
    def downbeats(self) -> np.ndarray:
        """Times of the beats with ``beat_in_bar == 1``."""
        return self.times[self.beat_in_bar == 1]


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Targets for a robot or an avatar over a whole piece: position and velocity sampled at ``rate``.

    Parameters
    ----------
    t : array, shape (n,)
        Sample times in seconds from the start of the audio.
    position, velocity : arrays, shape (n, n_spatial)
        Targets in metres (scaled by loudness) and m/s.
    channels : tuple of str
        Names of ``position`` then ``velocity`` columns.
    beats : Beats
        The beats the gesture was mapped onto.
    rate : float
        Samples per second.
    gain : array, shape (n,)
        Amplitude factor applied at each sample (loudness), 1 when not used.
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    channels: tuple[str, ...]
    beats: Beats
    rate: float
    gain: np.ndarray | None = None
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        t = as_float_array(self.t, "t", ndim=1)
        pos = as_float_array(self.position, "position", ndim=2)
        vel = as_float_array(self.velocity, "velocity", shape=pos.shape)
        if pos.shape[0] != t.size:
            raise DataError(f"position has {pos.shape[0]} rows for {t.size} times")
        if len(self.channels) != 2 * pos.shape[1]:
            raise DataError(f"{len(self.channels)} channel names for {2 * pos.shape[1]} columns")
        gain = np.ones_like(t) if self.gain is None else as_float_array(self.gain, "gain", shape=t.shape)
        object.__setattr__(self, "t", _frozen(t))
        object.__setattr__(self, "position", _frozen(pos))
        object.__setattr__(self, "velocity", _frozen(vel))
        object.__setattr__(self, "gain", _frozen(gain))
        object.__setattr__(self, "channels", tuple(self.channels))
        object.__setattr__(self, "rate", positive_float(self.rate, "rate"))
        object.__setattr__(self, "metadata", dict(self.metadata))

    def __repr__(self) -> str:
        return (
            f"Trajectory({self.t.size} samples at {self.rate:g} Hz ({self.t[-1] - self.t[0]:.1f} s), "
            f"{', '.join(self.channels)}, {self.beats.times.size} beats)"
        )

    @property
    def values(self) -> np.ndarray:
        """Position then velocity columns, shape (n, 2 * n_spatial)."""
        return np.hstack([self.position, self.velocity])
