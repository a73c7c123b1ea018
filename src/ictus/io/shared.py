"""Locate the shared folder of real recordings and annotations (``../shared/data`` or ``$ICTUS_SHARED_DATA``).

Nothing in it ships with ictus; tests, benchmarks and ``ictus benchmark --real`` read it in place.
"""

from __future__ import annotations

import os
from pathlib import Path

from ictus.errors import DataError

ENV_VAR = "ICTUS_SHARED_DATA"


def shared_data_dir() -> Path:
    """Return the shared data folder.

    Looks at ``$ICTUS_SHARED_DATA``, then for ``shared/data`` beside the current folder or beside any
    parent of it or of the installed package.

    Raises
    ------
    DataError
        If no such folder exists.
    """
    env = os.environ.get(ENV_VAR)
    if env:
        path = Path(env)
        if path.is_dir():
            return path
        raise DataError(f"${ENV_VAR}={env} is not a folder; point it at the shared data folder")
    starts = [Path.cwd().resolve(), Path(__file__).resolve().parent]
    for start in starts:
        for parent in (start, *start.parents):
            candidate = parent / "shared" / "data"
            if candidate.is_dir():
                return candidate
    raise DataError(
        f"shared data folder not found; set ${ENV_VAR} to the folder that holds lasa_handwriting/"
    )


def shared_data_path(*parts: str) -> Path:
    """Return a path inside the shared data folder, checking that it exists."""
    path = shared_data_dir().joinpath(*parts)
    if not path.exists():
        raise DataError(f"{path} not found in the shared data folder")
    return path
