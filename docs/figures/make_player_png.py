"""Make ``docs/figures/player.png`` (and ``player-phone.png``): the web player in headless Chromium.

Run from the repository root: ``.venv/bin/python docs/figures/make_player_png.py [--keep DIR]``.
The page plays ictus's synthesised demo music conducted with the five simulated models' patterns
(each turned into a GeneralisedGesture), exactly as ``ictus conduct --html`` would write it.
Needs Debian's ``/usr/bin/chromium`` (never ``playwright install``).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
import soundfile as sf
from scipy.interpolate import splrep

from ictus.conduct import conduct
from ictus.data import CHANNELS_2D
from ictus.learn.gesture import GeneralisedGesture
from ictus.music.synth import synthesise_demo
from ictus.render.player import write_player
from ictus.simulate.models import get_model

FIGURES = Path(__file__).resolve().parent
ARGS = [
    "--autoplay-policy=no-user-gesture-required",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
    "--force-color-profile=srgb",
]


def model_gesture(number: int, *, period: float = 2.0, scale: float = 1.0) -> GeneralisedGesture:
    """The simulated model's pattern as a periodic cubic B-spline gesture of one ``period``-second bar."""
    model = get_model(number)
    n = 64
    t = np.linspace(0.0, period, n + 1)
    pos = model.position(t / period)[:, :2] * scale
    pos[-1] = pos[0]
    knots, cx, _ = splrep(t, pos[:, 0], k=3, per=True)
    _, cy, _ = splrep(t, pos[:, 1], k=3, per=True, t=knots[4:-4])  # same knots for both axes
    n_coef = knots.size - 4
    zeros = np.zeros(n_coef)  # no fitted velocity channels: velocity_source="derivative" differentiates
    coefs = np.column_stack([cx[:n_coef], cy[:n_coef], zeros, zeros])
    return GeneralisedGesture(
        knots=knots,
        coefs=coefs,
        period=period,
        channels=CHANNELS_2D,
        meter=4,
        keypoint_times=np.arange(4) * period / 4,
        method="simulated-model",
        metadata={"model": number},
    )


def build(folder: Path) -> Path:
    music = synthesise_demo(duration=24.0, random_state=0)
    folder.mkdir(parents=True, exist_ok=True)
    wav = folder / "demo_music.wav"
    sf.write(wav, music.y, music.sr)
    performances = [conduct(wav, model_gesture(k), beats=music.beats) for k in (1, 2, 3, 4, 5)]
    return write_player(folder / "player", performances, audio_path=wav, title="ictus — demo music")


def shoot(index: Path) -> None:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path="/usr/bin/chromium", args=ARGS)
        for name, ctx in (
            ("player.png", {"viewport": {"width": 1280, "height": 760}, "device_scale_factor": 1}),
            (
                "player-phone.png",
                {"viewport": {"width": 390, "height": 844}, "device_scale_factor": 1, "is_mobile": True},
            ),
        ):
            context = browser.new_context(color_scheme="light", **ctx)
            page = context.new_page()
            page.goto(index.as_uri())
            page.wait_for_function(
                "window.ictusTest && ictusTest.ready() && document.getElementById('audio').readyState >= 2"
            )
            # stop just after a beat 3 in the middle of the piece: the flash shows, the trail comes from beat 2
            t = page.evaluate(
                """() => { const b = window.ICTUS_DATA[0].beats;
                   let i = b.t.length >> 1; while (b.beat_in_bar[i] !== 3) i++;
                   return b.t[i] + 0.08; }"""
            )
            page.evaluate(
                """async (t) => { const a = document.getElementById('audio');
                   const s = new Promise(r => a.addEventListener('seeked', r, {once: true}));
                   a.currentTime = t; await s; await ictusTest.nextFrame(); }""",
                t,
            )
            page.screenshot(path=str(FIGURES / name))
            context.close()
        browser.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--keep", type=Path, help="write the player folder here instead of a temporary one")
    args = parser.parse_args()
    if args.keep:
        shoot(build(args.keep))
    else:
        with tempfile.TemporaryDirectory() as tmp:
            shoot(build(Path(tmp)))
    print(f"wrote {FIGURES / 'player.png'} and {FIGURES / 'player-phone.png'}")


if __name__ == "__main__":
    main()
