"""Demo music and the tempo glide: exact, reproducible ground truth with tempo changes and dynamics."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.errors import ParameterError
from ictus.music.synth import synthesise_demo, synthesise_glide

SR = 11025


@pytest.fixture(scope="module")
def demo():
    return synthesise_demo(duration=30.0, sr=SR)


def test_reproducible_and_seeded(demo):
    again = synthesise_demo(duration=30.0, sr=SR)
    np.testing.assert_array_equal(demo.y, again.y)
    other = synthesise_demo(duration=30.0, sr=SR, random_state=1)
    assert not np.array_equal(demo.y, other.y)
    np.testing.assert_array_equal(demo.beats.times, other.beats.times)  # the seed changes notes, not beats


def test_beats_follow_the_tempo_curve(demo):
    beats = demo.beats
    assert beats.source == "synthesised" and beats.confidence == 1.0
    assert beats.times[0] == 0.5 and beats.times[-1] < demo.duration
    assert beats.beat_in_bar.tolist() == [i % 4 + 1 for i in range(beats.n_beats)]
    ibi = np.diff(beats.times)
    local = np.interp(0.5 * (beats.times[1:] + beats.times[:-1]), beats.tempo_times, beats.tempo_bpm)
    np.testing.assert_allclose(60.0 / ibi, local, rtol=0.01)
    assert beats.tempo_bpm.min() == pytest.approx(84.0) and beats.tempo_bpm.max() == pytest.approx(124.0)


def test_short_piece_keeps_a_musical_tempo_change_rate():
    short = synthesise_demo(duration=10.0, sr=SR)  # the start of the 30-s profile, not all of it in 10 s
    assert short.metadata["tempo_span"] == 30.0
    assert short.beats.tempo_bpm.min() == pytest.approx(96.0) and short.beats.tempo_bpm.max() < 116.0
    squeezed = synthesise_demo(duration=10.0, sr=SR, tempo_span=10.0)
    assert squeezed.beats.tempo_bpm.max() == pytest.approx(124.0)
    rate = np.abs(np.diff(short.beats.tempo_bpm) / np.diff(short.beats.tempo_times)).max()
    assert rate <= 28.0 / 6.0 + 1e-6  # BPM/s: 96 → 124 over 6 s at most


def test_every_beat_is_an_onset(demo):
    y, sr = demo.y.astype(float), demo.sr
    for t in demo.beats.times:
        i = round(t * sr)
        before = np.sqrt(np.mean(y[i - 200 : i - 20] ** 2))
        after = np.sqrt(np.mean(y[i : i + 180] ** 2))
        assert after > 1.5 * before


def test_dynamics_shape_the_level(demo):
    y, sr = demo.y.astype(float), demo.sr

    def rms(a, b):
        return np.sqrt(np.mean(y[int(a * sr) : int(b * sr)] ** 2))

    # level 0.3 at the start, 1.0 around 45–60 %, 0.15 at 85 %
    assert rms(14, 18) > 3 * rms(0, 4)
    assert rms(14, 18) > 3 * rms(24.5, 26.5)
    assert np.abs(y).max() <= 0.9 + 1e-6 and demo.y.dtype == np.float32


@pytest.mark.parametrize("meter", [2, 3])
def test_other_meters(meter):
    music = synthesise_demo(duration=8.0, sr=SR, meter=meter)
    assert music.beats.meter == meter and music.beats.beat_in_bar.max() == meter


def test_glide_covers_the_range():
    glide = synthesise_glide(duration=60.0, sr=SR)
    ibi_bpm = 60.0 / np.diff(glide.beats.times)
    assert ibi_bpm.min() == pytest.approx(90.0, abs=1.0)
    assert ibi_bpm.max() == pytest.approx(140.0, abs=1.0)
    assert int(np.argmax(ibi_bpm)) == pytest.approx(ibi_bpm.size / 2, abs=ibi_bpm.size * 0.1)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"duration": 0.0}, "duration must be a positive"),
        ({"tempo": [(0.0, 0.0)]}, "tempo BPM values must lie"),
        ({"tempo": [(0.5, 90.0), (0.2, 100.0)]}, "fractions must increase"),
        ({"dynamics": [(0.0, 1.5)]}, "dynamics levels must lie"),
        ({"first_beat": 99.0}, "first_beat must lie"),
        ({"sr": 100}, "sr must be >= 4000"),
        ({"tempo_span": -1.0}, "tempo_span must be a positive"),
    ],
)
def test_bad_parameters(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        synthesise_demo(duration=kwargs.pop("duration", 10.0), **kwargs)
