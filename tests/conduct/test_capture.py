"""A real capture device: PortAudio (sounddevice) records a PulseAudio null sink's monitor while clicks are
played into that sink; then the sink is removed mid-stream. Skipped, with the reason, where no PulseAudio
server can be started (.ci/run installs pulseaudio; the test starts and stops its own server)."""

from __future__ import annotations

import shutil
import subprocess
import threading
import time

import numpy as np
import pytest
from test_adapt import make_gesture

from click_audio import clicks

pytestmark = pytest.mark.slow


def _pactl(*args: str) -> str:
    return subprocess.run(["pactl", *args], capture_output=True, text=True, timeout=10, check=True).stdout


@pytest.fixture()
def null_sink():
    """A PulseAudio null sink; the server is started for this test only (and stopped after it) when none runs.

    A PulseAudio server left running would become Chromium's audio output and its clock (a null sink's clock
    under load), which the web player's tests do not expect.
    """
    if shutil.which("pactl") is None or shutil.which("pulseaudio") is None:
        pytest.skip("no pulseaudio/pactl: install pulseaudio (as .ci/run does) to test a capture device")
    started = False
    try:
        _pactl("info")
    except (subprocess.CalledProcessError, subprocess.TimeoutExpired):
        subprocess.run(
            ["pulseaudio", "-D", "--exit-idle-time=-1", "--disallow-exit"], capture_output=True, timeout=20
        )
        started = True
        try:
            _pactl("info")
        except (subprocess.CalledProcessError, subprocess.TimeoutExpired):
            pytest.skip("could not start a PulseAudio server for the capture test")
    try:
        try:
            from ictus.conduct.live_run import list_devices

            names = [d["name"] for d in list_devices() if d["inputs"] > 0]
        except Exception as exc:  # sounddevice or PortAudio missing
            pytest.skip(f"no PortAudio capture: {exc}")
        if "pulse" not in names:
            pytest.skip(f"PortAudio has no 'pulse' device (ALSA pulse plugin missing); inputs: {names}")
        module = _pactl("load-module", "module-null-sink", "sink_name=ictus_test_sink").strip()
        _pactl("set-default-sink", "ictus_test_sink")
        _pactl("set-default-source", "ictus_test_sink.monitor")
        yield module
        subprocess.run(["pactl", "unload-module", module], capture_output=True, timeout=10)
    finally:
        if started:
            subprocess.run(["pulseaudio", "--kill"], capture_output=True, timeout=20)


def test_capture_from_a_null_sink_monitor_then_the_device_vanishes(null_sink):
    import sounddevice as sd

    from ictus.conduct.live import LiveConductor
    from ictus.conduct.live_run import DeviceSource, LiveSession

    sr = 44100
    y, _ = clicks(100.0, 5.0, sr=sr)
    source = DeviceSource("pulse", block=512, sample_rate=sr)
    conductor = LiveConductor(make_gesture(), sr=source.sr, rate=100.0)
    session = LiveSession(conductor, source, speed=None, max_s=12.0)  # bounded if the stream survives

    def play_then_pull_the_plug():
        time.sleep(0.3)
        sd.play(y, sr, device="pulse")
        sd.wait()
        time.sleep(0.5)
        subprocess.run(["pactl", "unload-module", null_sink], capture_output=True, timeout=10)

    player = threading.Thread(target=play_then_pull_the_plug, daemon=True)
    player.start()
    failure = None
    t0 = time.monotonic()
    try:
        session.run()
    except Exception as exc:  # the device vanished: one DataError
        failure = exc
    finally:
        session.stop()
    player.join(30)
    assert time.monotonic() - t0 < 60  # it did not hang on the vanished device
    assert conductor.time > 3.0  # seconds of audio captured and conducted
    assert len(conductor.tracker.state.beats) >= 2
    if failure is not None:
        assert "capture device" in str(failure)
    rms = np.sqrt(np.mean(np.square(y)))
    assert rms > 0
