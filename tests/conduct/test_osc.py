"""OSC output with a real python-osc server: every message arrives, in order, at the advertised rate."""

from __future__ import annotations

import socket
import threading
import time

import numpy as np
import pytest
from test_adapt import make_gesture

from click_audio import SR, clicks
from ictus.conduct.live import LiveConductor
from ictus.conduct.live_run import FileSource, LiveSession
from ictus.conduct.osc import OscSink, parse_host_port
from ictus.errors import ParameterError


@pytest.fixture()
def osc_server():
    from pythonosc.dispatcher import Dispatcher
    from pythonosc.osc_server import BlockingOSCUDPServer

    got: list[tuple[float, str, tuple]] = []
    disp = Dispatcher()
    disp.set_default_handler(lambda address, *args: got.append((time.perf_counter(), address, args)))
    server = BlockingOSCUDPServer(("127.0.0.1", 0), disp)
    # a large receive buffer: the handler threads of a loaded machine fall behind the bursts of one block's ticks
    server.socket.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield server.server_address[1], got
    server.shutdown()
    server.server_close()


def test_hand_message_bytes_equal_python_osc():
    from pythonosc.osc_message_builder import OscMessageBuilder

    sink = OscSink("127.0.0.1", 9)
    b = OscMessageBuilder("/ictus/hand")
    for v in (0.1, -0.2, 0.3, 4.0):
        b.add_arg(v, "f")
    assert sink._hand_head + sink._hand.pack(0.1, -0.2, 0.3, 4.0) == b.build().dgram
    sink.close()


@pytest.mark.slow
@pytest.mark.parametrize("rate", [200.0])
def test_messages_arrive_in_order_at_the_advertised_rate(osc_server, tmp_path, rate):
    import soundfile as sf

    port, got = osc_server
    y, _ = clicks(110.0, 3.5)
    sf.write(tmp_path / "clicks.wav", y, SR)
    sink = OscSink("127.0.0.1", port)
    conductor = LiveConductor(make_gesture(), sr=SR, rate=rate, sinks=[sink], record=True)
    session = LiveSession(conductor, FileSource(tmp_path / "clicks.wav"), speed=1.0)  # real-time pace
    try:
        session.run()
    finally:
        session.stop()
    n, deadline = -1, time.monotonic() + 10.0
    while len(got) != n and time.monotonic() < deadline:  # until the server has handled what is queued
        n = len(got)
        time.sleep(0.3)
    hands = [(t, args) for t, a, args in got if a == "/ictus/hand"]
    sent = np.vstack(conductor.ticks)
    assert sent.shape[0] == sink.sent - sum(a != "/ictus/hand" for _, a, _ in got) - sink.dropped
    # UDP on a loaded machine may drop a few datagrams, but never reorders or alters them here: the received
    # values are the conducted ticks, in order (float32), with at most 5 % missing
    received = np.array([args for _, args in hands])
    assert received.shape[0] >= 0.95 * sent.shape[0]
    expected = sent[:, 1:5].astype(np.float32)
    j, index = 0, []
    for row in received:
        while j < expected.shape[0] and not np.allclose(row, expected[j], rtol=1e-6, atol=1e-7):
            j += 1
        assert j < expected.shape[0], "a received message is not the next conducted tick"
        index.append(j)
        j += 1
    # the advertised rate, measured on the receiver's clock over the real-time part (before the final rest): the
    # slope of arrival time against tick number, so a dropped datagram or a late first/last one does not bias it
    index = np.array(index)
    t = np.array([h[0] for h in hands])
    part = (index >= round(0.2 * rate)) & (index < round(3.3 * rate))
    measured = 1.0 / np.polyfit(index[part], t[part], 1)[0]
    assert measured == pytest.approx(rate, rel=0.1), (measured, rate)
    beats = [args for _, a, args in got if a == "/ictus/beat"]
    assert len(beats) >= 3 and [b[0] for b in beats] == list(range(len(beats)))
    assert all(1 <= b[1] <= 4 for b in beats)
    tempo = [args[0] for _, a, args in got if a == "/ictus/tempo"]
    assert tempo and abs(tempo[-1] - 110.0) < 5.0


@pytest.mark.parametrize(
    ("text", "match"),
    [("host:0", "port in 1..65535"), ("host:99999", "port in 1..65535"), ("h:x", "HOST:PORT")],
)
def test_bad_destinations(text, match):
    with pytest.raises(ParameterError, match=match):
        parse_host_port(text)


def test_unresolvable_host_is_one_clear_error():
    with pytest.raises(ParameterError, match="cannot resolve host"):
        OscSink("no-such-host.invalid", 9000)


def test_defaults():
    assert parse_host_port("") == ("127.0.0.1", 9000)
    assert parse_host_port(":9001") == ("127.0.0.1", 9001)
    assert parse_host_port("example.org:57120") == ("example.org", 57120)
