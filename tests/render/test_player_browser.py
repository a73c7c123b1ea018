"""The web player in a real headless Chromium (Debian's ``chromium`` driven by playwright), from file:// and http.

What is checked is what the page drew: the test hook reads the hand's pixel position back through the
page's inverse transform, and it must match the trajectory JSON interpolated at the audio time of that frame.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from _player_data import accelerating_beats, conduct, four_beat_gesture, write_wav

from ictus.render.player import performance_json, write_player
from ictus.render.serve import PlayerServer

pytestmark = [pytest.mark.browser, pytest.mark.slow]

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--autoplay-policy=no-user-gesture-required",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
]
ARTIFACTS = Path(__file__).resolve().parents[2] / "out" / "test-artifacts" / "player"
TOL_M = 1e-5  # metres: the drawn hand against the JSON (both from the same 6-decimal numbers)
MODELS = ("model 1", "model 2 (mirror)")

SEEK_AND_DRAW = """async (t) => {
  const a = document.getElementById('audio');
  if (Math.abs(a.currentTime - t) > 1e-9) {
    const seeked = new Promise(r => a.addEventListener('seeked', r, {once: true}));
    a.currentTime = t;
    await seeked;
  }
  await window.ictusTest.nextFrame();
  return {hand: ictusTest.handPosition(), drawn: ictusTest.drawnTime(), ct: a.currentTime, paused: a.paused};
}"""

PLAY_AND_SAMPLE = """async ([start, seconds]) => {
  const a = document.getElementById('audio');
  const seeked = new Promise(r => a.addEventListener('seeked', r, {once: true}));
  a.currentTime = start; await seeked;
  await a.play();
  await new Promise(r => setTimeout(r, 150));
  const c0 = a.currentTime, w0 = performance.now(), samples = [];
  while (performance.now() - w0 < 1000 * seconds) {
    await ictusTest.nextFrame();
    samples.push({hand: ictusTest.handPosition(), drawn: ictusTest.drawnTime(), fw: ictusTest.drawnWall(),
                  ct: a.currentTime, w: performance.now()});
    await new Promise(r => setTimeout(r, 80));
  }
  const c1 = a.currentTime, w1 = performance.now();
  a.pause();
  return {ratio: (c1 - c0) / ((w1 - w0) / 1000), advanced: c1 - c0, samples, rate: a.playbackRate};
}"""


# -- fixtures ---------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def player_dir(tmp_path_factory):
    base = tmp_path_factory.mktemp("player")
    beats = accelerating_beats()
    wav = write_wav(base / "song.wav", beats)
    docs = []
    for name, gesture in zip(
        MODELS, (four_beat_gesture(), four_beat_gesture(scale=0.8, mirror=True)), strict=True
    ):
        docs.append(performance_json(conduct(gesture, beats), model=name, gesture=gesture))
    write_player(base / "player", docs, audio_path=wav, title="ictus test player")
    return base / "player"


@pytest.fixture(scope="module")
def data(player_dir):
    out = {}
    for path in sorted(player_dir.glob("trajectory-*.json")):
        doc = json.loads(path.read_text(encoding="utf-8"))
        out[doc["model"]] = doc
    assert tuple(out) == MODELS
    return out


@pytest.fixture(scope="module")
def server(player_dir):
    srv = PlayerServer(player_dir, port=0)
    srv.start_background()
    yield srv
    srv.stop()


@pytest.fixture(scope="module")
def browser():
    if not CHROMIUM.exists():
        pytest.skip(f"{CHROMIUM} not installed (apt-get install chromium); browser tests need it")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture(params=["file", "http"])
def url(request, player_dir, server):
    return (player_dir / "index.html").as_uri() if request.param == "file" else server.url


@pytest.fixture
def http_url(server):
    return server.url


class Page:
    """A loaded player page with its console errors collected."""

    def __init__(self, browser, url, *, wait_audio=True, **context):
        self.context = browser.new_context(**context)
        self.page = self.context.new_page()
        self.errors: list[str] = []
        self.responses: list[tuple[str, int]] = []
        self.requests: list[str] = []
        self.page.on("request", lambda r: self.requests.append(r.url))
        self.page.on("response", lambda r: self.responses.append((r.url, r.status)))
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.on("requestfailed", lambda r: self.errors.append(f"request failed: {r.url}"))
        self.page.goto(url)
        ready = "window.ictusTest && window.ictusTest.ready()"
        if wait_audio:
            ready += " && document.getElementById('audio').readyState >= 2"
        self.page.wait_for_function(ready, timeout=10_000)

    def js(self, script, arg=None):
        return self.page.evaluate(script, arg)

    def seek_and_draw(self, t):
        return self.js(SEEK_AND_DRAW, t)

    def close(self):
        self.context.close()


@pytest.fixture
def open_page(browser):
    pages = []

    def _open(url, **context):
        context.setdefault("viewport", {"width": 1280, "height": 800})
        pages.append(Page(browser, url, **context))
        return pages[-1]

    yield _open
    for p in pages:
        p.close()


def expected_hand(doc, t):
    ts, pos = np.array(doc["t"]), np.array(doc["position"])
    return np.array([np.interp(t, ts, pos[:, 0]), np.interp(t, ts, pos[:, 1])])


def assert_hand_matches(doc, sample):
    drawn = np.array([sample["hand"]["x"], sample["hand"]["y"]])
    np.testing.assert_allclose(drawn, expected_hand(doc, sample["drawn"]), atol=TOL_M)


def screenshot(page, name):
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.page.screenshot(path=str(ARTIFACTS / f"{name}.png"))


# -- tests --------------------------------------------------------------------------------------------------------
def test_loads_without_console_errors(open_page, url, request):
    p = open_page(url)
    assert p.js("ictusTest.models()") == list(MODELS)
    assert p.js("ictusTest.model()") == MODELS[0]
    assert p.js("document.getElementById('model-box').hidden") is False
    p.seek_and_draw(2.3)
    screenshot(p, f"desktop-{request.node.callspec.params['url']}")
    assert p.js("ictusTest.frames()") > 0
    assert p.errors == []
    base = url.rsplit("/", 1)[0] + "/"
    assert p.requests and all(r.startswith(base) or r.startswith("data:") for r in p.requests), p.requests
    assert {Path(r).name for r in p.requests} >= {
        "player.js",
        "player.css",
        "audio.wav",
        "trajectory-model-1.js",
        "trajectory-model-2-mirror.js",
    }


def test_audio_seeks_through_range_requests(open_page, http_url):
    p = open_page(http_url)
    p.seek_and_draw(5.5)
    p.js("document.getElementById('audio').play()")
    p.page.wait_for_function("document.getElementById('audio').currentTime > 5.6", timeout=5000)
    p.js("document.getElementById('audio').pause()")
    audio = [status for u, status in p.responses if u.endswith("/audio.wav")]
    assert 206 in audio and all(s in (200, 206) for s in audio), audio
    assert p.errors == []


def test_a_missing_audio_file_is_reported_on_the_page(open_page, player_dir, tmp_path, data):
    import shutil

    broken = tmp_path / "player"
    shutil.copytree(player_dir, broken)
    (broken / "audio.wav").unlink()
    p = open_page((broken / "index.html").as_uri(), wait_audio=False)
    p.page.wait_for_function(
        "document.getElementById('status').textContent.includes('cannot load the audio')", timeout=5000
    )
    s = p.js("ictusTest.nextFrame().then(() => ictusTest.handPosition())")
    np.testing.assert_allclose([s["x"], s["y"]], expected_hand(data[MODELS[0]], 0.0), atol=TOL_M)
    assert p.js("document.getElementById('duration').textContent") == "0:07.0"  # from the data (6.99 s)


@pytest.mark.parametrize("times", [(0.0, 0.3, 1.0, 2.25, 3.71, 5.555, 6.9)])
def test_drawn_hand_matches_the_trajectory_at_audio_times(open_page, url, data, times):
    p = open_page(url)
    drawn = []
    for t in times:
        s = p.seek_and_draw(t)
        assert s["paused"] and s["drawn"] == pytest.approx(s["ct"], abs=1e-9)
        assert s["ct"] == pytest.approx(t, abs=1e-3)
        assert_hand_matches(data[MODELS[0]], s)
        drawn.append((s["hand"]["x"], s["hand"]["y"]))
    assert len({(round(x, 4), round(y, 4)) for x, y in drawn}) == len(times)  # the hand really moves
    assert p.errors == []


@pytest.mark.parametrize("rate", [1.0, 1.5])
def test_playing_advances_time_and_keeps_the_hand_in_sync(open_page, url, data, rate):
    p = open_page(url)
    p.js(f"document.getElementById('speed').value = '{rate}'")
    p.js("document.getElementById('speed').dispatchEvent(new Event('input'))")
    assert p.js("document.getElementById('speed-out').textContent") == f"{rate:.2f}×"
    res = p.js(PLAY_AND_SAMPLE, [1.0, 1.5])
    assert res["rate"] == rate
    assert len(res["samples"]) >= 4
    # audio time against wall time, as the slope over every sample: one late frame at either end does not bias it
    slope = np.polyfit([s["w"] / 1000 for s in res["samples"]], [s["ct"] for s in res["samples"]], 1)[0]
    assert slope == pytest.approx(rate, rel=0.15), (slope, res["ratio"])
    for s in res["samples"]:
        assert_hand_matches(data[MODELS[0]], s)
        # the frame used the audio clock of its moment: what the clock read later is the frame's time plus what
        # played between the frame and the read (a loaded machine can delay the read, not the frame's own time)
        played_since = rate * (s["w"] - s["fw"]) / 1000
        assert 0 <= s["ct"] - s["drawn"] < 0.1 * rate + played_since
    drawn = [s["drawn"] for s in res["samples"]]
    assert (np.diff(drawn) > 0).all()
    assert p.errors == []


def test_clicking_the_progress_bar_seeks(open_page, http_url, data):
    p = open_page(http_url)
    box = p.page.locator("#progress").bounding_box()
    duration = p.js("document.getElementById('audio').duration")
    for frac in (0.25, 0.8, 0.5):
        x = box["x"] + 8 + frac * (box["width"] - 16)  # the bar is inset by 8 px on each side
        p.page.mouse.click(x, box["y"] + box["height"] / 2)
        p.page.wait_for_function("!document.getElementById('audio').seeking")
        s = p.seek_and_draw(p.js("document.getElementById('audio').currentTime"))
        assert s["ct"] == pytest.approx(frac * duration, abs=0.02 * duration)
        assert_hand_matches(data[MODELS[0]], s)
    assert float(p.page.get_attribute("#progress", "aria-valuenow")) == pytest.approx(0.5 * duration, abs=0.2)
    assert p.errors == []


def test_keyboard_space_arrows_and_speed(open_page, http_url, data):
    p = open_page(http_url)
    audio = "document.getElementById('audio')"
    p.page.keyboard.press("Space")
    p.page.wait_for_function(f"!{audio}.paused && {audio}.currentTime > 0.2", timeout=5000)
    p.page.keyboard.press("Space")
    assert p.js(f"{audio}.paused") is True
    p.seek_and_draw(1.0)
    p.page.keyboard.press("ArrowRight")
    assert p.seek_and_draw(p.js(f"{audio}.currentTime"))["ct"] == pytest.approx(6.0, abs=1e-3)
    p.page.keyboard.press("ArrowLeft")
    assert p.js(f"{audio}.currentTime") == pytest.approx(1.0, abs=1e-3)
    p.seek_and_draw(1.0)
    before = p.js("ictusTest.beat()")["index"]
    p.page.keyboard.press("Shift+ArrowRight")  # to the next beat
    s = p.seek_and_draw(p.js(f"{audio}.currentTime"))
    assert s["ct"] == pytest.approx(data[MODELS[0]]["beats"]["t"][before + 1], abs=1e-3)
    assert p.js("ictusTest.beat()") == {
        "index": before + 1,
        "beatInBar": (before + 1) % 4 + 1,
        "flashing": True,
    }
    for _ in range(3):
        p.page.keyboard.press("]")
    assert p.js(f"{audio}.playbackRate") == pytest.approx(1.15)
    for _ in range(20):
        p.page.keyboard.press("[")
    assert p.js(f"{audio}.playbackRate") == pytest.approx(0.5)  # clamped at 0.5×
    p.page.focus("#play")
    p.page.keyboard.press("Space")  # on the focused button: toggles once, not twice
    p.page.wait_for_timeout(200)
    assert p.js(f"{audio}.paused") is False
    p.page.keyboard.press("Space")
    assert p.errors == []


def test_model_switcher_switches(open_page, url, data):
    p = open_page(url)
    s1 = p.seek_and_draw(3.2)
    assert_hand_matches(data[MODELS[0]], s1)
    p.page.select_option("#model", label=MODELS[1])
    s2 = p.seek_and_draw(3.2)
    assert p.js("ictusTest.model()") == MODELS[1]
    assert_hand_matches(data[MODELS[1]], s2)
    assert abs(s2["hand"]["x"] - s1["hand"]["x"]) > 1e-3  # really another trajectory
    p.page.locator("body").press("m")  # M cycles back to the first model
    assert p.js("ictusTest.model()") == MODELS[0]
    assert p.errors == []


def test_the_pattern_in_use_is_shown_per_meter_section(open_page, tmp_path_factory):
    base = tmp_path_factory.mktemp("patterns")
    beats = accelerating_beats()
    wav = write_wav(base / "song.wav", beats)
    gesture = four_beat_gesture()
    triangle = [[0.0, 0.2], [0.17, -0.1], [-0.17, -0.1]]
    sections = [
        {"start_s": 0.0, "time_signature": "4/4", "model": "four", "goal_points": gesture.position(gesture.goal_times)},
        {"start_s": 3.0, "time_signature": "3/4", "model": "three", "outline": triangle + triangle[:1],
         "goal_points": triangle},
    ]  # fmt: skip
    doc = performance_json(conduct(gesture, beats), model="m", gesture=gesture, patterns=sections)
    write_player(base / "player", [doc], audio_path=wav, title="two meters")
    p = open_page((base / "player" / "index.html").as_uri())
    p.seek_and_draw(1.0)
    assert p.js("ictusTest.pattern()") == {"label": "4/4", "goals": 4}
    assert p.js("document.getElementById('counter').children.length") == 4
    assert "4/4" in p.js("document.getElementById('status').textContent")
    p.seek_and_draw(4.0)
    assert p.js("ictusTest.pattern()") == {"label": "3/4", "goals": 3}
    assert p.js("document.getElementById('counter').children.length") == 3
    assert "3/4" in p.js("document.getElementById('status').textContent")
    screenshot(p, "two-patterns")
    assert p.errors == []


def test_loop_a_bar(open_page, http_url, data):
    p = open_page(http_url)
    beats = data[MODELS[0]]["beats"]
    downbeats = [t for t, b in zip(beats["t"], beats["beat_in_bar"], strict=True) if b == 1]
    p.seek_and_draw(2.5)
    p.page.click("#loop")
    loop = p.js("ictusTest.loop()")
    k = max(i for i, t in enumerate(downbeats) if t <= 2.5)
    assert loop == {"start": pytest.approx(downbeats[k]), "end": pytest.approx(downbeats[k + 1])}
    assert p.page.get_attribute("#loop", "aria-pressed") == "true"
    p.seek_and_draw(loop["end"] - 0.1)
    p.js("document.getElementById('audio').play()")
    p.page.wait_for_timeout(500)
    t = p.js("document.getElementById('audio').currentTime")
    assert loop["start"] <= t < loop["start"] + 0.6  # wrapped back to the start of the bar
    p.js("document.getElementById('audio').pause()")
    p.page.keyboard.press("l")
    assert p.js("ictusTest.loop()") is None
    assert p.errors == []


def test_phone_viewport_has_no_horizontal_overflow(open_page, url, request, data):
    p = open_page(
        url, viewport={"width": 390, "height": 844}, device_scale_factor=2, is_mobile=True, has_touch=True
    )
    s = p.seek_and_draw(2.3)
    assert_hand_matches(data[MODELS[0]], s)
    assert p.js("document.documentElement.scrollWidth <= window.innerWidth")
    width = p.js("document.getElementById('gesture').getBoundingClientRect().width")
    assert 300 <= width <= 390
    assert p.page.locator("#play").is_visible() and p.page.locator("#progress").is_visible()
    screenshot(p, f"phone-{request.node.callspec.params['url']}")
    assert p.errors == []


def test_the_demo_page_plays_and_the_hand_follows_its_trajectory(open_page, tmp_path_factory):
    """What `make demo` writes: the player of the five learned models on the synthesised music."""
    from ictus.conduct.demo import run_demo

    out = tmp_path_factory.mktemp("demo")
    run_demo(out, n_bars=6, music_seconds=20.0, video=False, html=True)
    player = out / "music" / "player"
    docs = {}
    for path in sorted(player.glob("trajectory-*.json")):
        doc = json.loads(path.read_text(encoding="utf-8"))
        docs[doc["model"]] = doc
    assert len(docs) == 5
    p = open_page((player / "index.html").as_uri())
    assert p.js("ictusTest.models()") == list(docs)
    for t in (1.0, 7.3, 15.9):
        assert_hand_matches(docs[p.js("ictusTest.model()")], p.seek_and_draw(t))
    result = p.js(PLAY_AND_SAMPLE, [3.0, 1.0])
    assert result["advanced"] > 0.5
    for sample in result["samples"]:
        assert_hand_matches(docs[p.js("ictusTest.model()")], sample)
    screenshot(p, "demo")
    assert p.errors == []
