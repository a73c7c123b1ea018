"""Render the library's progress callbacks as a rich progress bar (the library itself never prints)."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator

ProgressCallback = Callable[[str, int, int], None]


@contextlib.contextmanager
def progress_bar(*, transient: bool = True) -> Iterator[ProgressCallback]:
    """Yield a callback ``(description, completed, total)`` that drives one rich progress task per description."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        transient=transient,
    ) as progress:
        tasks: dict[str, int] = {}

        def update(description: str, completed: int, total: int) -> None:
            if description not in tasks:
                tasks[description] = progress.add_task(description, total=total)
            progress.update(tasks[description], completed=completed, total=total)

        yield update


def console():
    """A rich console on stdout for command summaries."""
    from rich.console import Console

    return Console(highlight=False)
