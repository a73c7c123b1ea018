"""The forward beat-pointer filter: a probability distribution that moves one position per frame, finds the
period and phase of clicks, and predicts the next click before it is heard."""

from __future__ import annotations

import numpy as np
import pytest

from click_audio import SR, clicks
from ictus.errors import ParameterError
from ictus.music.beat_pointer import BeatPointerFilter

FPS = 86.13


def _click_onsets(bpm: float, seconds: float) -> tuple[np.ndarray, float, np.ndarray]:
    """Onset strength of clicks at ``bpm`` through the live onset stream: (onsets, fps, click times from the
    first frame's time)."""
    from ictus.music.onset_stream import OnsetStream

    y, times = clicks(bpm, seconds)
    stream = OnsetStream(sr=SR)
    frames = stream.process(y)
    return frames.onset, stream.fps, times - frames.times[0]


def test_the_prediction_conserves_probability_and_moves_one_position_per_frame():
    f = BeatPointerFilter(fps=FPS)
    rng = np.random.default_rng(0)
    for x in rng.uniform(0, 1, 50):
        f.predict()
        f.update(float(x), 1.0)
    a = f._alpha.copy()
    f.predict()
    pred = f._pred
    assert pred.sum() == pytest.approx(1.0)
    inner = np.setdiff1d(np.arange(f.n_states), f.offsets)  # every state but the beat boundaries
    np.testing.assert_array_equal(pred[inner], a[inner - 1])
    assert (f._alpha >= 0).all() and f._alpha.sum() == pytest.approx(1.0)


@pytest.mark.parametrize("bpm", [60.0, 90.0, 120.0, 160.0])
def test_clicks_give_their_period_and_the_next_click_is_predicted(bpm):
    onsets, fps, clicks = _click_onsets(bpm, 16.0)
    f = BeatPointerFilter(fps=fps)
    norm = 1e-9
    periods, errors = [], []
    for i, x in enumerate(onsets):
        p, to_beat = f.predict()  # before frame i's onset is seen
        t = i / fps
        if 8.0 < t < clicks[-1] - 0.1:
            periods.append(p)
            nxt = clicks[np.searchsorted(clicks, t - 0.5 / fps)]  # the next click not yet heard
            errors.append((i + to_beat) / fps - nxt)
        norm = max(norm, float(x))
        f.update(float(x), norm)
    assert np.abs(np.asarray(periods) / (60 * fps / bpm) - 1).max() < 0.035  # whole frames: within ~2
    # the prediction points at the next click (give or take the first few positions of a beat)
    assert abs(np.median(errors)) < 0.035 and np.percentile(np.abs(errors), 90) < 0.06


@pytest.mark.parametrize(
    "kwargs",
    [
        {"min_bpm": 200.0, "max_bpm": 40.0},
        {"obs_lambda": 1.0},
        {"obs_power": 0.0},
        {"tempo_lambda": -1.0},
        {"jump": 1.0},
    ],
)
def test_bad_parameters_are_refused(kwargs):
    with pytest.raises(ParameterError):
        BeatPointerFilter(fps=FPS, **kwargs)
