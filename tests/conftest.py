"""Shared fixtures: the one helper that finds ``../shared/data`` and the non-interactive matplotlib backend."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The shared folder of real recordings and annotations (``../shared/data`` or ``$ICTUS_SHARED_DATA``)."""
    from ictus.io.shared import shared_data_dir

    return shared_data_dir()


@pytest.fixture
def beat_circle():
    """Factory of small conducting-like targets: a circle of ``radius`` m, one turn per bar of 4 beats at
    ``bpm`` (or ``turns`` per bar), ``seconds`` long at ``rate`` Hz, as a Trajectory (for the robot tests)."""
    import numpy as np

    from ictus.music.types import Beats, Trajectory

    def make(*, seconds: float = 2.0, bpm: float = 100.0, radius: float = 0.1, rate: float = 100.0, turns=1):
        t = np.arange(round(seconds * rate) + 1) / rate
        w = 2 * np.pi * turns * bpm / 60.0 / 4  # ``turns`` per bar [rad/s]
        pos = radius * np.column_stack([np.cos(w * t), np.sin(w * t)])
        vel = radius * w * np.column_stack([-np.sin(w * t), np.cos(w * t)])
        bt = np.arange(0.0, seconds + 1e-9, 60.0 / bpm)
        beats = Beats(times=bt, beat_in_bar=(np.arange(bt.size) % 4) + 1, meter=4, source="file")
        return Trajectory(
            t=t, position=pos, velocity=vel, channels=("pos_x", "pos_y", "vel_x", "vel_y"), beats=beats,
            rate=rate, metadata={"centre": [0.0, 0.0]},
        )  # fmt: skip

    return make


def pytest_terminal_summary(terminalreporter, exitstatus, config) -> None:
    """End with a notice when browser tests were skipped, naming them and how to enable them (never quietly)."""
    skipped = [
        r for r in terminalreporter.stats.get("skipped", []) if "browser" in getattr(r, "keywords", {})
    ]
    if not skipped:
        return
    names = sorted({r.nodeid.split("[")[0] for r in skipped})
    terminalreporter.write_sep("=", "browser tests skipped", yellow=True)
    terminalreporter.write_line(
        f"{len(skipped)} browser test(s) of the web player were skipped because /usr/bin/chromium is missing:"
    )
    for name in names:
        terminalreporter.write_line(f"  {name}")
    terminalreporter.write_line(
        "enable them with `sudo apt-get install chromium` (make test does this itself when run as root, as CI does)"
    )
