"""Atomic output: every output of one command is staged beside its target and committed together, or none.

A crash, an error or Ctrl+C mid-run never leaves a partial file, a half-replaced folder or a stray temporary
file, and an output path that is one of the command's inputs is refused before anything is written.

- :func:`atomic_path` / :func:`atomic_open`: one file (temporary file beside it, renamed at the end).
- :func:`atomic_outputs`: all outputs of one command — files and folders — staged first, committed together
  when the block succeeds, all discarded when it fails.
- :func:`atomic_folder`: a command's output folder written as a whole; a manifest inside it lists what the
  command wrote, so the next run of the same command removes its own earlier files and never touches others.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import tempfile
import threading
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import IO

from ictus.errors import ParameterError

#: File inside an output folder listing what the command that wrote the folder put there.
MANIFEST = ".ictus-manifest.json"
_SIGNALS = (signal.SIGINT, signal.SIGTERM)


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
def signals_deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM until the block ends (in the main thread), so a commit is never cut in half.

    The signals are delivered, and their Python handlers run, as soon as the block exits.
    """
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, _SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _mkdirs(folder: Path) -> list[Path]:
    """Create ``folder`` and its missing parents; return the ones created, outermost first."""
    missing = []
    for candidate in (folder, *folder.parents):
        if candidate.exists():
            break
        missing.append(candidate)
    folder.mkdir(parents=True, exist_ok=True)
    return missing[::-1]


@contextlib.contextmanager
def _writable(target: Path) -> Iterator[None]:
    """Turn a failure to create ``target``'s folder or temporary file into one error naming ``target``."""
    try:
        yield
    except OSError as exc:
        raise ParameterError(
            f"cannot write {target} ({exc.strerror or exc}); choose a folder you can write to"
        ) from None


def _remove_dirs(created: list[Path]) -> None:
    for folder in reversed(created):
        with contextlib.suppress(OSError):
            folder.rmdir()


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path in the target's folder; rename it to ``path`` only if the block succeeds.

    ``suffix`` defaults to the target's own suffix, so libraries that pick a format from the extension
    (matplotlib, numpy) still see the right one.
    """
    target = Path(path)
    if target.is_dir():
        raise ParameterError(f"output {target} is a folder; give a file path")
    with _writable(target):
        created = _mkdirs(target.parent)
    tmp_path = None
    try:
        with signals_deferred(), _writable(target):  # no interruption between creating the file and owning it
            fd, tmp = tempfile.mkstemp(
                prefix=f".{target.name}.",
                suffix=suffix if suffix is not None else "".join(target.suffixes[-1:]),
                dir=target.parent,
            )
            os.close(fd)
            tmp_path = Path(tmp)
        yield tmp_path
        # mkstemp creates 0600; outputs get the permissions an ordinary open() would give them
        os.chmod(tmp_path, 0o666 & ~_umask())
        os.replace(tmp_path, target)
        created = []
    finally:
        with signals_deferred():
            if tmp_path is not None and tmp_path.exists():
                tmp_path.unlink()
            _remove_dirs(created)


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


class StagedOutputs:
    """The outputs of one command, staged beside their targets (see :func:`atomic_outputs`)."""

    def __init__(self, inputs: Iterable[str | os.PathLike] = ()) -> None:
        self._inputs = [Path(p) for p in inputs]
        self._files: list[tuple[Path, Path]] = []  # (temporary, target)
        self._folders: list[tuple[Path, Path, str]] = []  # (temporary folder, target, command)
        self._created: list[Path] = []  # parent folders this run created

    def _claim(self, target: Path) -> None:
        resolved = target.resolve()
        for _, other in self._files:
            if other.resolve() == resolved:
                raise ParameterError(f"output {target} is named twice; give each output its own path")
        for _, folder, _ in self._folders:
            if resolved == folder.resolve() or resolved.is_relative_to(folder.resolve()):
                raise ParameterError(f"output {target} lies in the output folder {folder}; choose another")
            if folder.resolve().is_relative_to(resolved):
                raise ParameterError(f"output folder {folder} lies in {target}; choose another")
        refuse_overwrite_inputs(target, self._inputs)

    def file(self, path: str | os.PathLike) -> Path:
        """Reserve an output file now (its folder must be writable); return the temporary path to write.

        The temporary file keeps the target's suffix; it is renamed to ``path`` at the commit.
        """
        target = Path(path)
        if target.is_dir():
            raise ParameterError(f"output {target} is a folder; give a file path")
        self._claim(target)
        with _writable(target):
            self._created += _mkdirs(target.parent)
            with signals_deferred():
                fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=target.suffix, dir=target.parent)
                os.close(fd)
                self._files.append((Path(tmp), target))
        return Path(tmp)

    def release(self, tmp: str | os.PathLike) -> None:
        """Give up an output reserved with :meth:`file` (its temporary path ``tmp``): nothing is committed for it.

        For an output that turns out not to apply (``ictus plot``'s Fig. 3 when the raw cycles are unknown).
        """
        for pair in self._files:
            if pair[0] == Path(tmp):
                self._files.remove(pair)
                with contextlib.suppress(OSError):
                    pair[0].unlink()
                return
        raise ParameterError(f"{tmp} is not a reserved output")

    def folder(self, path: str | os.PathLike, *, command: str) -> Path:
        """Reserve an output folder; return an empty temporary folder to write its contents into.

        At the commit the contents replace what an earlier run of ``command`` wrote in ``path`` (listed in its
        manifest); files in ``path`` that ictus did not write there are left alone.
        """
        target = Path(path)
        if str(path) in ("", ".") or target.resolve() == Path.cwd().resolve():
            raise ParameterError("an output folder must be named (not '' or the current folder)")
        if target.exists() and not target.is_dir():
            raise ParameterError(f"output folder {target} exists and is not a folder; choose another path")
        self._claim(target)
        for src in self._inputs:
            if src.resolve() == target.resolve():
                raise ParameterError(f"output folder {target} is also an input; choose another")
        with _writable(target):
            self._created += _mkdirs(target.resolve().parent)
            with signals_deferred():
                tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.resolve().parent))
                self._folders.append((tmp, target, command))
        return tmp

    # -- commit / discard ---------------------------------------------------------------------------------
    def _commit(self) -> None:
        mode = 0o666 & ~_umask()
        for tmp, target in self._files:
            os.chmod(tmp, mode)
            os.replace(tmp, target)
        for tmp, target, command in self._folders:
            _commit_folder(tmp, target, command, self._inputs, mode)
        self._files, self._folders, self._created = [], [], []

    def _discard(self) -> None:
        for tmp, _ in self._files:
            with contextlib.suppress(OSError):
                tmp.unlink()
        for tmp, _, _ in self._folders:
            shutil.rmtree(tmp, ignore_errors=True)
        _remove_dirs(self._created)
        self._files, self._folders, self._created = [], [], []


def _listing(folder: Path) -> list[str]:
    """Relative paths of every file under ``folder`` (POSIX separators), sorted."""
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if not p.is_dir())


def read_manifest(folder: str | os.PathLike) -> dict | None:
    """The manifest an ictus command left in ``folder`` (``{"command", "files"}``), or ``None``."""
    path = Path(folder) / MANIFEST
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    if not isinstance(doc, dict) or not isinstance(doc.get("files"), list):
        return None
    files = [
        f
        for f in doc["files"]
        if isinstance(f, str) and f and ".." not in Path(f).parts and not Path(f).is_absolute()
    ]
    return {"command": str(doc.get("command", "")), "files": files}


def _commit_folder(tmp: Path, target: Path, command: str, inputs: list[Path], mode: int) -> None:
    new_files = _listing(tmp)
    (tmp / MANIFEST).write_text(json.dumps({"command": command, "files": new_files}, indent=1) + "\n")
    for path in (tmp, *tmp.rglob("*")):
        os.chmod(path, (mode | 0o111) if path.is_dir() else mode)
    old = read_manifest(target) if target.is_dir() else None
    old_files = set(old["files"]) if old and old["command"] == command else set()
    if target.is_dir() and any(target.iterdir()):
        root = target.resolve()
        foreign = set(_listing(target)) - old_files - {MANIFEST}
        holds_input = any(p.resolve().is_relative_to(root) for p in inputs)
        if not foreign and not holds_input:
            # the folder holds only this command's earlier output: swap the whole folder
            aside = Path(tempfile.mkdtemp(prefix=f".{target.name}.old.", dir=tmp.parent))
            os.replace(target, aside / "old")
            os.replace(tmp, target)
            shutil.rmtree(aside, ignore_errors=True)
            return
        # other files live there too: replace ours file by file, remove our stale ones, leave the rest
        keep = {p.resolve() for p in inputs if p.exists()}
        for rel in new_files:
            if (target / rel).is_dir():
                raise ParameterError(f"{target / rel} is a folder in the way of an output file; move it")
        for rel in new_files:
            dest = target / rel
            dest.parent.mkdir(parents=True, exist_ok=True)
            os.replace(tmp / rel, dest)
        for rel in sorted(old_files - set(new_files)):
            stale = target / rel
            if stale.is_file() and stale.resolve() not in keep and stale.resolve().is_relative_to(root):
                stale.unlink()
                parent = stale.parent
                while parent != target:
                    with contextlib.suppress(OSError):
                        parent.rmdir()
                    parent = parent.parent
        os.replace(tmp / MANIFEST, target / MANIFEST)
        shutil.rmtree(tmp, ignore_errors=True)
        return
    if target.is_dir():
        target.rmdir()
    os.replace(tmp, target)


@contextlib.contextmanager
def atomic_outputs(*, inputs: Iterable[str | os.PathLike] = ()) -> Iterator[StagedOutputs]:
    """Stage every output of one command; commit them together if the block succeeds, discard them if not.

    Reserve each output at the top of the block (so a folder that cannot be written fails before any work),
    write to the temporary paths it returns, and let the block end: only then are the files renamed into
    place and the folders swapped in (with SIGINT/SIGTERM held, so the commit is never cut in half).
    An output that is one of ``inputs`` is refused.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> where = Path(tempfile.mkdtemp())
    >>> with atomic_outputs(inputs=[]) as staged:
    ...     table = staged.file(where / "table.csv")
    ...     report = staged.folder(where / "report", command="example")
    ...     _ = table.write_text("t,x\\n0,1\\n")
    ...     _ = (report / "fig.txt").write_text("a figure")
    >>> sorted(p.name for p in where.iterdir()), sorted(p.name for p in (where / "report").iterdir())
    (['report', 'table.csv'], ['.ictus-manifest.json', 'fig.txt'])
    >>> try:
    ...     with atomic_outputs() as staged:
    ...         _ = staged.file(where / "other.csv").write_text("half")
    ...         raise RuntimeError("the second output failed")
    ... except RuntimeError:
    ...     pass
    >>> (where / "other.csv").exists()
    False
    """
    staged = StagedOutputs(inputs)
    try:
        yield staged
    except BaseException:
        with signals_deferred():
            staged._discard()
        raise
    try:
        with signals_deferred():
            staged._commit()
    finally:
        staged._discard()


@contextlib.contextmanager
def atomic_folder(
    path: str | os.PathLike, *, command: str, inputs: Iterable[str | os.PathLike] = ()
) -> Iterator[Path]:
    """Write a command's output folder as a whole: yield an empty temporary folder, swap it in on success.

    What an earlier run of ``command`` wrote in ``path`` (its manifest) is replaced; other files stay.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> out = Path(tempfile.mkdtemp()) / "run"
    >>> with atomic_folder(out, command="example") as tmp:
    ...     _ = (tmp / "a.txt").write_text("first run")
    ...     _ = (tmp / "b.txt").write_text("first run")
    >>> _ = (out / "notes.txt").write_text("mine")  # not written by the command: kept
    >>> with atomic_folder(out, command="example") as tmp:
    ...     _ = (tmp / "a.txt").write_text("second run")
    >>> sorted(p.name for p in out.iterdir())
    ['.ictus-manifest.json', 'a.txt', 'notes.txt']
    """
    with atomic_outputs(inputs=inputs) as staged:
        yield staged.folder(path, command=command)
