"""Loudness envelope: within [0, 1], follows crescendo and diminuendo, gain within its bounds."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.errors import ParameterError
from ictus.music.loudness import loudness_envelope
from ictus.music.synth import synthesise_demo

SR = 8000


def _swell(seconds: float = 6.0) -> np.ndarray:
    t = np.arange(int(seconds * SR)) / SR
    amp = 10 ** (np.interp(t, [0, seconds / 2, seconds], [-40, 0, -40]) / 20)  # -40 dB → 0 dB → -40 dB
    return amp * np.sin(2 * np.pi * 330 * t)


def test_follows_crescendo_and_diminuendo():
    env = loudness_envelope(y=_swell(), sr=SR, smooth_s=0.2)
    assert env.t.shape == env.value.shape == env.db.shape
    assert env.t[1] - env.t[0] == pytest.approx(0.01)
    assert env.db.max() == 0.0
    assert (env.value >= 0).all() and (env.value <= 1).all()
    peak = int(np.argmax(env.value))
    assert env.t[peak] == pytest.approx(3.0, abs=0.3)
    rising = env.db[(env.t > 0.5) & (env.t < 2.5)]
    assert (np.diff(rising) > -0.05).all()  # crescendo: the level (dB) never falls
    assert env.value[0] == 0.0 and env.value[peak] == 1.0  # -40 dB is below the -30 dB floor


def test_demo_music_dynamics_are_recovered():
    demo = synthesise_demo(duration=20.0, sr=SR)
    env = loudness_envelope(y=demo.y, sr=demo.sr)
    truth_db = 24.0 * (np.interp(env.t, demo.dynamics_t, demo.dynamics) - 1.0)  # level 0 → -24 dB
    playing = env.t > 1.0  # the first beat is at 0.5 s
    assert np.corrcoef(env.db[playing], truth_db[playing])[0, 1] > 0.9


@pytest.mark.parametrize(("lo", "hi"), [(0.0, 1.0), (0.5, 1.0), (0.8, 0.8), (1.0, 2.5)])
def test_gain_stays_within_bounds(lo, hi):
    env = loudness_envelope(y=_swell(), sr=SR)
    t = np.linspace(-1.0, 8.0, 500)  # also outside the audio: held at the ends
    g = env.gain(t, min_gain=lo, max_gain=hi)
    assert g.shape == t.shape and (g >= lo).all() and (g <= hi).all()
    if hi > lo:
        assert g.max() == pytest.approx(hi) and g.min() == pytest.approx(lo)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"floor": -3.0, "ceiling": -30.0}, "floor must be below ceiling"),
        ({"hop_s": 0.0}, "hop_s must be a positive"),
        ({"smooth_s": -1.0}, "smooth_s must be >= 0"),
        ({"sr": 0}, "sr must be a positive"),
    ],
)
def test_bad_parameters(kwargs, match):
    args = {"y": _swell(2.0), "sr": SR, **kwargs}
    with pytest.raises(ParameterError, match=match):
        loudness_envelope(**args)


def test_bad_gain_bounds():
    env = loudness_envelope(y=_swell(2.0), sr=SR)
    with pytest.raises(ParameterError, match="min_gain <= max_gain"):
        env.gain([0.0], min_gain=1.0, max_gain=0.5)


def test_blockwise_power_sum_matches_cumsum():
    from ictus.music.loudness import _cumulative_power_at

    y = np.random.default_rng(0).standard_normal(1000).astype(np.float32)
    idx = np.array([0, 1, 63, 64, 65, 500, 999, 1000])
    expect = np.concatenate([[0.0], np.cumsum(y.astype(np.float64) ** 2)])[idx]
    np.testing.assert_allclose(_cumulative_power_at(y, idx, block=64), expect, rtol=1e-12)


def test_gain_is_c1_and_its_derivative_is_exact():
    """Issue 15 item 8: the gain has no slope steps (C¹), and ``nu=1`` is its true derivative."""
    from ictus.music.loudness import soft_clip

    demo = synthesise_demo(duration=20.0, sr=SR)
    env = loudness_envelope(y=demo.y, sr=demo.sr, smooth_s=2.0)
    g = env.gain_function(min_gain=0.6, max_gain=1.0)
    t = np.arange(0.5, 19.5, 1e-3)
    values, slope = g(t), g.derivative(t)
    assert values.min() >= 0.6 and values.max() <= 1.0 and np.ptp(values) > 0.2  # it does follow the dynamics
    np.testing.assert_allclose(np.gradient(values, t)[1:-1], slope[1:-1], atol=2e-4)
    # C¹: the largest change of slope between neighbouring samples shrinks with the spacing (a step would not)
    fine = g.derivative(np.arange(0.5, 19.5, 1e-4))
    assert np.abs(np.diff(fine)).max() < 0.2 * np.abs(np.diff(slope)).max()
    x = np.linspace(-0.5, 1.5, 20001)
    assert np.abs(np.diff(soft_clip(x))).max() < 1.01 * (x[1] - x[0])
    assert np.abs(np.diff(soft_clip(x, nu=1))).max() < 0.01  # the slope of the clip is continuous too
