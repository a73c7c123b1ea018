"""A tiny static file server for a player folder, bound to the loopback interface only (``ictus serve``).

It serves files inside one folder and nothing else (no ``..``, absolute paths, encoded traversal or
symlinks that leave it), with explicit MIME types and HTTP Range requests so the audio element can seek.
"""

from __future__ import annotations

import logging
import mimetypes
import os
import re
import socket
import sys
import threading
from collections.abc import Callable
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import unquote, urlsplit

from ictus.errors import ParameterError

logger = logging.getLogger(__name__)

HOST = "127.0.0.1"
CHUNK = 64 * 1024  # bytes per write
MIME_TYPES = {
    ".html": "text/html; charset=utf-8",
    ".htm": "text/html; charset=utf-8",
    ".js": "text/javascript; charset=utf-8",
    ".mjs": "text/javascript; charset=utf-8",
    ".css": "text/css; charset=utf-8",
    ".json": "application/json",
    ".txt": "text/plain; charset=utf-8",
    ".csv": "text/csv; charset=utf-8",
    ".md": "text/markdown; charset=utf-8",
    ".svg": "image/svg+xml",
    ".png": "image/png",
    ".jpg": "image/jpeg",
    ".jpeg": "image/jpeg",
    ".ico": "image/x-icon",
    ".wav": "audio/wav",
    ".mp3": "audio/mpeg",
    ".ogg": "audio/ogg",
    ".oga": "audio/ogg",
    ".opus": "audio/ogg",
    ".flac": "audio/flac",
    ".m4a": "audio/mp4",
    ".webm": "audio/webm",
    ".mp4": "video/mp4",
}
_RANGE = re.compile(r"^bytes=(\d*)-(\d*)$")


def content_type(path: str | os.PathLike) -> str:
    """MIME type sent for ``path`` (by suffix; ``application/octet-stream`` when unknown)."""
    suffix = Path(path).suffix.lower()
    if suffix in MIME_TYPES:
        return MIME_TYPES[suffix]
    guessed, _ = mimetypes.guess_type(str(path), strict=True)
    return guessed or "application/octet-stream"


def parse_range(header: str | None, size: int) -> tuple[int, int] | None:
    """Byte range ``(first, last)`` (inclusive) asked for by a ``Range`` header, or ``None`` for the whole file.

    Only one ``bytes=`` range is honoured (a multi-range request gets the whole file, as RFC 9110 allows).

    Raises
    ------
    ValueError
        If the range cannot be satisfied (the server answers 416).
    """
    if not header:
        return None
    m = _RANGE.match(header.strip())
    if not m:
        return None  # unknown unit or several ranges: ignore the header
    first, last = m.groups()
    if first == "" and last == "":
        return None
    if first == "":  # suffix range: the last N bytes
        n = int(last)
        if n == 0 or size == 0:
            raise ValueError("empty suffix range")
        return max(0, size - n), size - 1
    start = int(first)
    end = size - 1 if last == "" else min(int(last), size - 1)
    if start >= size or end < start:
        raise ValueError(f"range {header} outside a file of {size} bytes")
    return start, end


def resolve_request_path(root: Path, raw_path: str) -> Path | None:
    """The file inside ``root`` a request path names, or ``None`` if it is outside, hidden or malformed.

    ``root`` must already be resolved. A folder maps to its ``index.html``.
    """
    path = urlsplit(raw_path).path
    if "\x00" in path or "\\" in path:
        return None
    decoded = unquote(path, errors="strict") if "%" in path else path
    if "\x00" in decoded or "\\" in decoded or not decoded.startswith("/"):
        return None
    parts = [part for part in decoded.split("/") if part not in ("", ".")]
    if any(part == ".." or part.startswith(".") for part in parts):
        return None  # traversal, or hidden files (atomic writes' temporaries, .git …)
    candidate = root.joinpath(*parts) if parts else root
    try:
        resolved = candidate.resolve(strict=True)
    except (OSError, RuntimeError):
        return None
    if resolved != root and not resolved.is_relative_to(root):
        return None  # a symlink that leaves the folder
    if resolved.is_dir():
        resolved = resolved / "index.html"
        if not resolved.is_file():
            return None
    return resolved if resolved.is_file() else None


class _Handler(BaseHTTPRequestHandler):
    server: PlayerServer
    server_version = "ictus-serve"
    protocol_version = "HTTP/1.1"

    def version_string(self) -> str:
        return self.server_version

    def do_GET(self) -> None:
        self._send(body=True)

    def do_HEAD(self) -> None:
        self._send(body=False)

    def _refuse(self, status: HTTPStatus, extra: dict[str, str] | None = None) -> None:
        body = f"{status.value} {status.phrase}\n".encode()
        self.send_response(status)
        self.send_header("Content-Type", "text/plain; charset=utf-8")
        self.send_header("Content-Length", str(len(body)))
        for key, value in (extra or {}).items():
            self.send_header(key, value)
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    def _send(self, *, body: bool) -> None:
        hosts = self.headers.get_all("Host") or []
        if len(hosts) != 1:  # RFC 9112 §3.2: exactly one Host header, else 400
            self._refuse(HTTPStatus.BAD_REQUEST)
            return
        host = hosts[0].strip().lower()
        if host not in self.server.allowed_hosts:  # DNS rebinding: only loopback names reach the files
            self._refuse(HTTPStatus.MISDIRECTED_REQUEST)
            return
        try:
            path = resolve_request_path(self.server.root, self.path)
        except UnicodeDecodeError:
            path = None
        if path is None:
            self._refuse(HTTPStatus.NOT_FOUND)
            return
        size = path.stat().st_size
        try:
            rng = parse_range(self.headers.get("Range"), size)
        except ValueError:
            self._refuse(HTTPStatus.REQUESTED_RANGE_NOT_SATISFIABLE, {"Content-Range": f"bytes */{size}"})
            return
        start, end = rng if rng is not None else (0, size - 1)
        length = max(0, end - start + 1)
        self.send_response(HTTPStatus.PARTIAL_CONTENT if rng is not None else HTTPStatus.OK)
        self.send_header("Content-Type", content_type(path))
        self.send_header("Content-Length", str(length))
        self.send_header("Accept-Ranges", "bytes")
        if rng is not None:
            self.send_header("Content-Range", f"bytes {start}-{end}/{size}")
        self.send_header("Cache-Control", "no-cache")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.send_header("Referrer-Policy", "no-referrer")
        self.end_headers()
        if not body or length == 0:
            return
        try:
            with path.open("rb") as fh:
                fh.seek(start)
                remaining = length
                while remaining > 0:
                    chunk = fh.read(min(CHUNK, remaining))
                    if not chunk:
                        break
                    self.wfile.write(chunk)
                    remaining -= len(chunk)
        except (BrokenPipeError, ConnectionResetError):  # the browser dropped a media request: normal
            self.close_connection = True

    def _other(self) -> None:
        self._refuse(HTTPStatus.METHOD_NOT_ALLOWED, {"Allow": "GET, HEAD"})

    do_POST = do_PUT = do_DELETE = do_PATCH = do_OPTIONS = _other

    def log_message(self, format: str, *args) -> None:
        logger.debug("%s %s", self.address_string(), format % args)


class PlayerServer(ThreadingHTTPServer):
    """HTTP server for one folder on 127.0.0.1, one thread per connection; ``url`` is its address once bound."""

    daemon_threads = True
    allow_reuse_address = False
    request_queue_size = min(
        socket.SOMAXCONN, 1024
    )  # listen backlog: a page load opens many connections at once

    def handle_error(self, request, client_address) -> None:
        """One log line per failed connection (a browser that drops a media request is normal), no traceback."""
        exc = sys.exc_info()[1]
        if isinstance(exc, ConnectionError | TimeoutError):
            logger.debug("%s:%s disconnected early (%s)", *client_address[:2], type(exc).__name__)
        else:
            logger.warning("%s:%s request failed: %s: %s", *client_address[:2], type(exc).__name__, exc)

    def __init__(self, directory: str | os.PathLike, *, port: int = 0) -> None:
        root = Path(directory)
        if not root.is_dir():
            raise ParameterError(
                f"{directory} is not a folder; give the folder written by ictus conduct --html"
            )
        if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
            raise ParameterError(f"port must be an integer in 0..65535 (0 picks a free one), got {port!r}")
        self.root = root.resolve()
        try:
            super().__init__((HOST, port), _Handler)
        except OSError as exc:
            raise ParameterError(f"cannot listen on {HOST}:{port} ({exc.strerror}); try --port 0") from None
        bound = self.server_address[1]
        self.allowed_hosts = frozenset(f"{name}:{bound}" for name in (HOST, "localhost", "[::1]"))

    @property
    def port(self) -> int:
        return int(self.server_address[1])

    @property
    def url(self) -> str:
        return f"http://{HOST}:{self.port}/"

    def start_background(self) -> threading.Thread:
        """Serve from a daemon thread (for tests and notebooks); stop with :meth:`stop`."""
        thread = threading.Thread(target=self.serve_forever, name="ictus-serve", daemon=True)
        thread.start()
        return thread

    def stop(self) -> None:
        """Stop serving and close the socket."""
        self.shutdown()
        self.server_close()


def serve(directory: str | os.PathLike, *, port: int = 0, ready: Callable[[str], None] | None = None) -> None:
    """Serve ``directory`` on ``http://127.0.0.1:<port>/`` until interrupted.

    Parameters
    ----------
    directory : path
        The player folder (``index.html`` …).
    port : int
        TCP port; 0 picks a free one.
    ready : callable, optional
        Called with the URL once the socket listens (the CLI prints it).

    Raises
    ------
    ParameterError
        If ``directory`` is not a folder, or the port is invalid or busy.
    """
    server = PlayerServer(directory, port=port)
    try:
        if ready is not None:
            ready(server.url)
        server.serve_forever()
    finally:
        server.server_close()
