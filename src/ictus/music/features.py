"""Audio features for beat tracking and downbeats: one centred STFT (1024-sample window, 512-sample hop at
22.05 kHz) reduced frame by frame to log-mel flux (the onset strength), per-band flux, low-band flux and chroma.

Every per-frame step is causal (a frame needs the audio up to half a window after its centre, 23 ms), so the
same code serves the off-line tracker (:func:`spectral_features`, whole signal, block-wise) and a live one
(:class:`FeatureStream`, fed one block of audio at a time). The two differ only in two level references
that off-line analysis takes from the whole piece (the loudest frame) and a stream from what it has seen so
far; passing them explicitly makes the two identical (tested).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Analysis rate: audio is analysed at 22.05 kHz with a 512-sample hop (43 frames/s).
ANALYSIS_SR = 22050
HOP_LENGTH = 512
#: STFT window (46 ms) and mel bands of the onset envelope: half librosa's defaults, 3× faster, as accurate
#: on the measured clips (docs/beats.md).
N_FFT = 1024
N_MELS = 64
#: Frames per second of every feature.
FPS = ANALYSIS_SR / HOP_LENGTH
#: Dynamic range of the log-mel spectrogram (librosa's ``power_to_db(top_db=80)``).
TOP_DB = 80.0
#: Upper edge of the low band (kick drum, bass) in Hz.
LOW_BAND_HZ = 200.0
#: The onset strength at frame ``k`` is the log-mel rise into frame ``k - ONSET_DELAY_FRAMES`` (librosa's
#: alignment of ``onset_strength`` for centred frames, kept so the tracker's numbers match librosa's).
ONSET_DELAY_FRAMES = 2

_N_LOW = int(LOW_BAND_HZ / (ANALYSIS_SR / N_FFT)) + 1


@dataclass(frozen=True, eq=False)
class SpectralFeatures:
    """Frame features shared by beat tracking and downbeat estimation (43 frames/s; frame ``i`` at ``i / fps`` s).

    Parameters
    ----------
    onset : array, shape (n_frames,)
        Mel spectral-flux onset strength (librosa's ``onset_strength`` on one STFT): what the tracker uses.
    low_onset : array, shape (n_frames,)
        Spectral flux of the band below 200 Hz (kick drum, bass).
    chroma : array, shape (12, n_frames)
        Chroma energy (pitch classes, each frame scaled to a maximum of 1), for harmonic change.
    band_flux : array of float32, shape (n_mels, n_frames)
        Positive log-mel flux per band (``onset`` is its mean over bands).
    fps : float
        Frames per second.
    start : int
        Index of the first frame (0 for a whole signal; a stream's blocks continue the count).
    """

    onset: np.ndarray
    low_onset: np.ndarray
    chroma: np.ndarray
    band_flux: np.ndarray
    fps: float = FPS
    start: int = 0

    @property
    def n_frames(self) -> int:
        return int(self.onset.size)


def _hz_to_mel(f: np.ndarray) -> np.ndarray:
    """Slaney mel scale (librosa's default): linear to 1 kHz, logarithmic above."""
    f = np.asarray(f, dtype=np.float64)
    f_sp, min_log_hz = 200.0 / 3, 1000.0
    min_log_mel, logstep = min_log_hz / f_sp, np.log(6.4) / 27.0
    return np.where(
        f >= min_log_hz, min_log_mel + np.log(np.maximum(f, 1e-12) / min_log_hz) / logstep, f / f_sp
    )


def _mel_to_hz(m: np.ndarray) -> np.ndarray:
    f_sp, min_log_hz = 200.0 / 3, 1000.0
    min_log_mel, logstep = min_log_hz / f_sp, np.log(6.4) / 27.0
    return np.where(m >= min_log_mel, min_log_hz * np.exp(logstep * (m - min_log_mel)), f_sp * m)


def mel_filters(sr: int = ANALYSIS_SR, n_fft: int = N_FFT, n_mels: int = N_MELS) -> np.ndarray:
    """Slaney-normalised triangular mel filterbank from 0 Hz to ``sr / 2``, as ``librosa.filters.mel``.

    Returns an array of float32, shape (n_mels, 1 + n_fft // 2).
    """
    fft_f = np.linspace(0.0, sr / 2.0, 1 + n_fft // 2)
    mel_f = _mel_to_hz(np.linspace(_hz_to_mel(0.0), _hz_to_mel(sr / 2.0), n_mels + 2))
    fdiff = np.diff(mel_f)
    ramps = mel_f[:, None] - fft_f[None, :]
    lower = -ramps[:-2] / fdiff[:-1, None]
    upper = ramps[2:] / fdiff[1:, None]
    weights = np.maximum(0.0, np.minimum(lower, upper))
    weights *= (2.0 / (mel_f[2:] - mel_f[:-2]))[:, None]
    return weights.astype(np.float32)


def chroma_filters(sr: int = ANALYSIS_SR, n_fft: int = N_FFT) -> np.ndarray:
    """12-bin chroma filterbank (A440 tuning, Gaussian octave weighting at C5 ± 2 octaves, bin 0 = C),
    as ``librosa.filters.chroma`` with its defaults.

    Returns an array of float32, shape (12, 1 + n_fft // 2).
    """
    n_chroma = 12
    freqs = np.linspace(0, sr, n_fft, endpoint=False)[1:]
    frqbins = n_chroma * np.log2(freqs / (440.0 / 16))
    frqbins = np.concatenate(([frqbins[0] - 1.5 * n_chroma], frqbins))
    binwidth = np.concatenate((np.maximum(frqbins[1:] - frqbins[:-1], 1.0), [1.0]))
    d = frqbins[None, :] - np.arange(n_chroma, dtype=np.float64)[:, None]
    half = np.round(n_chroma / 2.0)
    d = np.remainder(d + half + 10 * n_chroma, n_chroma) - half
    wts = np.exp(-0.5 * (2 * d / binwidth[None, :]) ** 2)
    wts /= np.sqrt((wts**2).sum(axis=0, keepdims=True))
    wts *= np.exp(-0.5 * ((frqbins / n_chroma - 5.0) / 2.0) ** 2)[None, :]
    wts = np.roll(wts, -3, axis=0)
    return np.ascontiguousarray(wts[:, : 1 + n_fft // 2], dtype=np.float32)


_WINDOW = (0.5 - 0.5 * np.cos(2 * np.pi * np.arange(N_FFT) / N_FFT)).astype(np.float32)
_FILTERS: dict[str, np.ndarray] = {}


def _filters() -> tuple[np.ndarray, np.ndarray]:
    if not _FILTERS:
        _FILTERS["mel"], _FILTERS["chroma"] = mel_filters(), chroma_filters()
    return _FILTERS["mel"], _FILTERS["chroma"]


def resample_to_analysis(y: np.ndarray, sr: int) -> np.ndarray:
    """``y`` (float32) at :data:`ANALYSIS_SR` (soxr, medium quality, as librosa's ``res_type='soxr_mq'``)."""
    y = np.asarray(y, dtype=np.float32)
    if int(sr) == ANALYSIS_SR:
        return y
    import soxr

    return soxr.resample(y, int(sr), ANALYSIS_SR, quality="soxr_mq").astype(np.float32, copy=False)


def frame_power(frames: np.ndarray) -> np.ndarray:
    """Power spectra of audio frames under the periodic Hann window (as ``librosa.stft``).

    Parameters
    ----------
    frames : array, shape (n_frames, 1024)
        Samples of each frame at 22.05 kHz.

    Returns
    -------
    array of float32, shape (n_frames, 513)
    """
    spec = np.fft.rfft(np.asarray(frames, dtype=np.float32) * _WINDOW, axis=1)
    return (spec.real**2 + spec.imag**2).astype(np.float32, copy=False)


def band_energies(power: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-frame reductions of power spectra (each frame on its own: causal).

    Parameters
    ----------
    power : array, shape (n_frames, 513)
        From :func:`frame_power`.

    Returns
    -------
    mel : array of float32, shape (n_mels, n_frames)
        Mel power.
    chroma : array of float32, shape (12, n_frames)
        Chroma energy, each frame scaled to a maximum of 1 (all-zero frames stay zero), as ``chroma_stft``.
    low : array, shape (n_frames,)
        Power below 200 Hz (without the DC bin).
    """
    mel_fb, chroma_fb = _filters()
    mel = mel_fb @ power.T
    chroma = chroma_fb @ power.T
    peak = chroma.max(axis=0, keepdims=True)
    chroma = chroma / np.where(peak < np.finfo(np.float32).tiny, 1.0, peak)
    low = power[:, 1:_N_LOW].sum(axis=1, dtype=np.float64)
    return mel, chroma, low


def mel_flux(db: np.ndarray, previous: np.ndarray | None = None) -> np.ndarray:
    """Positive rise of each mel band from the previous frame, shape (n_mels, n_frames) float32.

    ``previous`` (shape (n_mels,)) is the frame before ``db[:, 0]``; without it the first frame's flux is 0.
    """
    prev = db[:, :1] if previous is None else np.asarray(previous).reshape(-1, 1)
    return np.maximum(np.diff(db, axis=1, prepend=prev), 0.0).astype(np.float32)


def low_flux(low: np.ndarray, *, reference: float, previous: float | None = None) -> np.ndarray:
    """Positive rise of the compressed low-band power ``log1p(1000 · low / reference)`` per frame."""
    level = np.log1p(1e3 * np.asarray(low, dtype=np.float64) / max(float(reference), 1e-12))
    prev = level[:1] if previous is None else [np.log1p(1e3 * previous / max(float(reference), 1e-12))]
    return np.maximum(np.diff(level, prepend=prev), 0.0)


def _frames(y: np.ndarray, start: int, stop: int) -> np.ndarray:
    """Samples of centred frames ``start … stop-1`` (frame ``i`` centred on sample ``i·hop``, zeros outside)."""
    half = N_FFT // 2
    lo, hi = start * HOP_LENGTH - half, (stop - 1) * HOP_LENGTH + half
    seg = np.zeros(hi - lo, dtype=np.float32)
    seg[max(0, -lo) : min(hi, y.size) - lo] = y[max(lo, 0) : min(hi, y.size)]
    return np.lib.stride_tricks.sliding_window_view(seg, N_FFT)[::HOP_LENGTH]


def spectral_features(
    y: np.ndarray,
    sr: int,
    *,
    block_frames: int = 512,
    floor_db: float | None = None,
    low_reference: float | None = None,
) -> SpectralFeatures:
    """Compute one STFT (1024-sample window, 512-sample hop at 22.05 kHz) and the features derived from it.

    The STFT (periodic Hann window, centred frames with zero padding, as ``librosa.stft``) is computed with
    numpy in blocks of ``block_frames`` frames and reduced to mel bands, chroma and the low band at once,
    so the whole complex spectrogram is never held (memory stays ~ the audio's own size) and librosa's
    slow first import (scipy.signal, numba; 2–4 s) is not paid. The features equal librosa's
    ``stft`` → ``melspectrogram`` → ``power_to_db`` → ``onset_strength`` and ``chroma_stft(tuning=0)`` to
    float32 rounding.

    Parameters
    ----------
    y : array, shape (n_samples,)
        Mono audio at ``sr`` (resampled to 22.05 kHz first if different).
    sr : int
        Sampling rate in Hz.
    block_frames : int
        STFT frames per block (memory ~ ``block_frames × 1024 × 12`` bytes).
    floor_db : float, optional
        Floor of the log-mel spectrogram in dB; default the loudest mel value minus 80 dB (librosa).
    low_reference : float, optional
        Power that the low band is compressed against; default the largest power-spectrum bin of the piece.

    Returns
    -------
    SpectralFeatures
        Frame ``i`` is at ``i * 512 / 22050`` s.

    Examples
    --------
    >>> from ictus.music.synth import synthesise_glide
    >>> glide = synthesise_glide(duration=5.0)
    >>> feats = spectral_features(glide.y, glide.sr)
    >>> feats.n_frames == 1 + glide.y.size // 512, feats.band_flux.shape[0]
    (True, 64)
    """
    y = resample_to_analysis(y, sr)
    n_frames = 1 + y.size // HOP_LENGTH
    mel = np.empty((N_MELS, n_frames), dtype=np.float32)
    chroma = np.empty((12, n_frames), dtype=np.float32)
    low = np.empty(n_frames, dtype=np.float64)
    p_max = 0.0
    from threadpoolctl import threadpool_limits

    # small matrix products: BLAS threads cost more than they save (and stall on a loaded machine)
    with threadpool_limits(limits=1, user_api="blas"):
        for start in range(0, n_frames, int(block_frames)):
            stop = min(n_frames, start + int(block_frames))
            power = frame_power(_frames(y, start, stop))
            mel[:, start:stop], chroma[:, start:stop], low[start:stop] = band_energies(power)
            p_max = max(p_max, float(power.max()))
    db = 10.0 * np.log10(np.maximum(mel, 1e-10))
    db = np.maximum(db, db.max() - TOP_DB if floor_db is None else floor_db)
    band_flux = _delay(mel_flux(db))
    low_ref = p_max if low_reference is None else float(low_reference)
    return SpectralFeatures(
        onset=band_flux.mean(axis=0, dtype=np.float64),
        low_onset=low_flux(low, reference=low_ref),
        chroma=chroma,
        band_flux=band_flux,
    )


def _delay(flux: np.ndarray) -> np.ndarray:
    """``flux`` moved :data:`ONSET_DELAY_FRAMES` frames later (zeros in front), same shape."""
    out = np.zeros_like(flux)
    out[:, ONSET_DELAY_FRAMES:] = flux[:, : flux.shape[1] - ONSET_DELAY_FRAMES]
    return out


def onset_envelope(y: np.ndarray, sr: int) -> np.ndarray:
    """The onset strength the beat tracker uses (:attr:`SpectralFeatures.onset`), shape (n_frames,), 43 frames/s.

    Examples
    --------
    >>> import numpy as np
    >>> y = np.zeros(22050, dtype=np.float32); y[11025] = 1.0   # one click at 0.5 s
    >>> int(np.argmax(onset_envelope(y, 22050)))  # first heard in frame 21 (0.49 s), reported 2 frames later
    23
    """
    return spectral_features(y, sr).onset


class FeatureStream:
    """The features of :func:`spectral_features`, computed causally from audio pushed one block at a time.

    Each :meth:`push` returns the frames that the audio received so far completes (frame ``i`` needs the
    samples up to ``i·512 + 512``, i.e. 23 ms after its centre), numbered on from the previous block.
    The log-mel floor and the low-band reference are the loudest seen so far unless given; with the values
    :func:`spectral_features` used for the whole piece the concatenated blocks equal its output.

    Parameters
    ----------
    sr : int
        Sampling rate of the pushed audio in Hz (resampled to 22.05 kHz by a streaming soxr resampler).
    floor_db : float, optional
        Fixed floor of the log-mel spectrogram in dB (default: running maximum − 80 dB).
    low_reference : float, optional
        Fixed low-band reference power (default: running maximum of the power spectrum).

    Examples
    --------
    >>> import numpy as np
    >>> stream = FeatureStream(sr=22050)
    >>> a = stream.push(np.zeros(1000, dtype=np.float32)); a.start, a.n_frames
    (0, 1)
    >>> b = stream.push(np.zeros(1024, dtype=np.float32)); b.start, b.n_frames
    (1, 2)
    """

    def __init__(
        self, *, sr: int = ANALYSIS_SR, floor_db: float | None = None, low_reference: float | None = None
    ):
        from ictus._validate import positive_int

        self.sr = positive_int(sr, "sr")
        self._resampler = None
        if self.sr != ANALYSIS_SR:
            import soxr

            self._resampler = soxr.ResampleStream(self.sr, ANALYSIS_SR, 1, dtype="float32", quality="MQ")
        self._floor_db = floor_db
        self._low_reference = low_reference
        self._buffer = np.zeros(N_FFT // 2, dtype=np.float32)  # starts at sample -512 of the first frame
        self._next = 0  # next frame to emit
        self._db_max = -np.inf
        self._p_max = 0.0
        self._prev_db: np.ndarray | None = None
        self._prev_low: float | None = None
        self._pending = np.zeros((N_MELS, ONSET_DELAY_FRAMES), dtype=np.float32)  # delayed flux

    @property
    def frames_done(self) -> int:
        """Number of frames emitted so far."""
        return self._next

    def push(self, y: np.ndarray) -> SpectralFeatures:
        """Feed the next block of mono audio (any length, at ``sr``); return the frames it completes."""
        y = np.asarray(y, dtype=np.float32).ravel()
        if self._resampler is not None:
            y = self._resampler.resample_chunk(y).astype(np.float32, copy=False)
        buf = np.concatenate([self._buffer, y])
        n_new = 0 if buf.size < N_FFT else 1 + (buf.size - N_FFT) // HOP_LENGTH
        start = self._next
        if n_new == 0:
            self._buffer = buf
            return SpectralFeatures(
                onset=np.zeros(0), low_onset=np.zeros(0), chroma=np.zeros((12, 0), dtype=np.float32),
                band_flux=np.zeros((N_MELS, 0), dtype=np.float32), start=start,
            )  # fmt: skip
        frames = np.lib.stride_tricks.sliding_window_view(buf, N_FFT)[::HOP_LENGTH][:n_new]
        self._buffer = buf[n_new * HOP_LENGTH :]
        self._next += n_new
        power = frame_power(frames)
        mel, chroma, low = band_energies(power)
        raw_db = 10.0 * np.log10(np.maximum(mel, 1e-10))
        if self._floor_db is None:
            # the running maximum, frame by frame (a frame is floored by the loudest up to and including it)
            running = np.maximum.accumulate(np.maximum(raw_db.max(axis=0), self._db_max))
            self._db_max = float(running[-1])
            db = np.maximum(raw_db, (running - TOP_DB)[None, :])
        else:
            db = np.maximum(raw_db, self._floor_db)
        flux = mel_flux(db, self._prev_db)
        self._prev_db = db[:, -1].copy()
        delayed = np.concatenate([self._pending, flux], axis=1)
        band_flux, self._pending = delayed[:, :n_new], delayed[:, n_new:]
        if self._low_reference is None:
            p_run = np.maximum.accumulate(np.maximum(power.max(axis=1).astype(np.float64), self._p_max))
            self._p_max = float(p_run[-1])
            level = np.log1p(1e3 * low / np.maximum(p_run, 1e-12))
            prev = (
                level[0] if self._prev_low is None else np.log1p(1e3 * self._prev_low / max(p_run[0], 1e-12))
            )
            low_on = np.maximum(np.diff(level, prepend=prev), 0.0)
        else:
            low_on = low_flux(low, reference=self._low_reference, previous=self._prev_low)
        self._prev_low = float(low[-1])
        return SpectralFeatures(
            onset=band_flux.mean(axis=0, dtype=np.float64), low_onset=low_on, chroma=chroma,
            band_flux=band_flux, start=start,
        )  # fmt: skip
