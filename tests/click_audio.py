"""Click tracks for the live-conducting tests: one 1 kHz decaying click per beat, every fourth accented."""

from __future__ import annotations

import numpy as np

SR = 22050


def click_track(times: np.ndarray, seconds: float, sr: int = SR) -> np.ndarray:
    """``seconds`` of audio with a click (1 kHz decaying tone) at each of ``times``, every fourth accented."""
    y = np.zeros(round(seconds * sr), dtype=np.float32)
    k = np.arange(400)
    click = (np.sin(2 * np.pi * 1000 * k / sr) * np.exp(-k / 80)).astype(np.float32)
    for i, t in enumerate(times):
        j = round(t * sr)
        y[j : j + 400] += (1.0 if i % 4 == 0 else 0.5) * click
    return y


def clicks(
    bpm: float = 100.0, seconds: float = 12.0, first: float = 0.5, sr: int = SR
) -> tuple[np.ndarray, np.ndarray]:
    """Clicks on every beat at ``bpm`` from ``first`` to 0.2 s before the end; audio and beat times."""
    times = np.arange(first, seconds - 0.2, 60.0 / bpm)
    return click_track(times, seconds, sr), times
