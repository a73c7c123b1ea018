"""ictus: learn a generalised conducting gesture from demonstrations and beat time to music with it.

Where to start
--------------
The pipeline, one function or class per step (each with a docstring and an example)::

    import ictus

    sim = ictus.simulate(model=1, subject=1, n_bars=40, random_state=0)   # a take with known truth
    rec = ictus.read_recording("take.c3d")                                # … or a real one (C3D, Motive, QTM, NPZ)
    gestures = ictus.preprocess(sim.recording)                            # Gestures (n_cycles, 200, 4)
    est = ictus.KeypointGeneraliser(random_state=0).fit(gestures)         # DPGMM → HMM → DTW → spline
    est.gesture_.save("gesture.json")                                     # GeneralisedGesture
    perf = ictus.conduct("song.wav", est.gesture_)                        # Performance: beats + Trajectory

The data objects are frozen dataclasses: :class:`Recording`, :class:`Gestures`, :class:`GeneralisedGesture`,
:class:`Beats`, :class:`Trajectory`, :class:`Performance`. Every error a user can cause is an
:class:`IctusError` (:class:`ParameterError`, :class:`DataError`, :class:`FormatError`, :class:`NotFittedError`).
The command line (``ictus --help``) wraps the same functions. The public objects are imported lazily, so
``import ictus`` stays fast.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

_LAZY = {
    # the pipeline
    "simulate": None,  # callable packages: ictus.simulate(...) is ictus.simulate.simulate(...)
    "read_recording": "ictus.io.readers",
    "preprocess": None,
    "KeypointGeneraliser": "ictus.learn.generaliser",
    "conduct": None,
    # data objects
    "Recording": "ictus.data",
    "Gestures": "ictus.data",
    "GeneralisedGesture": "ictus.learn.gesture",
    "Beats": "ictus.music.types",
    "Trajectory": "ictus.music.types",
    "Performance": "ictus.conduct",
    # errors and warnings
    "IctusError": "ictus.errors",
    "ParameterError": "ictus.errors",
    "DataError": "ictus.errors",
    "FormatError": "ictus.errors",
    "NotFittedError": "ictus.errors",
    "IctusWarning": "ictus.errors",
    "ConvergenceWarning": "ictus.errors",
    "QualityWarning": "ictus.errors",
}

__all__ = ["__version__", *_LAZY]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        where = _LAZY[name]
        value = (
            importlib.import_module(f"ictus.{name}")
            if where is None
            else getattr(importlib.import_module(where), name)
        )
        globals()[name] = value  # later look-ups are plain attribute access
        return value
    raise AttributeError(f"module 'ictus' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
