"""Conducting: map a learned gesture's goal points onto the beats of a piece (paper §4).

``adapt`` holds the goal-point time map shared by every way of conducting; ``offline`` is the whole-piece
pipeline behind ``ictus conduct`` (:func:`conduct`, :class:`Performance`); ``outputs`` writes its files;
``demo`` runs everything on the embedded default. Names are re-exported lazily so that the CLI can import
``ictus.conduct.outputs`` for its file names without loading the pipeline.
"""

from __future__ import annotations

import importlib
from typing import Any

_LAZY = {
    "conduct": "ictus.conduct.offline",
    "load_gesture": "ictus.conduct.offline",
    "Performance": "ictus.conduct.offline",
    "adapt": "ictus.conduct.adapt",
    "run_demo": "ictus.conduct.demo",
}

__all__ = list(_LAZY)


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'ictus.conduct' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)


from ictus._callable import make_callable  # noqa: E402

make_callable(
    __name__, "ictus.conduct.offline", "conduct"
)  # ictus.conduct(...) is ictus.conduct.conduct(...)
