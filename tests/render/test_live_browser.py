"""The live page in a real headless Chromium: the hand moves and the beat numbers change as the WebSocket
streams a conducting run at real-time pace."""

from __future__ import annotations

import sys
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest
import soundfile as sf
from test_player_browser import CHROMIUM, CHROMIUM_ARGS

from click_audio import clicks

pytestmark = [pytest.mark.browser, pytest.mark.slow]


def _clicks(path, seconds=9.0, bpm=120.0, sr=22050):
    sf.write(path, clicks(bpm, seconds, sr=sr)[0], sr)


def test_live_page_shows_the_hand_moving_and_beats_changing(tmp_path):
    if not CHROMIUM.exists():
        pytest.skip(f"{CHROMIUM} not installed (apt-get install chromium); browser tests need it")
    from playwright.sync_api import sync_playwright

    from ictus.cli.live import _hello
    from ictus.conduct.live import LiveConductor
    from ictus.conduct.live_run import FileSource, LiveSession
    from ictus.render.live_server import LivePageSink

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "conduct"))
    from test_adapt import make_gesture

    _clicks(tmp_path / "clicks.wav")
    gesture = make_gesture()
    page_sink = LivePageSink(_hello(gesture, "clicks.wav"), port=0, rate=100.0)
    # the page is served on loopback only, and refuses a foreign Host
    req = urllib.request.Request(page_sink.url, headers={"Host": "evil.example:80"})
    with pytest.raises(urllib.error.HTTPError) as err:
        urllib.request.urlopen(req, timeout=5)
    assert err.value.code == 421
    err.value.close()  # an HTTPError holds the response's socket: close it here, not at a later test's gc
    session = LiveSession(
        LiveConductor(gesture, sr=22050, rate=100.0, sinks=[page_sink]), FileSource(tmp_path / "clicks.wav")
    )
    started = threading.Event()

    def conduct():
        started.wait(20)
        try:
            session.run()
        finally:
            session.stop()

    worker = threading.Thread(target=conduct, daemon=True)
    worker.start()
    errors: list[str] = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        page = browser.new_page()
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(page_sink.url)
        page.wait_for_function("window.ictusLive && window.ictusLive.ready()", timeout=10_000)
        started.set()
        page.wait_for_function("ictusLive.beats() >= 2", timeout=15_000)
        samples = []
        t_end = time.monotonic() + 3.0
        while time.monotonic() < t_end:
            samples.append(
                page.evaluate(
                    "({hand: ictusLive.handPosition(), beat: ictusLive.beat(), counter: ictusLive.counterText(), n: ictusLive.beats()})"
                )
            )
            time.sleep(0.1)
        page.wait_for_function("ictusLive.ended()", timeout=20_000)
        page.screenshot(path=str(tmp_path / "live.png"))
        browser.close()
    worker.join(10)
    xs = np.array([[s["hand"]["x"], s["hand"]["y"]] for s in samples])
    assert np.isfinite(xs).all() and np.ptp(xs, axis=0).max() > 0.05  # the drawn hand moved (m)
    assert len({tuple(np.round(p, 4)) for p in xs}) > 10
    assert samples[-1]["n"] > samples[0]["n"]  # beats kept coming
    assert len({s["counter"] for s in samples}) >= 3  # the highlighted beat number changed
    assert {s["beat"]["beat_in_bar"] for s in samples} <= {1, 2, 3, 4}
    assert not errors, errors
