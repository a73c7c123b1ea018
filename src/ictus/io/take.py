"""A neutral motion-capture take: named 3-D marker trajectories in metres, whatever file they came from.

Every reader (Motive CSV, Qualisys TSV, C3D, plain CSV, ictus NPZ) returns a :class:`Take`; every writer takes one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ictus._validate import as_float_array, positive_float
from ictus.errors import DataError, FormatError, ParameterError

# metres per unit, keyed by the spellings the supported formats use
LENGTH_UNITS: dict[str, float] = {
    "m": 1.0,
    "meter": 1.0,
    "meters": 1.0,
    "metre": 1.0,
    "metres": 1.0,
    "cm": 0.01,
    "centimeter": 0.01,
    "centimeters": 0.01,
    "centimetre": 0.01,
    "centimetres": 0.01,
    "mm": 0.001,
    "millimeter": 0.001,
    "millimeters": 0.001,
    "millimetre": 0.001,
    "millimetres": 0.001,
    "in": 0.0254,
    "inch": 0.0254,
    "inches": 0.0254,
}

#: a position farther than this from the lab origin (after unit conversion) is not a real marker
MAX_ABS_POSITION_M = 1000.0


def unit_override(unit: Any, default: str) -> str:
    """The length unit a reader uses: ``unit`` (a caller's override) if given, else ``default`` (the file's).

    Raises
    ------
    ParameterError
        If the override is not a unit name (a number, an array …); an unknown name is refused by
        :func:`unit_scale`.
    """
    if unit is None:
        return default
    if not isinstance(unit, str):
        raise ParameterError(
            f"unit must be a length unit name (mm, cm, m, inch), not {type(unit).__name__} {unit!r:.40}"
        )
    return unit or default


def unit_scale(unit: str, *, source: str = "file") -> float:
    """Metres per ``unit`` (``"mm"``, ``"Millimeters"``, ``"cm"``, ``"m"`` …).

    Raises
    ------
    FormatError
        If the unit is not a length unit ictus knows.
    """
    key = str(unit).strip().lower()
    if key not in LENGTH_UNITS:
        raise FormatError(f"{source}: unknown length unit {unit!r}; expected one of mm, cm, m, inch")
    return LENGTH_UNITS[key]


def canonical_unit(unit: str, *, source: str = "file") -> str:
    """The short name (``mm``, ``cm``, ``m`` or ``inch``) of a length unit."""
    return {1.0: "m", 0.01: "cm", 0.001: "mm", 0.0254: "inch"}[unit_scale(unit, source=source)]


_UP_AXES = ("x", "y", "z")


def parse_up(value: object, *, source: str = "file") -> str:
    """A lab-vertical axis as ictus writes it: ``"+Z"``, ``"Z"``, ``" z"`` → ``"z"``; ``"-Y"`` → ``"-y"``.

    Raises
    ------
    FormatError
        If ``value`` is not one of x, y, z with an optional sign.
    """
    text = str(value).strip().lower().replace(" ", "")
    sign = "-" if text.startswith("-") else ""
    axis = text.lstrip("+-")
    if axis not in _UP_AXES or text.count("-") + text.count("+") > 1:
        raise FormatError(f"{source}: the lab's up axis {value!r} is not one of +X, +Y, +Z, -X, -Y, -Z")
    return sign + axis


def up_metadata(up: str, how: str) -> dict[str, str]:
    """``{"lab_up": up, "lab_up_source": how}``: what a reader records about the lab's vertical."""
    return {"lab_up": up, "lab_up_source": how}


@dataclass(frozen=True)
class Gap:
    """A run of missing frames of one marker: ``n_frames`` frames from frame index ``start`` (0-based)."""

    start: int
    n_frames: int


def find_gaps(missing: np.ndarray) -> list[Gap]:
    """Runs of ``True`` in the 1-D boolean ``missing`` (n_frames,), as :class:`Gap` objects."""
    missing = np.asarray(missing, dtype=bool)
    if missing.size == 0:
        return []
    padded = np.concatenate([[False], missing, [False]]).astype(np.int8)
    edges = np.diff(padded)
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1)
    return [Gap(int(s), int(e - s)) for s, e in zip(starts, ends, strict=True)]


@dataclass(frozen=True, eq=False)
class Take:
    """Marker trajectories of one capture, in metres, with their names and rigid-body groups.

    Parameters
    ----------
    marker_names : tuple of str, length n_markers
        Unique point names in file order.
    positions : array, shape (n_frames, n_markers, 3)
        Lab-frame positions in metres; NaN marks a gap (a marker not seen in that frame). A frame with any
        NaN coordinate becomes NaN in all three.
    sample_rate : float
        Frame rate in Hz; frame ``i`` is at ``i / sample_rate`` seconds from the first frame.
    rigid_bodies : dict of str to tuple of str
        Rigid-body name → names of its markers (each in ``marker_names``). Empty if the file has none.
    unit : str
        The length unit of the file (``mm``, ``cm`` or ``m``); ``positions`` are always converted to metres.
    first_frame : int
        Number of the first frame as the file states it (Motive counts from 0, Qualisys and C3D from 1).
    format : str
        ``motive``, ``qualisys``, ``c3d``, ``plain_csv`` or ``npz``.
    source : str
        Where it was read from (file path), for messages.
    metadata : dict
        What else the file says (take name, time stamp, format version …), JSON-serialisable.

    Raises
    ------
    DataError
        Wrong shapes, duplicate names, infinities, a rigid body naming an unknown marker.
    """

    marker_names: tuple[str, ...]
    positions: np.ndarray
    sample_rate: float
    rigid_bodies: dict[str, tuple[str, ...]] = field(default_factory=dict)
    unit: str = "m"
    first_frame: int = 0
    format: str = "unknown"
    source: str = "take"
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        src = self.source
        names = tuple(str(n) for n in self.marker_names)
        if len(set(names)) != len(names):
            dup = sorted({n for n in names if names.count(n) > 1})
            raise DataError(
                f"{src}: duplicate marker names {', '.join(dup)}; every marker needs its own name"
            )
        try:
            pos = as_float_array(self.positions, "marker positions", shape=(None, None, 3), allow_nan=True)
        except DataError as exc:
            raise DataError(f"{src}: {exc}") from None
        if pos.shape[1] != len(names):
            raise DataError(f"{src}: {pos.shape[1]} markers of data but {len(names)} marker names")
        if pos.shape[0] < 1:
            raise DataError(f"{src}: the take has no frames")
        big = np.abs(np.nan_to_num(pos)) > MAX_ABS_POSITION_M
        if big.any():
            frame, marker, _ = np.argwhere(big)[0]
            raise DataError(
                f"{src}: marker {names[marker]!r} is {np.abs(pos[frame, marker]).max():.3g} m from the origin "
                f"at frame {frame}; the values or the length unit ({self.unit}) are wrong"
            )
        try:
            rate = positive_float(self.sample_rate, "sample rate")
        except ParameterError as exc:
            raise DataError(f"{src}: {exc}; the file's frame rate is missing or wrong") from None
        known = set(names)
        bodies: dict[str, tuple[str, ...]] = {}
        for body, members in dict(self.rigid_bodies).items():
            members = tuple(str(m) for m in members)
            unknown = [m for m in members if m not in known]
            if unknown:
                raise DataError(f"{src}: rigid body {body!r} names unknown markers {', '.join(unknown)}")
            bodies[str(body)] = members
        pos = np.array(pos, dtype=np.float64, copy=True)
        pos[np.isnan(pos).any(axis=-1)] = np.nan  # a marker is seen in a frame or not: no partial triples
        pos.flags.writeable = False
        object.__setattr__(self, "marker_names", names)
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "sample_rate", rate)
        object.__setattr__(self, "rigid_bodies", bodies)
        object.__setattr__(self, "unit", canonical_unit(self.unit, source=src))
        object.__setattr__(self, "first_frame", int(self.first_frame))
        object.__setattr__(self, "metadata", dict(self.metadata))

    @property
    def n_frames(self) -> int:
        """Number of frames."""
        return int(self.positions.shape[0])

    @property
    def n_markers(self) -> int:
        """Number of markers."""
        return int(self.positions.shape[1])

    @property
    def duration(self) -> float:
        """Duration in seconds (frames / rate)."""
        return self.n_frames / self.sample_rate

    @property
    def times(self) -> np.ndarray:
        """Frame times in seconds from the first frame, shape (n_frames,)."""
        return np.arange(self.n_frames) / self.sample_rate

    def missing(self) -> np.ndarray:
        """Boolean mask of gaps, shape (n_frames, n_markers): a frame where any coordinate is NaN."""
        return np.isnan(self.positions).any(axis=-1)

    def gaps(self) -> dict[str, list[Gap]]:
        """Every marker's gaps (runs of missing frames), in marker order."""
        missing = self.missing()
        return {name: find_gaps(missing[:, i]) for i, name in enumerate(self.marker_names)}

    def index(self, names: tuple[str, ...] | list[str]) -> np.ndarray:
        """Column indices of the markers ``names``, shape (len(names),)."""
        lookup = {n: i for i, n in enumerate(self.marker_names)}
        missing = [n for n in names if n not in lookup]
        if missing:
            raise DataError(f"{self.source}: no marker named {', '.join(map(repr, missing))}")
        return np.array([lookup[n] for n in names], dtype=np.int64)

    def markers(self, names: tuple[str, ...] | list[str]) -> np.ndarray:
        """Positions of the markers ``names`` (metres), shape (n_frames, len(names), 3)."""
        return self.positions[:, self.index(names)]
