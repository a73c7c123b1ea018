"""`ictus serve`: serve a web player folder on http://127.0.0.1 (loopback only) until Ctrl+C."""

from __future__ import annotations

from pathlib import Path

import typer


def register(app: typer.Typer) -> None:
    """Add ``ictus serve`` to ``app``."""

    @app.command("serve")
    def serve(
        directory: Path = typer.Argument(
            ..., metavar="DIR", help="Player folder written by `ictus conduct --html`."
        ),
        port: int = typer.Option(0, "--port", "-p", help="TCP port on 127.0.0.1 (0 picks a free one)."),
    ) -> None:
        """Serve a player folder on 127.0.0.1 only (files inside DIR only, with seeking audio); Ctrl+C stops
        (exit 130)."""
        from ictus.errors import ParameterError
        from ictus.render.serve import serve as serve_folder

        # (a bad --port is reported by the server itself, first)
        if 0 <= port <= 65535 and directory.is_dir() and not (directory / "index.html").is_file():
            raise ParameterError(
                f"{directory} has no index.html; give the folder written by ictus conduct --html"
            )

        from ictus.cli import _state

        def ready(url: str) -> None:
            # from now on Ctrl+C is the designed stop: exit 130 (SIGTERM 143) like every command, with this line
            _state.STOPPED = f"stopped serving {directory} at {url}"
            typer.echo(f"Serving {directory} at {url}  (Ctrl+C to stop)")

        serve_folder(directory, port=port, ready=ready)
