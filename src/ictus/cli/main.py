"""Entry point of the ``ictus`` command.

Command modules import only typer and the standard library at top level, so ``ictus --help`` is instant;
each command imports the library it needs inside its body. Every :class:`~ictus.errors.IctusError`
becomes one red line on stderr and exit code 2 (``--verbose`` adds the traceback).
"""

from __future__ import annotations

import errno
import importlib
import signal
import sys
import threading
import traceback
import warnings
from pathlib import Path

import typer

from ictus.cli import _state
from ictus.cli._help import tidy_help

# one module per command group; each defines ``register(app)``
COMMAND_MODULES = (
    "simulate",
    "preprocess",
    "plot",
    "learn",
    "benchmark",
    "batch",
    "beats",
    "conduct",
    "live",
    "info",
    "serve",
    "demo",
    "robot",
)

app = typer.Typer(
    name="ictus",
    help="Learn a generalised conducting gesture from demonstrations and beat time to music with it.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _version(value: bool) -> None:
    if value:
        from ictus import __version__

        typer.echo(f"ictus {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    verbose: bool = typer.Option(False, "--verbose", "-v", help="Show tracebacks and debug logs."),
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version."
    ),
) -> None:
    _state.VERBOSE = verbose
    if verbose:
        import logging

        logging.basicConfig(level=logging.DEBUG, format="%(name)s: %(message)s")


for _name in COMMAND_MODULES:
    importlib.import_module(f"ictus.cli.{_name}").register(app)
tidy_help(app)


class _Terminated(BaseException):
    """SIGTERM, raised in the main thread so that ``finally`` blocks (atomic writes) unwind; exit 143."""


def _on_sigterm(signum, frame) -> None:
    raise _Terminated(128 + signum)


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit code (2 for bad input, 130 for Ctrl+C, 143 for SIGTERM)."""
    previous = None
    _state.STOPPED = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    shown = warnings.showwarning
    warnings.showwarning = _show_warning
    try:
        try:
            return _main(argv)
        except KeyboardInterrupt:  # a second Ctrl+C while the first was being reported
            return _interrupted(130)
        except _Terminated as exc:
            return _interrupted(int(exc.args[0]))
    finally:
        warnings.showwarning = shown
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A warning as one yellow ``warning:`` line on stderr (no source line; the traceback is for --verbose)."""
    from rich.console import Console
    from rich.text import Text

    text = " ".join(str(message).split())
    if not issubclass(category, UserWarning):  # numerical warnings from a library: say where, briefly
        text = f"{text} ({category.__name__} in {Path(filename).name}:{lineno})"
    Console(stderr=True, highlight=False, soft_wrap=True).print(
        Text.assemble(("warning:", "bold yellow"), " ", text)
    )


def _main(argv: list[str] | None) -> int:
    from ictus.errors import IctusError

    try:
        # under standalone_mode=False typer *returns* the code of an Exit (and 130 for Ctrl+C) instead of raising
        code = app(args=argv, prog_name="ictus", standalone_mode=False)
    except IctusError as exc:
        return _fail(str(exc))
    except OSError as exc:
        if exc.errno == errno.EPIPE:  # stdout closed early (| head): not an error of the command
            return 0
        where = f"{exc.filename}: " if exc.filename else ""
        return _fail(f"{where}{exc.strerror or exc}")
    except MemoryError:
        return _fail("not enough memory for these inputs; use fewer bars, samples or a lower rate")
    except RecursionError:
        return _fail("the input is nested too deeply to read; it is not a file ictus wrote")
    except typer.Exit as exc:
        return int(exc.exit_code or 0)
    except typer.Abort:
        return _interrupted(130)
    except _Terminated as exc:
        return _interrupted(int(exc.args[0]))
    except KeyboardInterrupt:
        return _interrupted(130)
    except Exception as exc:
        # click's usage errors (typer re-exports or vendors click, depending on its version) carry their own code
        fmt, exit_code = getattr(exc, "format_message", None), getattr(exc, "exit_code", None)
        if callable(fmt) and isinstance(exit_code, int):
            return _usage_error(exc, exit_code)
        raise
    if code == 130:
        return _interrupted(130)
    return code if isinstance(code, int) else 0


def _usage_error(exc: Exception, exit_code: int) -> int:
    """click's four-line ``Error:`` block as one ``error:`` line, with the ``--help`` to read."""
    message = " ".join(str(exc.format_message()).split()).rstrip(".")
    ctx = getattr(exc, "ctx", None)
    hint = ""
    if ctx is not None and getattr(ctx, "command_path", None):
        hint = f" (see '{ctx.command_path} --help')"
    if message and message[0].isupper() and not message[:2].isupper():
        message = message[0].lower() + message[1:]
    _print_error(f"{message}{hint}")
    return exit_code


def _interrupted(code: int) -> int:
    name = "Ctrl+C" if code == 130 else "SIGTERM"
    if _state.STOPPED is not None:
        _print_error(f"{_state.STOPPED} ({name})", colour="yellow")
    else:
        _print_error(f"interrupted ({name}); nothing half-written was left behind", colour="yellow")
    return code


def _print_error(message: str, *, colour: str = "red") -> None:
    from rich.console import Console
    from rich.text import Text

    line = Text.assemble(("error:", f"bold {colour}"), " ", message)  # the message is never markup
    Console(stderr=True, highlight=False, soft_wrap=True).print(line)


def _fail(message: str) -> int:
    if _state.VERBOSE:
        traceback.print_exc()
    _print_error(" ".join(message.split()) if "\n" in message else message)
    return 2


def run() -> None:  # pragma: no cover - console-script shim
    sys.exit(main())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
