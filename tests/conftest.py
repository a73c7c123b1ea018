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
