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
