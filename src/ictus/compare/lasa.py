"""Reader of the LASA handwriting set (Khansari-Zadeh & Billard 2011): plain MATLAB v5 ``.mat`` files.

Read with ``scipy.io.loadmat`` (no pickle); :func:`lasa_gestures` time-normalises the 7 demonstrations of a
shape into :class:`~ictus.data.Gestures` so that the (non-periodic) learners can take them.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ictus._validate import positive_int
from ictus.data import CHANNELS_2D, Gestures
from ictus.errors import DataError, FormatError

LASA_FOLDER = "lasa_handwriting"
#: LASA positions have no stated unit; ictus reads them as millimetres
MM = 1e-3


@dataclass(frozen=True, eq=False)
class LasaShape:
    """The demonstrations of one LASA shape, as stored.

    Attributes
    ----------
    name : str
        File stem (``"Angle"``, ``"CShape"`` …).
    pos, vel : list of arrays, shape (n_frames, 2)
        Positions (metres, read as mm) and velocities (m/s) of each demonstration.
    t : list of arrays, shape (n_frames,)
        Seconds from the start of each demonstration.
    """

    name: str
    pos: list[np.ndarray]
    vel: list[np.ndarray]
    t: list[np.ndarray]

    @property
    def n_demos(self) -> int:
        return len(self.pos)

    @property
    def durations(self) -> np.ndarray:
        """Duration of every demonstration in seconds, shape (n_demos,)."""
        return np.array([float(t[-1] - t[0]) for t in self.t])


def lasa_folder() -> Path:
    """The LASA folder inside the shared data folder."""
    from ictus.io.shared import shared_data_path

    return shared_data_path(LASA_FOLDER)


def lasa_names(folder: str | os.PathLike | None = None) -> list[str]:
    """Sorted names of the shapes (``.mat`` stems) in ``folder`` (default: the shared LASA folder)."""
    folder = lasa_folder() if folder is None else Path(folder)
    names = sorted(p.stem for p in Path(folder).glob("*.mat"))
    if not names:
        raise DataError(f"{folder}: no LASA .mat files found")
    return names


def _field(struct: object, name: str, source: str) -> np.ndarray:
    try:
        value = getattr(struct, name)
    except AttributeError:
        raise FormatError(f"{source}: a demonstration has no '{name}' field") from None
    return np.asarray(value, dtype=np.float64)


def read_lasa(path: str | os.PathLike) -> LasaShape:
    """Read one LASA ``.mat`` file: ``demos`` (1×n cell) of structs with ``pos``, ``vel`` (2×N) and ``t`` (1×N).

    Raises
    ------
    FormatError
        Not a MATLAB v5 file, no ``demos`` cell, or malformed demonstrations.
    """
    from scipy.io import loadmat

    path = Path(path)
    if not path.is_file():
        raise FormatError(f"{path}: no such file")
    try:
        doc = loadmat(path, squeeze_me=True, struct_as_record=False)
    except (ValueError, TypeError, OSError, NotImplementedError) as exc:
        raise FormatError(f"{path}: not a readable MATLAB v5 file ({exc})") from None
    if "demos" not in doc:
        raise FormatError(
            f"{path}: no 'demos' variable; keys are {sorted(k for k in doc if not k.startswith('__'))}"
        )
    demos = np.atleast_1d(doc["demos"])
    pos, vel, times = [], [], []
    for demo in demos:
        p = _field(demo, "pos", str(path))
        v = _field(demo, "vel", str(path))
        t = _field(demo, "t", str(path)).reshape(-1)
        if p.ndim != 2 or p.shape[0] != 2 or v.shape != p.shape or t.size != p.shape[1] or t.size < 8:
            raise FormatError(
                f"{path}: demonstration with pos {p.shape}, vel {v.shape}, t {t.shape}; want 2×N, 2×N, N"
            )
        if not np.all(np.isfinite(p)) or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise FormatError(f"{path}: demonstration with non-finite values or non-increasing t")
        pos.append(p.T * MM)
        vel.append(v.T * MM)
        times.append(t - t[0])
    if not pos:
        raise FormatError(f"{path}: 'demos' is empty")
    return LasaShape(name=path.stem, pos=pos, vel=vel, t=times)


def load_lasa(name: str, folder: str | os.PathLike | None = None) -> LasaShape:
    """Read the shape ``name`` (file stem) from ``folder`` (default: the shared LASA folder)."""
    folder = lasa_folder() if folder is None else Path(folder)
    path = Path(folder) / f"{name}.mat"
    if not path.is_file():
        raise DataError(
            f"LASA shape {name!r} not found in {folder}; available: {', '.join(lasa_names(folder))}"
        )
    return read_lasa(path)


def resample_demo(t: np.ndarray, values: np.ndarray, n_samples: int) -> np.ndarray:
    """Linear resampling of one demonstration to ``n_samples`` equally spaced instants over its own duration.

    Returns an array of shape (n_samples, n_dims).
    """
    grid = np.linspace(t[0], t[-1], n_samples)
    return np.column_stack([np.interp(grid, t, values[:, d]) for d in range(values.shape[1])])


def lasa_gestures(shape: LasaShape, *, n_samples: int = 200, demos: list[int] | None = None) -> Gestures:
    """Time-normalise demonstrations into :class:`~ictus.data.Gestures` (open movements, no normalisation).

    Demonstration ``i`` of duration :math:`T_i` is resampled to ``n_samples`` instants spanning ``[0, T_i]``
    and placed on the common axis ``t[n] = n * step``, ``step = T̄ / (n_samples - 1)`` (so ``t[-1] = T̄``, the
    mean duration, and ``bar_duration = n_samples * step`` keeps the learners' ``bar_duration / n_samples``
    sample spacing); its velocity is multiplied by :math:`T_i / \\bar T` so that it stays the derivative of the
    position on the common axis. With ``periodic=False`` the learners' data range is ``[0, T̄]``.

    Parameters
    ----------
    shape : LasaShape
    n_samples : int
        Samples per demonstration.
    demos : list of int, optional
        Which demonstrations to keep (default all), e.g. all but a held-out one.
    """
    n = positive_int(n_samples, "n_samples", minimum=8)
    idx = list(range(shape.n_demos)) if demos is None else list(demos)
    if len(idx) < 3:
        raise DataError(f"need at least 3 demonstrations of {shape.name}, got {len(idx)}")
    durations = shape.durations[idx]
    mean_duration = float(durations.mean())
    data = []
    for i, dur in zip(idx, durations, strict=True):
        p = resample_demo(shape.t[i], shape.pos[i], n)
        v = resample_demo(shape.t[i], shape.vel[i], n) * (dur / mean_duration)
        data.append(np.hstack([p, v]))
    step = mean_duration / (n - 1)  # [s/sample]; the axis ends at the mean duration
    return Gestures(
        data=np.array(data),
        t=np.arange(n) * step,
        channels=CHANNELS_2D,
        bars=np.asarray(idx, dtype=np.int64),
        bar_duration=n * step,
        meter=1,
        normalisation="none",
        metadata={"source": "LASA handwriting", "shape": shape.name, "demos": idx, "unit": "read as mm"},
    )
