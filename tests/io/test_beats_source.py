"""Metronome beats for a take: from a file, from --bpm/--first-beat, or from a recorded click track."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.errors import DataError, FormatError, ParameterError
from ictus.io.beats_source import beats_from_bpm, beats_from_file, resolve_beats


def test_bpm_grid():
    np.testing.assert_allclose(beats_from_bpm(120, duration=2.0, first_beat=0.25), [0.25, 0.75, 1.25, 1.75])
    assert beats_from_bpm(60, duration=0.5, first_beat=1.0).size == 0


@pytest.mark.parametrize(
    ("bpm", "first", "message"),
    [
        (0, 0.0, "--bpm must be a positive"),
        (float("inf"), 0.0, "--bpm must be"),
        (-3, 0.0, "--bpm must be"),
        (2.0**31, 0.0, r"--bpm 2.14748e\+09 is not a metronome tempo"),
        (1e-308, 0.0, r"--bpm 1e-308 is not a metronome tempo; use 20-400 BPM \(1-1000 is accepted\)"),
        (120, -1.0, "--first-beat must be a time >= 0"),
        (120, float("nan"), "--first-beat must be"),
    ],
)
def test_bad_tempo(bpm, first, message):
    with pytest.raises(ParameterError, match=message):
        beats_from_bpm(bpm, duration=10.0, first_beat=first)


def test_file_with_beat_in_bar_starts_at_the_first_downbeat(tmp_path):
    path = tmp_path / "b.beats"
    path.write_text("# pick-up beats first\n0.5\t3\n1.0\t4\n1.5\t1\n2.0\t2\n")
    np.testing.assert_allclose(beats_from_file(path), [1.5, 2.0])
    plain = tmp_path / "b.txt"
    plain.write_text("0.5\n1.0\n")
    np.testing.assert_allclose(beats_from_file(plain), [0.5, 1.0])


def test_resolve_trims_to_the_take_and_needs_three_bars(tmp_path):
    path = tmp_path / "beats.txt"
    path.write_text("\n".join(f"{0.5 * k:.2f}" for k in range(40)))
    got = resolve_beats(duration=10.0, beats=path)
    assert got.origin == "file" and got.times.size == 21 and got.times[-1] == 10.0
    got = resolve_beats(duration=10.0, bpm=120, first_beat=1.0)
    assert got.origin == "bpm" and got.times[0] == 1.0 and got.times.size == 19
    with pytest.raises(
        DataError,
        match=r"take.csv: only 12 beat\(s\) \(120 BPM from 0 s\) fall inside the take's "
        r"5.50 s; a recording needs at least 3 whole bars \(13 beats in 4/4\)",
    ):
        resolve_beats(duration=5.5, bpm=120, source="take.csv")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({}, r"take holds no metronome beats; pass --beats FILE .* or --bpm"),
        ({"bpm": 120, "beats": "x.txt"}, "either --beats FILE or --bpm, not both"),
        ({"first_beat": 1.0}, "--first-beat needs --bpm"),
    ],
)
def test_option_conflicts(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        resolve_beats(duration=10.0, **kwargs)


def test_bad_beat_file(tmp_path):
    path = tmp_path / "b.txt"
    path.write_text("0.5\n0.25\n")
    with pytest.raises(FormatError, match="beat times must increase"):
        resolve_beats(duration=10.0, beats=path)
    with pytest.raises(FormatError, match="no such beat file"):
        resolve_beats(duration=10.0, beats=tmp_path / "none.txt")


@pytest.mark.slow
def test_metronome_audio_track(tmp_path):
    import soundfile as sf

    from ictus.music.metronome import beats_from_audio

    sr = 22050
    y = np.zeros(int(12.2 * sr), dtype=np.float32)
    click = (np.sin(2 * np.pi * 1500 * np.arange(400) / sr) * np.exp(-np.arange(400) / 80)).astype(np.float32)
    truth = 0.5 + 0.5 * np.arange(23)  # 120 BPM from 0.5 s
    for t in truth:
        i = round(t * sr)
        y[i : i + click.size] += 0.8 * click
    path = tmp_path / "metronome.wav"
    sf.write(path, y, sr)
    with pytest.raises(ParameterError, match="needs the beat tracker"):
        resolve_beats(duration=12.0, beats=path)  # io alone does not track beats
    got = resolve_beats(duration=12.0, beats=path, beat_detector=beats_from_audio)
    assert got.origin == "audio"
    assert got.times.size >= 13
    # every detected click within 20 ms of a true one
    assert np.abs(got.times[:, None] - truth[None]).min(axis=1).max() < 0.02
