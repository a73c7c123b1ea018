"""Where the gesture goes in the robot's workspace: a plane, a centre and an amplitude scale.

The gesture's axes are (lateral, vertical[, depth]) as the conductor sees them (x to the right, y up, z towards
the orchestra). The robot stands in the conductor's place and faces +x of its base frame (x forward, y left,
z up); a plane names where the gesture's two axes go.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ictus.errors import DataError, ParameterError
from ictus.music.types import Trajectory

#: gesture axis (lateral, vertical, depth) → unit vector in the base frame, per plane
PLANES: dict[str, np.ndarray] = {
    # upright plane in front of the robot, as a conductor beats: right → −y, up → +z, depth → +x
    "frontal": np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]),
    # table-top plane: right → −y, up → forward (+x), depth → down
    "horizontal": np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]),
    # side plane, seen from the robot's left: right → forward (+x), up → +z, depth → +y
    "sagittal": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]),
}


def parse_centre(text: str) -> tuple[float, float, float]:
    """``"0.5,0,0.45"`` → (0.5, 0.0, 0.45) metres; raises :class:`ParameterError` otherwise."""
    parts = [p.strip() for p in str(text).split(",")]
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or not all(np.isfinite(values)):
        raise ParameterError(f"--centre must be three numbers x,y,z in metres, e.g. 0.5,0,0.45; got {text!r}")
    return values  # type: ignore[return-value]


@dataclass(frozen=True)
class Placement:
    """The gesture plane in the base frame: ``x = centre + scale · R · (g − g₀)``.

    Parameters
    ----------
    centre : (3,) floats
        Where the gesture's centre goes (m, base frame).
    scale : float
        Amplitude factor (1 = the targets' own size).
    plane : {"frontal", "horizontal", "sagittal"}
    """

    centre: tuple[float, float, float]
    scale: float = 1.0
    plane: str = "frontal"

    def __post_init__(self) -> None:
        if not isinstance(self.plane, str) or self.plane not in PLANES:
            raise ParameterError(f"--plane must be one of {', '.join(PLANES)}; got {self.plane!r}")
        if not (np.isfinite(self.scale) and 0 < self.scale <= 10):
            raise ParameterError(f"--scale must be in (0, 10], got {self.scale!r}")
        c = np.asarray(self.centre, dtype=np.float64)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ParameterError(f"centre must be three finite numbers, got {self.centre!r}")

    def with_scale(self, scale: float) -> Placement:
        """The same plane and centre with another amplitude."""
        return Placement(centre=self.centre, scale=float(scale), plane=self.plane)

    def map(self, position: np.ndarray, velocity: np.ndarray, origin: np.ndarray | None = None):
        """Gesture coordinates (..., k) m and m/s → base-frame targets (..., 3), about ``origin`` (default 0)."""
        pos, vel = np.asarray(position, dtype=np.float64), np.asarray(velocity, dtype=np.float64)
        k = pos.shape[-1]
        if k not in (2, 3):
            raise DataError(f"targets must have 2 or 3 position axes, got {k}")
        rot = PLANES[self.plane][:k]
        o = np.zeros(k) if origin is None else np.asarray(origin, dtype=np.float64)
        return np.asarray(self.centre) + self.scale * (pos - o) @ rot, self.scale * vel @ rot

    def apply(self, trajectory: Trajectory) -> tuple[np.ndarray, np.ndarray]:
        """Hand targets in the base frame: positions (n, 3) m and velocities (n, 3) m/s."""
        pos, vel = trajectory.position, trajectory.velocity
        k = pos.shape[1]
        if k not in (2, 3):
            raise DataError(f"targets must have 2 or 3 position axes, got {k}")
        origin = np.asarray(trajectory.metadata.get("centre", pos.mean(axis=0)), dtype=np.float64)
        if origin.shape != (k,) or not np.all(np.isfinite(origin)):
            origin = pos.mean(axis=0)
        return self.map(pos, vel, origin)
