"""Up-front checks of command-line outputs and seeds, run before anything is written."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

MAX_SEED = 2**32 - 1


def check_output_file(path: Path | None, option: str, suffixes: Iterable[str] | None = None) -> None:
    """Refuse an output file path with the wrong extension, or one that is an existing folder.

    Raises :class:`~ictus.errors.ParameterError` naming ``option`` and the fix; ``None`` passes.
    """
    from ictus.errors import ParameterError

    if path is None:
        return
    allowed = tuple(suffixes or ())
    if allowed and path.suffix.lower() not in allowed:
        raise ParameterError(f"{option} {path} must end in {' or '.join(allowed)}")
    if path.is_dir():
        raise ParameterError(f"{option} {path} is a folder; give a file path")
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise ParameterError(
                    f"{option} {path}: {parent} is a file, not a folder; choose another path"
                )
            break


def check_output_folder(path: Path | None, option: str) -> None:
    """Refuse an output folder path that is an existing file (or lies under one)."""
    from ictus.errors import ParameterError

    if path is None:
        return
    for candidate in (path, *path.parents):
        if candidate.exists():
            if candidate == path and not path.is_dir():
                raise ParameterError(
                    f"{option} {path} exists and is not a folder; choose another output folder"
                )
            if not candidate.is_dir():
                raise ParameterError(f"{option} {path}: {candidate} is a file, not a folder; choose a folder")
            break


def check_seed(seed: int, option: str = "--seed") -> None:
    """Refuse a seed numpy cannot use (it must be in 0..2**32-1)."""
    from ictus.errors import ParameterError

    if not 0 <= seed <= MAX_SEED:
        raise ParameterError(f"{option} must be an integer in 0..{MAX_SEED}, got {seed}")
