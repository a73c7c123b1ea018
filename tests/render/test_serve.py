"""`ictus serve`: loopback only, files inside the folder only, MIME types, Range requests (bounded, no browser)."""

from __future__ import annotations

import http.client
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ictus.errors import ParameterError
from ictus.render.serve import PlayerServer, content_type, parse_range, resolve_request_path

AUDIO = bytes(range(256)) * 40  # 10240 bytes


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    base = tmp_path_factory.mktemp("serve")
    root = base / "player"
    (root / "sub").mkdir(parents=True)
    (root / "index.html").write_text("<!doctype html><title>t</title>", encoding="utf-8")
    (root / "player.js").write_text("1;", encoding="utf-8")
    (root / "player.css").write_text("a{}", encoding="utf-8")
    (root / "trajectory-model-1.json").write_text("{}", encoding="utf-8")
    (root / "audio.wav").write_bytes(AUDIO)
    (root / "sub" / "note.txt").write_text("inside", encoding="utf-8")
    (root / ".secret").write_text("hidden", encoding="utf-8")
    (base / "outside.txt").write_text("SECRET OUTSIDE", encoding="utf-8")
    (root / "link-out.txt").symlink_to(base / "outside.txt")
    (root / "link-dir").symlink_to(base)
    (root / "link-in.txt").symlink_to(root / "sub" / "note.txt")
    return root


@pytest.fixture(scope="module")
def server(site):
    srv = PlayerServer(site, port=0)
    srv.start_background()
    yield srv
    srv.stop()


def _get(server, path, *, method="GET", headers=None):
    conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=5)
    try:
        conn.request(method, path, headers={"Host": f"127.0.0.1:{server.port}", **(headers or {})})
        resp = conn.getresponse()
        return resp.status, dict(resp.getheaders()), resp.read()
    finally:
        conn.close()


def test_binds_to_loopback_only(server):
    assert server.server_address[0] == "127.0.0.1"
    assert server.url == f"http://127.0.0.1:{server.port}/" and server.port > 0


@pytest.mark.parametrize(
    ("path", "mime", "body"),
    [
        ("/", "text/html; charset=utf-8", b"<!doctype html><title>t</title>"),
        ("/index.html", "text/html; charset=utf-8", None),
        ("/player.js", "text/javascript; charset=utf-8", b"1;"),
        ("/player.css", "text/css; charset=utf-8", b"a{}"),
        ("/trajectory-model-1.json", "application/json", b"{}"),
        ("/audio.wav", "audio/wav", AUDIO),
        ("/sub/note.txt", "text/plain; charset=utf-8", b"inside"),
        ("/sub/../sub/./note.txt", "text/plain; charset=utf-8", None),
        ("/sub/note.txt?x=1#frag", "text/plain; charset=utf-8", None),
        ("/link-in.txt", "text/plain; charset=utf-8", b"inside"),
    ],
)
def test_serves_files_inside_with_their_mime_type(server, path, mime, body):
    status, headers, data = _get(server, path)
    if path.startswith("/sub/.."):
        assert status == 404  # any ".." segment is refused, even one that would stay inside
        return
    assert status == 200
    assert headers["Content-Type"] == mime
    assert headers["Accept-Ranges"] == "bytes" and headers["X-Content-Type-Options"] == "nosniff"
    assert int(headers["Content-Length"]) == len(data)
    if body is not None:
        assert data == body


@pytest.mark.parametrize(
    "path",
    [
        "/../outside.txt",
        "/..",
        "/%2e%2e/outside.txt",
        "/%2E%2E%2Foutside.txt",
        "/sub/%2e%2e/%2e%2e/outside.txt",
        "/%252e%252e/outside.txt",
        "/..%5coutside.txt",
        "/..\\outside.txt",
        "//etc/passwd",
        "/%2Fetc%2Fpasswd",
        "/etc/passwd",
        "/link-out.txt",
        "/link-dir/outside.txt",
        "/.secret",
        "/sub/%00note.txt",
        "/%ff%fe",
        "/missing.html",
        "/sub/",
        "http://example.com/../outside.txt",
    ],
)
def test_refuses_paths_outside_the_folder(server, path):
    status, _, data = _get(server, path)
    assert status == 404
    assert b"SECRET" not in data


def test_refuses_other_hosts_and_methods(server):
    status, _, _ = _get(server, "/", headers={"Host": "evil.example:80"})
    assert status == 421  # DNS rebinding: a page on another name cannot read the folder
    status, headers, _ = _get(server, "/index.html", method="POST")
    assert status == 405 and headers["Allow"] == "GET, HEAD"


def test_head_sends_headers_without_body(server):
    status, headers, data = _get(server, "/audio.wav", method="HEAD")
    assert status == 200 and int(headers["Content-Length"]) == len(AUDIO) and data == b""


@pytest.mark.parametrize(
    ("header", "first", "last"),
    [
        ("bytes=10-19", 10, 19),
        ("bytes=10240-", None, None),
        ("bytes=10000-", 10000, 10239),
        ("bytes=-16", 10224, 10239),
        ("bytes=100-999999", 100, 10239),
        ("bytes=0-0", 0, 0),
    ],
)
def test_range_requests_let_the_audio_seek(server, header, first, last):
    status, headers, data = _get(server, "/audio.wav", headers={"Range": header})
    if first is None:
        assert status == 416 and headers["Content-Range"] == f"bytes */{len(AUDIO)}"
        return
    assert status == 206
    assert headers["Content-Range"] == f"bytes {first}-{last}/{len(AUDIO)}"
    assert data == AUDIO[first : last + 1]


@pytest.mark.parametrize(
    ("header", "expected"),
    [
        (None, None),
        ("", None),
        ("bytes=0-99", (0, 99)),
        ("bytes=50-", (50, 99)),
        ("bytes=-10", (90, 99)),
        ("bytes=-500", (0, 99)),
        ("bytes=90-200", (90, 99)),
        ("bytes=0-1,5-6", None),  # several ranges: the whole file
        ("items=0-1", None),
        ("bytes=-", None),
    ],
)
def test_parse_range(header, expected):
    assert parse_range(header, 100) == expected


@pytest.mark.parametrize("header", ["bytes=100-", "bytes=20-10", "bytes=-0"])
def test_parse_range_unsatisfiable(header):
    with pytest.raises(ValueError, match="range"):
        parse_range(header, 100)


def test_resolve_request_path_maps_folders_to_their_index(site):
    root = site.resolve()
    assert resolve_request_path(root, "/") == root / "index.html"
    assert resolve_request_path(root, "/sub") is None  # no index.html there, and no listings


@pytest.mark.parametrize(
    ("name", "mime"),
    [
        ("a.mp3", "audio/mpeg"),
        ("a.OGG", "audio/ogg"),
        ("a.flac", "audio/flac"),
        ("a.bin", "application/octet-stream"),
    ],
)
def test_content_type(name, mime):
    assert content_type(name) == mime


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"directory": "/no/such/folder"}, "is not a folder"),
        ({"port": -1}, "port must be"),
        ({"port": True}, "port must be"),
    ],
)
def test_server_refuses_bad_arguments(site, kwargs, match):
    args = {"directory": site, **kwargs}
    with pytest.raises(ParameterError, match=match):
        PlayerServer(args.pop("directory"), **args)


def test_busy_port_is_a_clear_error(server, site):
    with pytest.raises(ParameterError, match=f"cannot listen on 127.0.0.1:{server.port}"):
        PlayerServer(site, port=server.port)


def _start_serve(site) -> subprocess.Popen:
    """``ictus serve SITE --port 0`` in a real process (its output unbuffered, read by the test)."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    cmd = [sys.executable, "-c", "from ictus.cli.main import run; run()", "serve", str(site), "--port", "0"]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def _serving_line(proc: subprocess.Popen, site) -> str:
    line = proc.stdout.readline()  # blocks until the socket listens
    assert line.startswith(f"Serving {site} at http://127.0.0.1:"), line + proc.stderr.read()
    return line


def test_ictus_serve_prints_the_url_and_serves(site):
    proc = _start_serve(site)
    try:
        line = _serving_line(proc, site)
        port = int(line.split("http://127.0.0.1:")[1].split("/")[0])
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=5)
        conn.request("GET", "/index.html")
        resp = conn.getresponse()
        assert resp.status == 200 and resp.read().startswith(b"<!doctype html>")
        conn.close()
    finally:
        proc.terminate()
        proc.wait(timeout=10)
        proc.stdout.close()
        proc.stderr.close()
    assert Path(site).is_dir()


@pytest.mark.parametrize("sig, code, name", [("SIGINT", 130, "Ctrl+C"), ("SIGTERM", 143, "SIGTERM")])
def test_ictus_serve_stops_on_ctrl_c_with_exit_130_and_one_line(site, sig, code, name):
    # every command exits 130 on Ctrl+C (143 on SIGTERM) with one line; serve exited 0 with "Stopped."
    import signal

    proc = _start_serve(site)
    try:
        line = _serving_line(proc, site)
        url = line.split(" at ")[1].split()[0]
        os.kill(proc.pid, getattr(signal, sig))
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == code, err
    assert err.splitlines() == [f"error: stopped serving {site} at {url} ({name})"]
    assert out == ""


def _raw(server, request: bytes) -> bytes:
    import socket

    with socket.create_connection(("127.0.0.1", server.port), timeout=5) as sock:
        sock.sendall(request)
        chunks = []
        while chunk := sock.recv(65536):
            chunks.append(chunk)
    return b"".join(chunks)


def test_two_host_headers_are_a_bad_request(server):
    good = f"127.0.0.1:{server.port}".encode()
    for hosts in ([good, b"evil.example"], [good, good]):
        request = b"GET /index.html HTTP/1.1\r\n" + b"".join(b"Host: " + h + b"\r\n" for h in hosts)
        answer = _raw(server, request + b"Connection: close\r\n\r\n")
        assert answer.startswith(b"HTTP/1.1 400"), answer[:40]


def test_many_concurrent_clients_are_all_answered(server):
    from concurrent.futures import ThreadPoolExecutor

    assert server.request_queue_size >= 128
    with ThreadPoolExecutor(max_workers=100) as pool:
        statuses = list(pool.map(lambda _: _get(server, "/audio.wav")[0], range(200)))
    assert statuses == [200] * 200


def test_a_client_that_disconnects_early_leaves_no_traceback(site):
    import socket

    code = (
        "import sys, time\n"
        "from ictus.render.serve import PlayerServer\n"
        f"srv = PlayerServer({str(site)!r}, port=0)\n"
        "srv.start_background()\n"
        "print(srv.port, flush=True)\n"
        "time.sleep(3)\n"
        "srv.stop()\n"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    port = int(proc.stdout.readline())
    for _ in range(20):  # ask for the audio and hang up at once, as a seeking browser does
        with socket.create_connection(("127.0.0.1", port), timeout=5) as sock:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, b"\x01\x00\x00\x00\x00\x00\x00\x00")
            sock.sendall(f"GET /audio.wav HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n\r\n".encode())
    _, err = proc.communicate(timeout=30)
    assert "Traceback" not in err and len(err.splitlines()) <= 20, err
