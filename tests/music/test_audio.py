"""Audio loading: the four formats, resampling, and one clear error for every kind of unusable file."""

from __future__ import annotations

import numpy as np
import pytest
import soundfile as sf

from ictus.errors import DataError, FormatError, ParameterError
from ictus.music.audio import check_signal, load_audio

SR = 22050


def _tone(seconds: float = 2.0, sr: int = SR, amp: float = 0.5) -> np.ndarray:
    t = np.arange(int(seconds * sr)) / sr
    return (amp * np.sin(2 * np.pi * 440 * t)).astype(np.float32)


@pytest.mark.parametrize("ext", ["wav", "flac", "ogg", "mp3"])
def test_reads_every_supported_format(tmp_path, ext):
    path = tmp_path / f"tone.{ext}"
    sf.write(path, _tone(), SR)
    audio = load_audio(path)
    assert audio.sr == SR
    assert audio.y.dtype == np.float32 and audio.y.ndim == 1
    assert audio.duration == pytest.approx(2.0, abs=0.1)
    assert np.max(np.abs(audio.y)) == pytest.approx(0.5, abs=0.05)
    assert audio.path == path


def test_stereo_mono_and_resampling(tmp_path):
    path = tmp_path / "stereo.wav"
    left, right = _tone(), 0.5 * _tone()
    sf.write(path, np.column_stack([left, right]), SR)
    both = load_audio(path, mono=False)
    assert both.y.shape == (2, left.size)
    mono = load_audio(path)
    np.testing.assert_allclose(mono.y, 0.5 * (left + right), atol=1e-4)
    half = load_audio(path, sr=11025)
    assert half.sr == 11025 and half.y.size == pytest.approx(left.size / 2, abs=2)
    assert half.duration == pytest.approx(mono.duration, abs=1e-3)


def test_reads_the_shared_ogg_and_wav(shared_data):
    audio = load_audio(shared_data / "beats_gtzan_country" / "country.00000.wav")
    assert audio.sr == 22050 and audio.duration == pytest.approx(30.0, abs=0.2)
    ogg = load_audio(shared_data / "music_librosa" / "choice.ogg")
    assert ogg.duration == pytest.approx(25.0, abs=0.5)


def _write_bad(tmp_path, kind: str):
    good = tmp_path / "good.wav"
    sf.write(good, _tone(), SR)
    raw = bytearray(good.read_bytes())
    if kind == "silence":
        path = tmp_path / "silence.wav"
        sf.write(path, np.zeros(2 * SR, dtype=np.float32), SR)
    elif kind == "short":
        path = tmp_path / "short.wav"
        sf.write(path, _tone(0.5), SR)
    elif kind == "corrupt":
        path = tmp_path / "corrupt.wav"
        raw[20:36] = b"\xff" * 16  # destroy the 'fmt ' chunk
        path.write_bytes(bytes(raw))
    elif kind == "truncated":
        path = tmp_path / "truncated.wav"
        path.write_bytes(bytes(raw[:30]))
    elif kind == "unsupported":
        path = tmp_path / "song.m4a"  # an MPEG-4 container header: libsndfile does not read AAC
        path.write_bytes(b"\x00\x00\x00\x20ftypM4A \x00\x00\x00\x00M4A mp42isom" + bytes(4000))
    elif kind == "not_audio":
        path = tmp_path / "notes.wav"
        path.write_text("this is a shopping list, not a song\n" * 50)
    elif kind == "empty":
        path = tmp_path / "empty.flac"
        path.write_bytes(b"")
    else:  # pragma: no cover
        raise AssertionError(kind)
    return path


@pytest.mark.parametrize(
    ("kind", "error", "match"),
    [
        ("silence", DataError, "is silent"),
        ("short", DataError, r"lasts 0\.50 s, shorter than the 1 s"),
        ("corrupt", FormatError, "not a readable audio file.*fmt"),
        ("truncated", FormatError, "not a readable audio file"),
        ("unsupported", FormatError, "not a readable audio file.*WAV, FLAC, OGG or MP3"),
        ("not_audio", FormatError, "not a readable audio file"),
        ("empty", FormatError, "not a readable audio file"),
    ],
)
def test_bad_audio_gives_one_clear_error(tmp_path, kind, error, match):
    path = _write_bad(tmp_path, kind)
    with pytest.raises(error, match=match):
        load_audio(path)


def test_missing_file_and_bad_rate(tmp_path):
    with pytest.raises(FormatError, match="nowhere.wav: no such audio file"):
        load_audio(tmp_path / "nowhere.wav")
    path = tmp_path / "tone.wav"
    sf.write(path, _tone(), SR)
    with pytest.raises(ParameterError, match="sr must be a positive integer"):
        load_audio(path, sr=0)


@pytest.mark.parametrize(
    ("y", "sr", "error", "match"),
    [
        (np.zeros(SR * 2), SR, DataError, "silent"),
        (np.ones(100), SR, DataError, "shorter"),
        (np.full(SR * 2, np.nan), SR, DataError, "NaN"),
        (np.ones(SR * 2), -1, ParameterError, "sr must be"),
        (np.ones((2, 2, SR)), SR, DataError, "shape"),
        # tiny, infinite and NaN rates: a ZeroDivisionError, OverflowError, ValueError before (bad-input sweep)
        (np.ones(SR * 2), 1e-6, ParameterError, "at least 1000 Hz"),
        (np.ones(SR * 2), float("inf"), ParameterError, "finite sampling rate"),
        (np.ones(SR * 2), float("nan"), ParameterError, "sr must be"),
        (np.ones(SR * 2), 999, ParameterError, "at least 1000 Hz"),
    ],
)
def test_check_signal_rejects_bad_arrays(y, sr, error, match):
    with pytest.raises(error, match=match):
        check_signal(y, sr)
