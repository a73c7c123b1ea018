"""The live web page of ``ictus live --serve``: one loopback port serves the page (same look as the off-line
player) and a WebSocket that pushes the hand, the beats and the tempo as they happen.

Messages are JSON objects: ``{"type": "hello", "meter", "outline", "goal_points", "rate", "title"}`` on
connection, then ``{"type": "hand", "t", "x", "y", "vx", "vy"}`` (at most :data:`PAGE_RATE` per second),
``{"type": "beat", "n", "beat_in_bar", "t"}``, ``{"type": "tempo", "bpm"}``, ``{"type": "state", "name"}`` and
``{"type": "end"}``. The conducting loop only puts messages on a bounded queue (dropping hand messages if a
browser is slow); a sender thread delivers them, so a page can never stall the conducting.
"""

from __future__ import annotations

import json
import logging
import queue
import threading
from http import HTTPStatus
from importlib import resources
from typing import Any

import numpy as np

from ictus.errors import ParameterError

logger = logging.getLogger(__name__)

HOST = "127.0.0.1"
#: Hand messages per second sent to the page (a display needs no more; the OSC stream keeps the full rate).
PAGE_RATE = 60.0
_FILES = {"/": ("live.html", "text/html; charset=utf-8"), "/live.js": ("live.js", "text/javascript; charset=utf-8"),
          "/player.css": ("player.css", "text/css; charset=utf-8")}  # fmt: skip


def _asset(name: str) -> bytes:
    return resources.files("ictus.render").joinpath("web", name).read_bytes()


class LivePageSink:
    """Serve the live page on ``127.0.0.1:port`` (0 = any free port) and stream the conducting to it.

    Parameters
    ----------
    hello : dict
        What the page needs to draw the pattern: ``meter``, ``outline`` (n, 2), ``goal_points`` (meter, 2),
        ``title``, ``rate``.
    port : int
        TCP port; a port in use is a :class:`~ictus.errors.ParameterError`.
    """

    def __init__(self, hello: dict[str, Any], *, port: int = 0, rate: float = 100.0) -> None:
        from websockets.sync.server import serve

        self.hello = {"type": "hello", **hello}
        self._clients: set = set()
        self._lock = threading.Lock()
        self._queue: queue.Queue = queue.Queue(maxsize=2048)
        self._every = max(1, int(np.ceil(rate / PAGE_RATE)))
        self._n = 0
        if not 0 <= int(port) <= 65535:
            raise ParameterError(f"--port must lie in 0..65535, got {port}")
        try:
            self._server = serve(
                self._handle, HOST, int(port), process_request=self._http, compression=None,
                ping_interval=None, server_header=None,
            )  # fmt: skip
        except OSError as exc:
            raise ParameterError(
                f"--port {port}: cannot listen on {HOST}:{port} ({exc.strerror or exc}); choose another port"
            ) from None
        self.port = int(self._server.socket.getsockname()[1])
        self.url = f"http://{HOST}:{self.port}/"
        self._serve_thread = threading.Thread(
            target=self._server.serve_forever, name="ictus-live-page", daemon=True
        )
        self._serve_thread.start()
        self._send_thread = threading.Thread(target=self._sender, name="ictus-live-send", daemon=True)
        self._send_thread.start()

    # -- HTTP side --------------------------------------------------------------------------------------
    def _http(self, connection, request):
        from websockets.datastructures import Headers
        from websockets.http11 import Response

        host = request.headers.get("Host", "")
        if host not in (f"{HOST}:{self.port}", f"localhost:{self.port}"):
            return connection.respond(HTTPStatus.MISDIRECTED_REQUEST, "wrong Host\n")
        path = request.path.split("?", 1)[0]
        if path == "/ws":
            origin = request.headers.get("Origin")
            if origin is not None and origin not in (
                f"http://{HOST}:{self.port}",
                f"http://localhost:{self.port}",
            ):
                return connection.respond(HTTPStatus.FORBIDDEN, "foreign origin\n")
            return None  # go on with the WebSocket handshake
        if path not in _FILES:
            return connection.respond(HTTPStatus.NOT_FOUND, "not found\n")
        name, mime = _FILES[path]
        body = _asset(name)
        headers = Headers([("Content-Type", mime), ("Content-Length", str(len(body))),
                           ("Cache-Control", "no-store"), ("X-Content-Type-Options", "nosniff")])  # fmt: skip
        return Response(200, "OK", headers, body)

    def _handle(self, connection) -> None:
        connection.send(json.dumps(self.hello))
        with self._lock:
            self._clients.add(connection)
        try:
            for _ in connection:  # the page sends nothing; wait until it goes away
                pass
        except Exception:  # a browser tab closing is not an error
            pass
        finally:
            with self._lock:
                self._clients.discard(connection)

    def _sender(self) -> None:
        while True:
            msg = self._queue.get()
            if msg is None:
                return
            with self._lock:
                clients = list(self._clients)
            for c in clients:
                try:
                    c.send(msg)
                except Exception:
                    with self._lock:
                        self._clients.discard(c)

    def _put(self, obj: dict[str, Any], *, droppable: bool = False) -> None:
        msg = json.dumps(obj)
        try:
            self._queue.put_nowait(msg)
        except queue.Full:
            if not droppable:
                self._queue.put(msg, timeout=1.0)

    @property
    def n_clients(self) -> int:
        with self._lock:
            return len(self._clients)

    # -- Sink -------------------------------------------------------------------------------------------
    def tick(self, t: float, position: np.ndarray, velocity: np.ndarray) -> None:
        self._n += 1
        if self._n % self._every:
            return
        self._put({"type": "hand", "t": round(t, 4), "x": round(float(position[0]), 6), "y": round(float(position[1]), 6),
                   "vx": round(float(velocity[0]), 5), "vy": round(float(velocity[1]), 5)}, droppable=True)  # fmt: skip

    def beat(self, event) -> None:
        self._put({"type": "beat", "n": int(event.index), "beat_in_bar": int(event.beat_in_bar),
                   "t": round(float(event.time), 4), "bpm": round(float(event.bpm), 2)})  # fmt: skip

    def tempo(self, bpm: float) -> None:
        self._put({"type": "tempo", "bpm": round(float(bpm), 2)})

    def state(self, name: str) -> None:
        self._put({"type": "state", "name": name})

    def close(self) -> None:
        self._put({"type": "end"})
        self._queue.put(None)
        self._send_thread.join(timeout=2.0)
        self._server.shutdown()
        self._serve_thread.join(timeout=2.0)
