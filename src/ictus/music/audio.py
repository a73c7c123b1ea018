"""Load an audio file into a float32 signal, with one clear error for anything that is not usable music.

soundfile (libsndfile) reads WAV, FLAC, OGG/Vorbis/Opus and MP3; resampling uses soxr (librosa's resampler, called directly).
"""

from __future__ import annotations

import contextlib
import logging
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ictus.errors import DataError, FormatError, ParameterError
from ictus.io.inputs import require_file
from ictus.io.kinds import wrong_kind

logger = logging.getLogger(__name__)

#: Shortest audio ictus accepts, in seconds: below this there are not two beats at 40 BPM to track.
MIN_DURATION_S = 1.0
#: Lowest sampling rate of an in-memory signal (Hz): telephone audio is 8 kHz; below 1 kHz no beat is audible.
MIN_SAMPLE_RATE = 1000
#: Peak amplitude (full scale = 1) below which a file counts as silent (-80 dBFS).
SILENCE_PEAK = 1e-4
#: Peak above which samples are not audio (+60 dBFS); float files may exceed 1 a little, not by 10³.
MAX_PEAK = 1e3


@contextlib.contextmanager
def quiet_decoder():
    """Silence what the C decoders print on stderr (mpg123's resync chatter on a damaged MP3) while decoding.

    The file's problem is reported as one FormatError instead. Only in the main thread, where the CLI runs.
    """
    import sys
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    try:
        fd = sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):  # stderr replaced (pytest capture, notebooks)
        yield
        return
    sys.stderr.flush()
    saved = os.dup(fd)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), fd)
        yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)


def decode_error(path: str | os.PathLike, exc: BaseException) -> FormatError:
    """The one-line error for a file the decoder cannot open as audio (libsndfile's message, made plain)."""
    detail = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    if "possibly a pipe" in detail:  # libsndfile's words for any file it cannot open as audio
        detail = "not a recognised audio format, or damaged"
    return FormatError(
        f"{path} is not a readable audio file ({detail}); use WAV, FLAC, OGG or MP3{wrong_kind(path, 'audio')}"
    )


@dataclass(frozen=True, eq=False)
class Audio:
    """A decoded audio signal.

    Parameters
    ----------
    y : array of float32, shape (n_samples,) or (n_channels, n_samples)
        Samples in [-1, 1] (mono unless loaded with ``mono=False``).
    sr : int
        Sampling rate in Hz.
    path : Path or None
        The file it was read from.
    duration : float
        Length in seconds (``n_samples / sr``).
    """

    y: np.ndarray
    sr: int
    path: Path | None
    duration: float

    @property
    def n_samples(self) -> int:
        return int(self.y.shape[-1])


def load_audio(
    path: str | os.PathLike,
    *,
    sr: int | None = None,
    mono: bool = True,
    min_duration: float = MIN_DURATION_S,
) -> Audio:
    """Read an audio file (WAV, FLAC, OGG, MP3 …) as float32 samples.

    Parameters
    ----------
    path : str or path-like
        The audio file.
    sr : int, optional
        Resample to this rate in Hz (soxr high quality); ``None`` keeps the file's rate.
    mono : bool
        Average the channels into one (``y`` shape ``(n_samples,)``); otherwise ``y`` is
        ``(n_channels, n_samples)``.
    min_duration : float
        Shortest accepted length in seconds (default 1 s: a shorter clip cannot hold two beats at 40 BPM,
        and no tempo can be measured from it).

    Returns
    -------
    Audio

    Raises
    ------
    FormatError
        If ``path`` does not exist or is not a regular file, or the file is not audio, is truncated or corrupt, or its format is not supported.
    DataError
        If the audio is silent (peak below -80 dBFS), shorter than ``min_duration``, or contains NaN/inf.
    ParameterError
        If ``sr`` is not a positive integer.

    Examples
    --------
    >>> from ictus.io.shared import shared_data_path
    >>> audio = load_audio(shared_data_path("beats_gtzan_country", "country.00000.wav"))
    >>> audio.sr, round(audio.duration)
    (22050, 30)
    """
    import soundfile as sf

    if sr is not None and (isinstance(sr, bool) or not isinstance(sr, int | np.integer) or sr <= 0):
        raise ParameterError(f"sr must be a positive integer sampling rate in Hz or None, got {sr!r}")
    path = require_file(path, "audio file")  # also refuses a FIFO, which would block the decoder for ever
    try:
        with quiet_decoder():
            data, file_sr = sf.read(str(path), dtype="float32", always_2d=True)
    except (sf.LibsndfileError, RuntimeError, TypeError, ValueError) as exc:
        raise decode_error(path, exc) from None
    y = data.T  # (n_channels, n_samples)
    if y.shape[1] == 0:
        raise DataError(f"{path} holds no audio samples; use a file at least {min_duration:g} s long")
    if not _all_finite(y):
        raise DataError(f"{path} contains NaN or infinite samples; re-export the audio")
    if mono:
        y = y.mean(axis=0) if y.shape[0] > 1 else y[0]
    out_sr = int(file_sr)
    if sr is not None and int(sr) != out_sr:
        import soxr  # librosa's resampler, called directly (importing librosa costs 1–2 s)

        y = soxr.resample(np.ascontiguousarray(y.T), out_sr, int(sr), quality="soxr_hq").T.astype(np.float32)
        out_sr = int(sr)
    y = np.ascontiguousarray(y, dtype=np.float32)
    duration = y.shape[-1] / out_sr
    if duration < min_duration:
        raise DataError(
            f"{path} lasts {duration:.2f} s, shorter than the {min_duration:g} s needed to track beats; "
            "use a longer clip"
        )
    peak = max(float(y.max()), -float(y.min()))  # = max |y|, without a temporary copy of the audio
    if peak > MAX_PEAK:
        raise DataError(
            f"{path} peaks at {peak:.3g}, {20 * np.log10(peak):.0f} dB over full scale; the samples are not audio "
            "in [-1, 1] (re-export it)"
        )
    if peak < SILENCE_PEAK:
        raise DataError(
            f"{path} is silent (peak {20 * np.log10(max(peak, 1e-12)):.0f} dBFS); use a file with music in it"
        )
    logger.debug("loaded %s: %.2f s at %d Hz", path, duration, out_sr)
    return Audio(y=y, sr=out_sr, path=path, duration=float(duration))


def _all_finite(y: np.ndarray) -> bool:
    """No NaN or infinity in ``y`` (min and max propagate both), without a temporary array of the audio's size."""
    return y.size == 0 or bool(np.isfinite(y.min()) and np.isfinite(y.max()))


def check_signal(y: np.ndarray, sr: int, *, name: str = "audio", min_duration: float = MIN_DURATION_S):
    """Validate an in-memory mono signal the way :func:`load_audio` validates a file.

    Returns ``(y float32 (n,), sr int)``; raises :class:`DataError` / :class:`ParameterError`.
    """
    if sr is None or isinstance(sr, bool) or not isinstance(sr, int | np.integer | float) or not sr > 0:
        raise ParameterError(f"sr must be a positive sampling rate in Hz, got {sr!r}")
    if not np.isfinite(sr) or sr < MIN_SAMPLE_RATE:
        raise ParameterError(
            f"sr must be a finite sampling rate of at least {MIN_SAMPLE_RATE} Hz, got {sr!r}"
        )
    sr = int(sr)
    try:
        y = np.asarray(y, dtype=np.float32)
    except (TypeError, ValueError):
        raise DataError(f"{name} must be a numeric array, got {type(y).__name__}") from None
    if y.ndim == 2:
        y = y.mean(axis=0)
    if y.ndim != 1:
        raise DataError(f"{name} must have shape (n_samples,) or (n_channels, n_samples), got {y.shape}")
    if not _all_finite(y):
        raise DataError(f"{name} contains NaN or infinite samples")
    duration = y.size / sr
    if duration < min_duration:
        raise DataError(
            f"{name} lasts {duration:.2f} s, shorter than the {min_duration:g} s needed to track beats"
        )
    if y.size and max(float(y.max()), -float(y.min())) > MAX_PEAK:
        raise DataError(f"{name} peaks more than 60 dB over full scale; scale the samples to [-1, 1]")
    if y.size == 0 or max(float(y.max()), -float(y.min())) < SILENCE_PEAK:
        raise DataError(f"{name} is silent (peak below -80 dBFS); give it some music")
    return y, sr
