"""Loudness envelope of a piece: smoothed RMS level in dB, mapped between a floor and a ceiling to [0, 1].

The gesture's amplitude follows it (paper §4: louder music, larger beats) through :meth:`Loudness.gain`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ictus._validate import as_float_array, positive_float
from ictus.errors import ParameterError


@dataclass(frozen=True, eq=False)
class Loudness:
    """A loudness envelope sampled every ``hop_s`` seconds.

    Parameters
    ----------
    t : array, shape (n,)
        Frame centre times in seconds.
    value : array, shape (n,)
        Normalised loudness in [0, 1]: 0 at or below ``floor`` dB, 1 at or above ``ceiling`` dB.
    db : array, shape (n,)
        Smoothed RMS level in dB relative to the loudest smoothed frame of the piece (so ``db <= 0``).
    floor, ceiling : float
        The dB levels (relative to the loudest frame) mapped to 0 and 1.
    """

    t: np.ndarray
    value: np.ndarray
    db: np.ndarray
    floor: float
    ceiling: float

    def at(self, t) -> np.ndarray:
        """Normalised loudness in [0, 1] at times ``t`` (s), linearly interpolated, held at the ends."""
        t = np.asarray(t, dtype=np.float64)
        return np.interp(t, self.t, self.value)

    def gain(self, t, *, min_gain: float = 0.6, max_gain: float = 1.0) -> np.ndarray:
        """Amplitude factor at times ``t``: ``min_gain + (max_gain - min_gain) * value(t)``.

        Parameters
        ----------
        t : array, shape (n,)
            Times in seconds.
        min_gain, max_gain : float
            Gain at the quietest (``value = 0``) and loudest (``value = 1``) levels; ``0 <= min_gain <= max_gain``.

        Returns
        -------
        array, shape (n,)
            Gains, always within ``[min_gain, max_gain]``.
        """
        if not (np.isfinite(min_gain) and np.isfinite(max_gain)) or min_gain < 0 or max_gain < min_gain:
            raise ParameterError(
                f"need 0 <= min_gain <= max_gain, got min_gain={min_gain!r}, max_gain={max_gain!r}"
            )
        g = min_gain + (max_gain - min_gain) * self.at(t)
        return np.clip(g, min_gain, max_gain)


def loudness_envelope(
    *,
    y: np.ndarray,
    sr: int,
    hop_s: float = 0.01,
    frame_s: float = 0.05,
    smooth_s: float = 0.75,
    floor: float = -30.0,
    ceiling: float = -3.0,
) -> Loudness:
    """Compute a smoothed loudness envelope.

    RMS over ``frame_s`` windows every ``hop_s``, in dB; smoothed by a centred moving average of the power
    over ``smooth_s`` (so single drum hits do not make the gesture twitch); then expressed relative to the
    loudest smoothed frame and mapped linearly from ``[floor, ceiling]`` dB onto ``[0, 1]`` with clipping.

    Parameters
    ----------
    y : array, shape (n_samples,) or (n_channels, n_samples)
        Audio samples.
    sr : int
        Sampling rate in Hz.
    hop_s : float
        Envelope step in seconds (default 10 ms).
    frame_s : float
        RMS window in seconds (default 50 ms).
    smooth_s : float
        Moving-average length in seconds (default 0.75 s, about one beat); 0 disables smoothing.
    floor, ceiling : float
        Levels in dB relative to the loudest smoothed frame that map to 0 and 1 (``floor < ceiling <= 0``;
        defaults −30 dB and −3 dB).

    Returns
    -------
    Loudness

    Raises
    ------
    ParameterError
        For non-positive ``sr``/``hop_s``/``frame_s``, negative ``smooth_s`` or ``floor >= ceiling``.
    DataError
        If ``y`` is empty or not finite.

    Examples
    --------
    >>> import numpy as np
    >>> sr = 8000
    >>> t = np.arange(4 * sr) / sr
    >>> y = np.sin(2 * np.pi * 220 * t) * np.linspace(0.01, 1, t.size)
    >>> env = loudness_envelope(y=y, sr=sr)
    >>> bool(env.value[0] < env.value[-1])
    True
    """
    sr = positive_float(sr, "sr")
    hop_s = positive_float(hop_s, "hop_s")
    frame_s = positive_float(frame_s, "frame_s")
    if not np.isfinite(smooth_s) or smooth_s < 0:
        raise ParameterError(f"smooth_s must be >= 0 seconds, got {smooth_s!r}")
    if not (np.isfinite(floor) and np.isfinite(ceiling)) or floor >= ceiling:
        raise ParameterError(f"floor must be below ceiling (dB), got floor={floor!r}, ceiling={ceiling!r}")
    y = np.asarray(y)
    if y.dtype not in (np.float32, np.float64):  # float audio is used as it is (no float64 copy)
        y = as_float_array(y, "audio samples")
    elif y.size == 0 or not np.isfinite(y).all():
        as_float_array(y, "audio samples")  # raises the DataError naming the problem
    if y.ndim == 2:
        y = y.mean(axis=0, dtype=np.float64)
    if y.ndim != 1:
        raise ParameterError(f"audio samples must have shape (n,) or (n_channels, n), got {y.shape}")
    hop = max(1, round(hop_s * sr))
    frame = max(hop, round(frame_s * sr))
    # frame power by a cumulative sum: mean of y² over [centre - frame/2, centre + frame/2)
    centres = np.arange(0, y.size, hop)
    lo = np.clip(centres - frame // 2, 0, y.size)
    hi = np.clip(centres + frame - frame // 2, 0, y.size)
    frame_power = (_cumulative_power_at(y, hi) - _cumulative_power_at(y, lo)) / np.maximum(hi - lo, 1)
    if smooth_s > 0:
        k = max(1, round(smooth_s / (hop / sr)))
        if k > 1:
            pad = k // 2
            padded = np.pad(frame_power, (pad, k - 1 - pad), mode="edge")
            c = np.concatenate([[0.0], np.cumsum(padded)])
            frame_power = (c[k:] - c[:-k]) / k
    db = 10.0 * np.log10(np.maximum(frame_power, 1e-12))
    db = db - db.max()
    value = np.clip((db - floor) / (ceiling - floor), 0.0, 1.0)
    return Loudness(t=centres / sr, value=value, db=db, floor=float(floor), ceiling=float(ceiling))


def _cumulative_power_at(y: np.ndarray, idx: np.ndarray, *, block: int = 1 << 18) -> np.ndarray:
    """``Σ y[:i]²`` (float64) at each index ``i`` of the sorted array ``idx``, shape (n_idx,).

    The running sum is carried block by block, so no float64 copy of the whole signal is made (a 3-minute
    piece would need four 32 MB arrays otherwise).
    """
    out = np.zeros(idx.size)
    total = 0.0
    for a in range(0, y.size, block):
        b = min(y.size, a + block)
        i0, i1 = np.searchsorted(idx, [a + 1, b + 1])  # indices in (a, b]
        c = np.cumsum(np.square(y[a:b], dtype=np.float64))
        c += total
        out[i0:i1] = c[idx[i0:i1] - a - 1]
        total = float(c[-1])
    return out
