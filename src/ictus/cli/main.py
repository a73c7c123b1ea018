"""Entry point of the ``ictus`` command.

Command modules import only typer and the standard library at top level, so ``ictus --help`` is instant;
each command imports the library it needs inside its body. Every :class:`~ictus.errors.IctusError`
becomes one red line on stderr and exit code 2 (``--verbose`` adds the traceback).
"""

from __future__ import annotations

import importlib
import signal
import sys
import threading
import traceback

import typer

from ictus.cli import _state

# one module per command group; each defines ``register(app)``
COMMAND_MODULES = (
    "simulate",
    "preprocess",
    "plot",
    "learn",
    "benchmark",
    "beats",
    "conduct",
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


def _on_sigterm(signum, frame) -> None:
    # unwind normally, so atomic writes delete their temporary files instead of leaving them behind
    raise SystemExit(128 + signum)


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit code (2 for bad input)."""
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        return _main(argv)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _main(argv: list[str] | None) -> int:
    from ictus.errors import IctusError

    try:
        app(args=argv, prog_name="ictus", standalone_mode=False)
    except IctusError as exc:
        return _fail(str(exc))
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        return _fail(f"{where}{exc.strerror or exc}")
    except MemoryError:
        return _fail("not enough memory for these inputs; use fewer bars, samples or a lower rate")
    except typer.Exit as exc:
        return int(exc.exit_code or 0)
    except typer.Abort:
        typer.echo("Aborted.", err=True)
        return 1
    except KeyboardInterrupt:
        typer.echo("Interrupted.", err=True)
        return 130
    except Exception as exc:
        # click's usage errors (typer re-exports or vendors click, depending on its version) carry their own code
        show, code = getattr(exc, "show", None), getattr(exc, "exit_code", None)
        if callable(show) and isinstance(code, int):
            show()
            return code
        raise
    return 0


def _fail(message: str) -> int:
    if _state.VERBOSE:
        traceback.print_exc()
    from rich.console import Console

    Console(stderr=True, highlight=False, soft_wrap=True).print(f"[bold red]error:[/] {message}", markup=True)
    return 2


def run() -> None:  # pragma: no cover - console-script shim
    sys.exit(main())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
