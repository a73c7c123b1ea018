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
