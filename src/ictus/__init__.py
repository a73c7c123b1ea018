"""ictus: learn a generalised conducting gesture from demonstrations and beat time to music with it.

The public objects are re-exported lazily so that ``import ictus`` (and ``ictus --help``) stays fast.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

_LAZY = {
    "Recording": "ictus.data",
    "Gestures": "ictus.data",
    "IctusError": "ictus.errors",
    "ParameterError": "ictus.errors",
    "DataError": "ictus.errors",
    "FormatError": "ictus.errors",
    "NotFittedError": "ictus.errors",
    "GeneralisedGesture": "ictus.learn.gesture",
    "KeypointGeneraliser": "ictus.learn.generaliser",
}

__all__ = ["__version__", *_LAZY]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'ictus' has no attribute {name!r}")
