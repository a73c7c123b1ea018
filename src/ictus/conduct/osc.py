"""Open Sound Control output of live conducting (UDP; python-osc), for Pure Data, Max, SuperCollider,
TouchDesigner or a robot bridge.

Address space (all floats 32-bit, big-endian, as OSC 1.0):

=====================================  ==========================================================================
``/ictus/hand x y vx vy``              hand target position (m) and velocity (m/s) at every control tick (``--rate``)
``/ictus/beat n beat_in_bar t``        a beat as the tracker declares it: index (int, from 0), 1 = downbeat (int),
                                       its time in the music (float, s; the predicted instant, ~now)
``/ictus/tempo bpm``                   the tracked tempo (float), whenever it changes by 0.5 BPM or more
``/ictus/next t beat_in_bar``          the predicted next beat (float s, int): where the hand is heading
``/ictus/state name``                  ``"playing"`` or ``"resting"`` (string) when it changes
``/ictus/joints t q1..qn qd1..qdn``    with ``ictus live --robot NAME``: the arm's joint position (rad) and velocity
                                       (rad/s) targets at every control tick (floats; ``t`` in s)
=====================================  ==========================================================================
"""

from __future__ import annotations

import logging
import socket
import struct

import numpy as np

from ictus.errors import DataError, ParameterError

logger = logging.getLogger(__name__)

DEFAULT_HOST, DEFAULT_PORT = "127.0.0.1", 9000
ADDRESSES = ("/ictus/hand", "/ictus/beat", "/ictus/tempo", "/ictus/next", "/ictus/state", "/ictus/joints")


def parse_host_port(text: str, *, option: str = "--osc") -> tuple[str, int]:
    """``"HOST:PORT"`` (or ``":PORT"``, ``"HOST"``) → (host, port), defaults 127.0.0.1 and 9000."""
    text = str(text).strip()
    host, sep, port_text = text.rpartition(":")
    if not sep:
        host, port_text = text, str(DEFAULT_PORT)
    host = host.strip("[]") or DEFAULT_HOST
    if not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
        raise ParameterError(f"{option} must be HOST:PORT with a port in 1..65535, got {text!r}")
    return host, int(port_text)


def _osc_string(s: str) -> bytes:
    b = s.encode("utf-8") + b"\x00"
    return b + b"\x00" * (-len(b) % 4)


class OscSink:
    """Sends the live stream as OSC messages over UDP to ``host:port``.

    The socket is connected at once, so an unknown host or a network without a route fails here, as one
    :class:`~ictus.errors.ParameterError`, before any audio is processed. Nobody listening yet (ICMP port
    unreachable) is not an error: UDP listeners may come and go. Later network failures raise
    :class:`~ictus.errors.DataError` (the CLI then stops cleanly and writes its report).

    Examples
    --------
    >>> sink = OscSink("127.0.0.1", 9000)  # doctest: +SKIP
    >>> sink.tick(0.0, np.zeros(2), np.zeros(2)); sink.close()  # doctest: +SKIP
    """

    def __init__(self, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT) -> None:
        from pythonosc.osc_message_builder import OscMessageBuilder

        self._builder = OscMessageBuilder
        try:
            info = socket.getaddrinfo(host, port, type=socket.SOCK_DGRAM)
        except (socket.gaierror, UnicodeError) as exc:
            raise ParameterError(
                f"--osc: cannot resolve host {host!r} ({exc}); give a reachable HOST:PORT"
            ) from None
        family, _, _, _, address = info[0]
        self._sock = socket.socket(family, socket.SOCK_DGRAM)
        try:
            self._sock.connect(address)
        except OSError as exc:
            self._sock.close()
            raise ParameterError(f"--osc: cannot reach {host}:{port} ({exc.strerror or exc})") from None
        self.host, self.port = host, port
        self._hand_head = _osc_string("/ictus/hand") + _osc_string(",ffff")
        self._hand = struct.Struct(">ffff")
        self.sent = 0
        self.dropped = 0
        self._state = ""

    def _send(self, dgram: bytes) -> None:
        try:
            self._sock.send(dgram)
            self.sent += 1
        except ConnectionRefusedError:
            self.dropped += 1  # nobody listening (yet): fine for UDP
        except OSError as exc:
            raise DataError(f"OSC output to {self.host}:{self.port} failed: {exc.strerror or exc}") from None

    def message(self, address: str, *args) -> bytes:
        """The OSC datagram of ``address`` with ``args`` (int → i, float → f, str → s), via python-osc."""
        b = self._builder(address)
        for a in args:
            b.add_arg(a, "i" if isinstance(a, int | np.integer) else "s" if isinstance(a, str) else "f")
        return b.build().dgram

    def send_message(self, address: str, *args) -> None:
        """Send one OSC message (as :meth:`message` builds it); for streams other than the hand's."""
        self._send(self.message(address, *args))

    def tick(self, t: float, position: np.ndarray, velocity: np.ndarray) -> None:
        # the hand message is packed directly (same bytes as python-osc's builder, 10× faster; tested)
        self._send(self._hand_head + self._hand.pack(position[0], position[1], velocity[0], velocity[1]))

    def beat(self, event) -> None:
        self._send(self.message("/ictus/beat", int(event.index), int(event.beat_in_bar), float(event.time)))

    def tempo(self, bpm: float) -> None:
        self._send(self.message("/ictus/tempo", float(bpm)))

    def next_beat(self, t: float, beat_in_bar: int) -> None:
        self._send(self.message("/ictus/next", float(t), int(beat_in_bar)))

    def state(self, name: str) -> None:
        if name != self._state:
            self._state = name
            self._send(self.message("/ictus/state", name))

    def close(self) -> None:
        self._sock.close()
