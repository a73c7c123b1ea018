"""The CLI's terminal output: rich progress bars for the library's callbacks, the stdout console, and
:func:`esc`, which every user-supplied string (file names, marker names, JSON fields) goes through before it
reaches rich markup (the library itself never prints)."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator

ProgressCallback = Callable[[str, int, int], None]


@contextlib.contextmanager
def progress_bar(*, transient: bool = True) -> Iterator[ProgressCallback]:
    """Yield a callback ``(description, completed, total)`` that drives one rich progress task per description."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    where = Console(stderr=True)  # stdout carries the results; a bar is drawn only on a terminal
    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        transient=transient,
        console=where,
        disable=not where.is_terminal,
    ) as progress:
        tasks: dict[str, int] = {}

        def update(description: str, completed: int, total: int) -> None:
            if description not in tasks:
                tasks[description] = progress.add_task(description, total=total)
            progress.update(tasks[description], completed=completed, total=total)

        yield update


def esc(value: object) -> str:
    """``value`` as text that rich prints literally: ``take[/b].csv`` stays ``take[/b].csv``, not markup."""
    from rich.markup import escape

    return escape(str(value))


def console():
    """A rich console on stdout for command summaries (lines are not hard-wrapped when piped)."""
    from rich.console import Console

    return Console(highlight=False, soft_wrap=True)
