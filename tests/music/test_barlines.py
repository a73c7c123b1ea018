"""Meter from the audio: 3/4, 6/8 (compound duple) and a change of meter mid-piece; a given meter overrides."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.meter import TimeSignature, parse_meter
from ictus.music.beats import track_beats
from ictus.music.styles import synthesise_style


@pytest.mark.parametrize(
    ("value", "label", "beats", "sub"),
    [
        ("3/4", "3/4", 3, 2),
        (4, "4/4", 4, 2),
        ("6/8", "6/8", 2, 3),
        (" 2/4 ", "2/4", 2, 2),
        ("4", "4/4", 4, 2),
    ],
)
def test_parse_meter(value, label, beats, sub):
    ts = parse_meter(value)
    assert (ts.label, ts.beats, ts.subdivision) == (label, beats, sub)


@pytest.mark.parametrize("bad", ["four", "3/5", "0", "4/4/4", True])
def test_parse_meter_refuses(bad):
    from ictus.errors import ParameterError

    with pytest.raises(ParameterError):
        parse_meter(bad)


@pytest.fixture(scope="module")
def pieces():
    waltz = synthesise_style(style="piano", meter="3/4", tempo=96.0, duration=16.0, random_state=1)
    six = synthesise_style(style="piano", meter="6/8", tempo=60.0, duration=16.0, random_state=2)
    return waltz, six


def test_a_waltz_is_in_three_and_6_8_in_two_beats_of_three(pieces):
    waltz, six = pieces
    w = track_beats(y=waltz.y, sr=waltz.sr)
    assert w.metadata["time_signature"] == "3/4" and w.meter == 3
    assert w.metadata["meter_source"] == "estimated" and 0 <= w.metadata["meter_confidence"] <= 1
    np.testing.assert_array_equal(w.beat_in_bar[: waltz.beats.n_beats], waltz.beats.beat_in_bar[: w.n_beats])
    s = track_beats(y=six.y, sr=six.sr)
    assert s.metadata["time_signature"] == "6/8" and s.meter == 2
    assert s.metadata["median_bpm"] == pytest.approx(60.0, rel=0.03)  # the dotted quarter, not the eighth


def test_a_change_of_meter_is_followed_at_a_bar_line(pieces):
    waltz, six = pieces
    y = np.concatenate([waltz.y, six.y])
    beats = track_beats(y=y, sr=waltz.sr)
    sections = beats.metadata["meter_sections"]
    assert [label for _, label in sections] == ["3/4", "6/8"]
    assert 12.0 < sections[1][0] <= 16.6
    i = int(np.searchsorted(beats.times, sections[1][0]))
    assert beats.beat_in_bar[i] == 1  # the new meter starts on a downbeat
    assert beats.beat_in_bar[:i].max() == 3 and beats.beat_in_bar[i:].max() == 2


def test_a_given_meter_overrides(pieces):
    waltz, _ = pieces
    beats = track_beats(y=waltz.y, sr=waltz.sr, meter=TimeSignature(6, 8))
    assert beats.metadata["time_signature"] == "6/8" and beats.metadata["meter_source"] == "given"
    assert beats.metadata["meter_confidence"] == 1.0 and beats.meter == 2


def _template_ll(meter: int, n_bars: int, *, noise: float, seed: int) -> tuple[np.ndarray, list]:
    """Per-beat template log-likelihoods of ``n_bars`` bars whose accents are ``meter``'s template plus noise."""
    from ictus.music import barlines

    rng = np.random.default_rng(seed)
    acc = np.array([barlines.TEMPLATES[meter][k % meter] for k in range(meter * n_bars)], dtype=float)
    states, ll = barlines._emissions(acc + noise * rng.standard_normal(acc.shape))
    return ll, states


def test_meter_posterior_grows_with_the_bars_heard():
    from ictus.music.barlines import METER_PRIOR, meter_posterior

    ll, states = _template_ll(3, 12, noise=0.5, seed=0)
    p = [meter_posterior(ll[: 3 * k], states) for k in (0, 1, 4, 12)]
    assert all(abs(sum(q.values()) - 1.0) < 1e-12 and min(q.values()) >= 0.0 for q in p)
    prior = np.exp([METER_PRIOR[m] for m in (2, 3, 4)])
    np.testing.assert_allclose([p[0][m] for m in (2, 3, 4)], prior / prior.sum())  # no beats: the prior
    # more bars of a waltz, more belief in three (bars of 3 beats: periodic evidence adds up)
    assert p[3][3] > p[2][3] > p[0][3] and p[3][3] == max(p[3].values())
    # a hotter temperature trusts the same beats less
    assert meter_posterior(ll, states, temperature=8.0)[3] < meter_posterior(ll, states)[3]


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan")])
def test_meter_posterior_refuses_a_bad_temperature(bad):
    from ictus.errors import ParameterError
    from ictus.music.barlines import meter_posterior

    ll, states = _template_ll(4, 2, noise=0.5, seed=1)
    with pytest.raises(ParameterError, match="temperature"):
        meter_posterior(ll, states, temperature=bad)


def test_a_few_seconds_of_a_real_clip_give_a_lower_meter_confidence_than_the_whole(shared_data):
    from ictus.errors import QualityWarning
    from ictus.music.audio import load_audio

    audio = load_audio(shared_data / "beats_gtzan_country" / "country.00000.wav")
    whole = track_beats(y=audio.y, sr=audio.sr)
    assert whole.metadata["time_signature"] == "4/4"
    for start in (5.0, 10.0, 15.0):  # 3 s: one to two bars, too little to tell 3 from 4 with confidence
        lo = int(start * audio.sr)
        with pytest.warns(QualityWarning, match="shorter than the 8-s tempo window"):
            clip = track_beats(y=audio.y[lo : lo + 3 * audio.sr], sr=audio.sr)
        assert 0.0 <= clip.metadata["meter_confidence"] < whole.metadata["meter_confidence"]
