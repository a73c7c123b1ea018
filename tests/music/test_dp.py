"""The vectorised dynamic programme places the same beats as Ellis's frame-by-frame recursion."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.music.dp import dp_beats


def _reference(onset: np.ndarray, period: np.ndarray, tightness: float) -> np.ndarray:
    """Ellis (2007) with a per-frame period, one frame at a time (the definition dp_beats must match)."""
    n = onset.size
    score, back = np.zeros(n), np.full(n, -1)
    for t in range(n):
        p = round(period[t] * 4) / 4.0
        d_min, d_max = max(1, round(p / 2)), max(2, round(2 * p))
        best, arg = -np.inf, -1
        for d in range(d_max, d_min - 1, -1):  # earliest predecessor first: it wins ties
            if t - d >= 0:
                c = score[t - d] - tightness * np.log(d / p) ** 2
                if c > best:
                    best, arg = c, t - d
        score[t] = onset[t] + (best if best > 0 else 0.0)
        back[t] = arg if best > 0 else -1
    tail = max(1, round(period[-1]))
    t = n - tail + int(np.argmax(score[n - tail :]))
    beats = []
    while t >= 0:
        beats.append(t)
        t = int(back[t])
    return np.asarray(beats[::-1])


@pytest.mark.parametrize("seed", range(6))
def test_dp_beats_equals_the_frame_by_frame_recursion(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(200, 900))
    onset = np.abs(rng.standard_normal(n)) ** 3
    period = np.maximum(3.0, rng.uniform(8, 40) * (1 + 0.4 * np.sin(np.arange(n) / rng.uniform(40, 300))))
    tightness = float(rng.choice([100.0, 400.0]))
    np.testing.assert_array_equal(
        dp_beats(onset, period, tightness=tightness), _reference(onset, period, tightness)
    )


def test_dp_beats_on_a_click_train():
    onset = np.zeros(400)
    onset[10::20] = 1.0
    np.testing.assert_array_equal(
        dp_beats(onset, np.full(400, 20.0), tightness=400.0), np.arange(10, 400, 20)
    )
