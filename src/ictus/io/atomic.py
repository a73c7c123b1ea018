"""Atomic output: write to a temporary file beside the target, then rename over it.

A crash or an error mid-write never leaves a partial file, and an output path that is one of the
command's inputs is refused before anything is written.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import IO

from ictus.errors import ParameterError


def refuse_overwrite_inputs(out: str | os.PathLike, inputs: Iterable[str | os.PathLike]) -> None:
    """Raise :class:`ParameterError` if ``out`` is the same file as one of ``inputs``."""
    out_path = Path(out).resolve()
    for src in inputs:
        src_path = Path(src).resolve()
        if out_path == src_path or (out_path.exists() and src_path.exists() and out_path.samefile(src_path)):
            raise ParameterError(f"output {out} is also an input; choose another output path")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path in the target's folder; rename it to ``path`` only if the block succeeds.

    ``suffix`` defaults to the target's own suffix, so libraries that pick a format from the extension
    (matplotlib, numpy) still see the right one.
    """
    target = Path(path)
    if target.is_dir():
        raise ParameterError(f"output {target} is a folder; give a file path")
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{target.name}.",
        suffix=suffix if suffix is not None else "".join(target.suffixes[-1:]),
        dir=target.parent,
    )
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        # mkstemp creates 0600; outputs get the permissions an ordinary open() would give them
        os.chmod(tmp_path, 0o666 & ~_umask())
        os.replace(tmp_path, target)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike, mode: str = "w", **kwargs) -> Iterator[IO]:
    """Open a temporary file for writing; it replaces ``path`` only when the block exits cleanly."""
    if "r" in mode or "a" in mode:
        raise ParameterError(f"atomic_open is for writing only, got mode {mode!r}")
    if "b" not in mode:
        kwargs.setdefault("encoding", "utf-8")
        kwargs.setdefault("newline", "")
    with atomic_path(path) as tmp, open(tmp, mode, **kwargs) as fh:
        yield fh


@contextlib.contextmanager
def atomic_folder(path: str | os.PathLike) -> Iterator[Path]:
    """Yield an empty temporary folder beside ``path``; on success its entries replace ``path``'s.

    A missing ``path`` is created by renaming the whole temporary folder; an existing one gets each entry
    replaced (sub-folders as a whole), other files in it are left alone. On error nothing changes.
    """
    import shutil

    target = Path(path)
    if target.exists() and not target.is_dir():
        raise ParameterError(f"output {target} exists and is not a folder; choose another output folder")
    parent = target.resolve().parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=parent))
    try:
        yield tmp
        for item in tmp.iterdir():  # mkdtemp/mkstemp create 0700/0600; outputs are meant to be shared
            if item.is_file():
                item.chmod(0o666 & ~_umask())
        tmp.chmod(0o777 & ~_umask())
        if not target.exists():
            os.replace(tmp, target)
        else:
            for item in sorted(tmp.iterdir()):
                dest = target / item.name
                if item.is_dir() and dest.is_dir():
                    shutil.rmtree(dest)
                os.replace(item, dest)
            tmp.rmdir()
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
