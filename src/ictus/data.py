"""The data objects that flow through ictus: a motion-capture :class:`Recording` and preprocessed :class:`Gestures`.

Both are frozen dataclasses validated on construction; their file formats are in ``docs/formats.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ictus._validate import MAX_METER, as_float_array, positive_float, positive_int, strictly_increasing
from ictus.errors import DataError, ParameterError

POSITION_2D = ("pos_x", "pos_y")
VELOCITY_2D = ("vel_x", "vel_y")
CHANNELS_2D = (*POSITION_2D, *VELOCITY_2D)
CHANNELS_3D = ("pos_x", "pos_y", "pos_z", "vel_x", "vel_y", "vel_z")


#: Largest marker coordinate accepted (m): a lab is metres wide; beyond this the unit (or the file) is wrong.
MAX_POSITION_M = 1e4


def _plausible_positions(arr: np.ndarray, name: str) -> None:
    peak = float(np.nanmax(np.abs(arr))) if np.isfinite(arr).any() else 0.0
    if peak > MAX_POSITION_M:
        raise DataError(
            f"{name} reach {peak:.3g} m from the origin, more than {MAX_POSITION_M:g} m; is the length unit "
            "wrong (--unit mm|cm|m)?"
        )


def _readonly(arr: np.ndarray) -> np.ndarray:
    arr = np.array(arr, dtype=np.float64, copy=True)
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class Recording:
    """A motion-capture take of a hand conducting to a metronome (paper §2).

    Parameters
    ----------
    hand : array, shape (n_frames, n_hand_markers, 3)
        Markers of the hand rigid body, lab frame, metres. NaN marks a drop-out.
    chest : array, shape (n_frames, n_chest_markers, 3)
        Markers of the chest rigid body (at least 3, not collinear), metres. NaN marks a drop-out.
    sample_rate : float
        Frame rate in Hz; frame ``i`` is at time ``i / sample_rate`` seconds.
    beat_times : array, shape (n_beats,)
        Metronome beat times in seconds on the same clock, strictly increasing; the first is a downbeat.
    meter : int
        Beats per bar (4 for 4/4).
    metadata : dict
        Free JSON-serialisable information (subject, model, simulator parameters …).

    Raises
    ------
    DataError
        Wrong shapes, infinite values, non-increasing beats, fewer than 3 whole bars of beats.
    ParameterError
        Non-positive sample rate or meter.
    """

    hand: np.ndarray
    chest: np.ndarray
    sample_rate: float
    beat_times: np.ndarray
    meter: int = 4
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        rate = positive_float(self.sample_rate, "sample_rate")
        meter = positive_int(self.meter, "meter", maximum=MAX_METER)
        hand = as_float_array(self.hand, "hand markers", shape=(None, None, 3), allow_nan=True)
        chest = as_float_array(self.chest, "chest markers", shape=(None, None, 3), allow_nan=True)
        if hand.shape[0] != chest.shape[0]:
            raise DataError(
                f"hand and chest must have the same number of frames, got {hand.shape[0]} and {chest.shape[0]}"
            )
        if chest.shape[1] < 3:
            raise DataError(
                f"the chest rigid body needs at least 3 markers to define a plane, got {chest.shape[1]}"
            )
        if hand.shape[0] < 2:
            raise DataError(f"a recording needs at least 2 frames, got {hand.shape[0]}")
        for name, arr in (("hand", hand), ("chest", chest)):
            _plausible_positions(arr, f"{name} markers")
        beats = as_float_array(self.beat_times, "beat_times", ndim=1)
        strictly_increasing(beats, "beat_times")
        n_bars = (beats.size - 1) // meter
        if n_bars < 3:
            raise DataError(
                f"a recording needs at least 3 whole bars ({3 * meter + 1} beats in {meter}/4), "
                f"got {beats.size} beats"
            )
        if not isinstance(self.metadata, dict):
            raise ParameterError(f"metadata must be a dict, got {type(self.metadata).__name__}")
        object.__setattr__(self, "sample_rate", rate)
        object.__setattr__(self, "meter", meter)
        object.__setattr__(self, "hand", _readonly(hand))
        object.__setattr__(self, "chest", _readonly(chest))
        object.__setattr__(self, "beat_times", _readonly(beats))
        object.__setattr__(self, "metadata", dict(self.metadata))

    def __repr__(self) -> str:
        return (
            f"Recording({self.n_frames} frames at {self.sample_rate:g} Hz ({self.duration:.1f} s), "
            f"hand {self.hand.shape[1]} + chest {self.chest.shape[1]} markers, {self.n_bars} bars of {self.meter})"
        )

    @property
    def n_frames(self) -> int:
        """Number of frames."""
        return int(self.hand.shape[0])

    @property
    def duration(self) -> float:
        """Duration in seconds (frames / rate)."""
        return self.n_frames / self.sample_rate

    @property
    def times(self) -> np.ndarray:
        """Frame times in seconds, shape (n_frames,)."""
        return np.arange(self.n_frames) / self.sample_rate

    @property
    def n_bars(self) -> int:
        """Number of whole bars covered by the beat times."""
        return (self.beat_times.size - 1) // self.meter

    @property
    def bar_lines(self) -> np.ndarray:
        """Times of the bar lines (downbeats) that start or end a whole bar, shape (n_bars + 1,)."""
        return self.beat_times[: self.n_bars * self.meter + 1 : self.meter]


@dataclass(frozen=True, eq=False)
class Gestures:
    """Preprocessed basic gestures: one row per bar (paper §3.2, the data vector X[m, n]).

    Parameters
    ----------
    data : array, shape (n_cycles, n_samples, n_dims)
        Normalised positions (metres) then velocities (m/s) of every kept bar.
    t : array, shape (n_samples,)
        Bar time axis in seconds from the bar line: ``t[n] = n * bar_duration / n_samples``.
    channels : tuple of str
        Names of the last axis: ``pos_x, pos_y, vel_x, vel_y`` (2-D) or with ``pos_z, vel_z`` (3-D).
    bars : array of int, shape (n_cycles,)
        Index of each kept bar in the source recording (provenance).
    bar_duration : float
        Nominal (mean) bar duration in seconds.
    meter : int
        Beats per bar.
    normalisation : str
        ``"cycle_mean"`` (method 2) or ``"detrend_scale"`` (method 1) or ``"none"``.
    metadata : dict
        Free JSON-serialisable information, including the source recording's metadata.
    """

    data: np.ndarray
    t: np.ndarray
    channels: tuple[str, ...]
    bars: np.ndarray
    bar_duration: float
    meter: int = 4
    normalisation: str = "cycle_mean"
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        data = as_float_array(self.data, "gestures", ndim=3)
        if data.size and float(np.abs(data).max()) > 1e6:
            raise DataError(
                f"gestures reach {float(np.abs(data).max()):.3g} (m or m/s); more than 1e6 is no conducting "
                "gesture (wrong unit?)"
            )
        n_cycles, n_samples, n_dims = data.shape
        channels = tuple(str(c) for c in self.channels)
        if channels not in (CHANNELS_2D, CHANNELS_3D):
            raise DataError(f"channels must be {CHANNELS_2D} or {CHANNELS_3D}, got {channels}")
        if len(channels) != n_dims:
            raise DataError(f"gestures have {n_dims} channels but {len(channels)} channel names were given")
        if n_cycles < 3:
            raise DataError(f"need at least 3 cycles to learn from, got {n_cycles}")
        if n_samples < 8:
            raise DataError(f"need at least 8 samples per cycle, got {n_samples}")
        t = as_float_array(self.t, "t", shape=(n_samples,))
        strictly_increasing(t, "t")
        bars = np.asarray(self.bars)
        if bars.shape != (n_cycles,) or not np.issubdtype(bars.dtype, np.integer):
            raise DataError(f"bars must be {n_cycles} integers, got shape {bars.shape} dtype {bars.dtype}")
        duration = positive_float(self.bar_duration, "bar_duration")
        if t[0] < 0 or t[-1] >= duration + 1e-9:
            raise DataError(f"t must lie in [0, bar_duration={duration:g}), got [{t[0]:g}, {t[-1]:g}]")
        if not isinstance(self.normalisation, str) or self.normalisation not in (
            "cycle_mean",
            "detrend_scale",
            "none",
        ):
            raise ParameterError(
                f"normalisation must be 'cycle_mean', 'detrend_scale' or 'none', got {self.normalisation!r}"
            )
        object.__setattr__(self, "data", _readonly(data))
        object.__setattr__(self, "t", _readonly(t))
        object.__setattr__(self, "channels", channels)
        bars = np.array(bars, dtype=np.int64)
        bars.flags.writeable = False
        object.__setattr__(self, "bars", bars)
        object.__setattr__(self, "bar_duration", duration)
        object.__setattr__(self, "meter", positive_int(self.meter, "meter", maximum=MAX_METER))
        object.__setattr__(self, "metadata", dict(self.metadata))

    def __repr__(self) -> str:
        return (
            f"Gestures({self.n_cycles} cycles x {self.n_samples} samples x {self.n_dims} channels, "
            f"bar {self.bar_duration:.3f} s in {self.meter}, {self.normalisation})"
        )

    @property
    def n_cycles(self) -> int:
        return int(self.data.shape[0])

    @property
    def n_samples(self) -> int:
        return int(self.data.shape[1])

    @property
    def n_dims(self) -> int:
        return int(self.data.shape[2])

    @property
    def shape(self) -> tuple[int, int, int]:
        return self.data.shape  # type: ignore[return-value]

    @property
    def n_spatial(self) -> int:
        """Number of position channels (2 or 3)."""
        return self.n_dims // 2

    @property
    def positions(self) -> np.ndarray:
        """Position channels, shape (n_cycles, n_samples, n_spatial), metres."""
        return self.data[..., : self.n_spatial]

    @property
    def velocities(self) -> np.ndarray:
        """Velocity channels, shape (n_cycles, n_samples, n_spatial), m/s."""
        return self.data[..., self.n_spatial :]

    @property
    def sample_rate(self) -> float:
        """Samples per second of the bar time axis."""
        return self.n_samples / self.bar_duration

    @property
    def goal_times(self) -> np.ndarray:
        """Beat instants inside one bar in seconds (paper §4 goal points), shape (meter,)."""
        return np.arange(self.meter) * self.bar_duration / self.meter

    def __len__(self) -> int:
        """Number of cycles (so scikit-learn's cross-validation can split Gestures over cycles)."""
        return self.n_cycles

    def __getitem__(self, index: Any) -> Gestures:
        """The cycles ``index`` (an int array, a slice or a boolean mask over cycles) as Gestures.

        This is what scikit-learn's splitters call (``_safe_indexing``): ``GridSearchCV`` over Gestures
        trains on some cycles and scores on the others. An int gives a :class:`DataError`: a single cycle is
        not a set to learn from.
        """
        if isinstance(index, int | np.integer):
            raise DataError("index Gestures with an array or slice of cycles; one cycle is not Gestures")
        sel = np.arange(self.n_cycles)[index]
        return self.replace(data=self.data[sel], bars=self.bars[sel])

    def replace(self, **changes: Any) -> Gestures:
        """Return a copy with some fields changed (validated again)."""
        fields = {
            "data": self.data,
            "t": self.t,
            "channels": self.channels,
            "bars": self.bars,
            "bar_duration": self.bar_duration,
            "meter": self.meter,
            "normalisation": self.normalisation,
            "metadata": self.metadata,
        }
        fields.update(changes)
        return Gestures(**fields)
