"""Audio features: the causal stream equals the whole-signal computation; the onset envelope is the tracker's."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.music.features import (
    ANALYSIS_SR,
    FPS,
    TOP_DB,
    FeatureStream,
    frame_power,
    onset_envelope,
    spectral_features,
)
from ictus.music.synth import synthesise_demo


@pytest.fixture(scope="module")
def music():
    return synthesise_demo(duration=6.0, random_state=1)


def _stream(y, sr, sizes, **kwargs):
    stream = FeatureStream(sr=sr, **kwargs)
    rng = np.random.default_rng(0)
    parts, i = [], 0
    while i < y.size:
        n = int(rng.choice(sizes))
        parts.append(stream.push(y[i : i + n]))
        i += n
    return stream, parts


@pytest.mark.parametrize("sizes", [(512,), (1, 37, 700, 3000)])
def test_stream_equals_whole_signal_with_the_same_references(music, sizes):
    whole = spectral_features(music.y, music.sr)
    y = music.y
    power_max = max(float(frame_power(w).max()) for w in _all_frames(y))
    ref = spectral_features(music.y, music.sr, floor_db=-45.0, low_reference=power_max)
    stream, parts = _stream(y, music.sr, sizes, floor_db=-45.0, low_reference=power_max)
    assert [p.start for p in parts] == list(np.cumsum([0] + [p.n_frames for p in parts[:-1]]))
    onset = np.concatenate([p.onset for p in parts])
    # a stream has the frames whose window the audio so far completes: all but the last one or two
    n = onset.size
    assert whole.n_frames - 2 <= n <= whole.n_frames
    np.testing.assert_allclose(onset, ref.onset[:n], atol=1e-5)
    np.testing.assert_allclose(np.concatenate([p.low_onset for p in parts]), ref.low_onset[:n], atol=1e-9)
    np.testing.assert_allclose(np.hstack([p.chroma for p in parts]), ref.chroma[:, :n], atol=1e-6)
    np.testing.assert_allclose(np.hstack([p.band_flux for p in parts]), ref.band_flux[:, :n], atol=1e-5)
    assert stream.frames_done == n


def _all_frames(y):
    from ictus.music.features import _frames

    n = 1 + y.size // 512
    return [_frames(y, s, min(n, s + 256)) for s in range(0, n, 256)]


def test_stream_is_causal_running_references(music):
    """With running references, what a frame gets never depends on audio after it (+ half a window)."""
    y = music.y
    _, parts = _stream(y, music.sr, (400, 5000))
    full = np.concatenate([p.onset for p in parts])
    _, parts_cut = _stream(y[: 3 * ANALYSIS_SR], music.sr, (400, 5000))
    cut = np.concatenate([p.onset for p in parts_cut])
    np.testing.assert_array_equal(full[: cut.size], cut)
    # the level floor follows the loudest frame so far, never more than TOP_DB below it
    assert TOP_DB == 80.0


def test_stream_resamples(music):
    from ictus.music.audio import check_signal

    y16 = np.interp(np.arange(0, music.y.size, 22050 / 16000), np.arange(music.y.size), music.y)
    y16, _ = check_signal(y16.astype(np.float32), 16000)
    _, parts = _stream(y16, 16000, (1000,), floor_db=-45.0, low_reference=1.0)
    onset = np.concatenate([p.onset for p in parts])
    whole = spectral_features(y16, 16000, floor_db=-45.0, low_reference=1.0).onset
    assert abs(onset.size - whole.size) <= 3
    # the streaming resampler is aligned with the whole-signal one: same envelope, no lag
    n = min(onset.size, whole.size) - 5
    assert np.corrcoef(onset[10:n], whole[10:n])[0, 1] > 0.999


def test_onset_envelope_is_the_trackers_feature(music):
    env = onset_envelope(music.y, music.sr)
    np.testing.assert_array_equal(env, spectral_features(music.y, music.sr).onset)
    assert env.size == 1 + music.y.size // 512 and FPS == pytest.approx(43.066, abs=1e-3)
