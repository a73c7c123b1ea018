"""Causal onset strength for live beat tracking: audio arrives in blocks, one mel spectral-flux frame comes out
every hop, computed only from samples that have already arrived (no look-ahead).

The recipe is the off-line front end's (:mod:`ictus.music.beats`: Hann-windowed STFT → Slaney mel bands → dB →
positive flux averaged over bands, librosa's ``onset_strength``), run frame by frame on a ring buffer at the
input's own sampling rate, so no resampler (and its delay) sits in front of it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.fft

from ictus._validate import positive_int
from ictus.errors import DataError, ParameterError

#: Analysis hop (s): 512 samples at 44.1 kHz, 256 at 22.05 kHz (86 frames/s).
HOP_S = 512 / 44100
#: Mel bands of the flux (as the off-line front end).
N_MELS = 64
#: Dynamic range kept below the loudest mel bin so far (dB), as librosa's ``power_to_db(top_db=80)``.
TOP_DB = 80.0


@dataclass(frozen=True)
class OnsetFrames:
    """Frames completed by one block.

    Parameters
    ----------
    times : array, shape (n,)
        Time (s) of each frame's window centre, from the start of the stream.
    onset : array, shape (n,)
        Mel spectral flux (mean positive dB rise over the bands).
    low : array, shape (n,)
        Flux of the bands below 200 Hz (kick drum, bass; for downbeats).
    power : array, shape (n,)
        Mean square of the samples in each frame's window (for loudness and silence).
    """

    times: np.ndarray
    onset: np.ndarray
    low: np.ndarray
    power: np.ndarray


class OnsetStream:
    """Block-in, frame-out causal onset strength.

    Parameters
    ----------
    sr : int
        Sampling rate of the input (Hz), 8 kHz … 192 kHz.
    hop : int, optional
        Samples per frame (default ``round(sr * HOP_S)``); the window is ``4 * hop`` samples (46 ms).

    Examples
    --------
    >>> import numpy as np
    >>> stream = OnsetStream(sr=22050)
    >>> frames = stream.process(np.zeros(2048, dtype=np.float32))
    >>> frames.onset.shape, round(stream.fps, 2)
    ((8,), 86.13)
    """

    def __init__(self, *, sr: int, hop: int | None = None) -> None:
        from ictus.music.features import mel_filters

        sr = positive_int(sr, "sr")
        if not 8000 <= sr <= 192000:
            raise ParameterError(f"sr must lie in 8000..192000 Hz, got {sr}")
        self.sr = sr
        self.hop = positive_int(round(sr * HOP_S) if hop is None else hop, "hop")
        self.n_fft = 4 * self.hop
        self.fps = sr / self.hop
        self.window = (0.5 - 0.5 * np.cos(2 * np.pi * np.arange(self.n_fft) / self.n_fft)).astype(np.float32)
        self.mel_fb = mel_filters(sr=sr, n_fft=self.n_fft, n_mels=N_MELS)
        freqs = np.linspace(0.0, sr / 2.0, 1 + self.n_fft // 2)
        centres = freqs[np.argmax(self.mel_fb, axis=1)]
        self.low_bands = np.flatnonzero(centres < 200.0)
        # the mel centres rise, so the low bands are the first ones: a slice, not an index array
        self._n_low = int(self.low_bands.size)
        self._mel_fb_t = np.ascontiguousarray(
            self.mel_fb.T
        )  # (n_bins, n_mels): pw @ it is 3× faster than fb @ pw
        self._buf = np.zeros(self.n_fft - self.hop, dtype=np.float32)  # samples before the next hop
        self._n_frames = 0
        self._prev_db: np.ndarray | None = None
        self._db_max = -np.inf
        self._empty = OnsetFrames(np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0))

    def process(self, block: np.ndarray) -> OnsetFrames:
        """Feed one block of mono samples (any length); return the frames it completed.

        Vectorised over the block's frames (the running maximum and the previous frame, the only recursions,
        are a cumulative maximum and a shift); scipy's float32 FFT. 35 µs per 512-sample block at 44.1 kHz.
        """
        x = np.asarray(block, dtype=np.float32).ravel()
        if not np.isfinite(x).all():
            raise DataError("audio block contains NaN or infinite samples")
        buf = np.concatenate([self._buf, x])
        n = (buf.size - self.n_fft) // self.hop + 1 if buf.size >= self.n_fft else 0
        if n <= 0:
            self._buf = buf
            return self._empty
        if n == 1:  # the usual case (block = hop): scalar bookkeeping, no strided view
            return self._one(buf)
        step = buf.strides[0]
        frames = np.lib.stride_tricks.as_strided(buf, shape=(n, self.n_fft), strides=(self.hop * step, step))
        self._buf = buf[n * self.hop :]
        spec = scipy.fft.rfft(frames * self.window, axis=1)
        pw = spec.real * spec.real + spec.imag * spec.imag
        db = 10.0 * np.log10(np.maximum(pw @ self._mel_fb_t, 1e-10))  # (n, n_mels)
        # librosa's top_db against the loudest mel bin so far, then the positive rise over the previous frame
        top = np.maximum.accumulate(np.maximum(db.max(axis=1), self._db_max))
        self._db_max = float(top[-1])
        d = np.maximum(db, (top - TOP_DB)[:, None])
        prev = np.empty_like(d)
        prev[1:] = d[:-1]
        prev[0] = d[0] if self._prev_db is None else self._prev_db  # the very first frame has no rise
        self._prev_db = d[-1]
        flux = np.maximum(d - prev, 0.0)
        onset = flux.mean(axis=1, dtype=np.float64)
        low = flux[:, : self._n_low].mean(axis=1, dtype=np.float64) if self._n_low else np.zeros(n)
        power = np.einsum("ij,ij->i", frames, frames, dtype=np.float64) / self.n_fft
        # frame k's window ends at sample (k + 1) * hop + n_fft - hop; its centre is n_fft / 2 earlier
        k = self._n_frames + np.arange(n)
        self._n_frames += n
        times = ((k + 1) * self.hop - self.n_fft / 2) / self.sr
        return OnsetFrames(times, onset, low, power)

    def _one(self, buf: np.ndarray) -> OnsetFrames:
        """:meth:`process` when the block completes exactly one frame (the same arithmetic, on one row)."""
        frame = buf[: self.n_fft]
        self._buf = buf[self.hop :]
        spec = scipy.fft.rfft(frame * self.window)
        pw = np.abs(spec)
        pw *= pw
        db = 10.0 * np.log10(np.maximum(pw @ self._mel_fb_t, 1e-10))
        self._db_max = max(self._db_max, float(db.max()))
        d = np.maximum(db, self._db_max - TOP_DB)
        prev, self._prev_db = self._prev_db, d
        if prev is None:
            onset = low = 0.0
        else:
            flux = np.maximum(d - prev, 0.0)
            onset = float(flux.sum()) / flux.size
            low = float(flux[: self._n_low].sum()) / self._n_low if self._n_low else 0.0
        power = float(np.dot(frame, frame)) / self.n_fft
        t = ((self._n_frames + 1) * self.hop - self.n_fft / 2) / self.sr
        self._n_frames += 1
        return OnsetFrames(np.array([t]), np.array([onset]), np.array([low]), np.array([power]))
