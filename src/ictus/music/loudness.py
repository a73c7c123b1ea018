"""Loudness envelope of a piece: smoothed RMS level in dB, mapped between a floor and a ceiling to [0, 1].

The gesture's amplitude follows it (paper §4: louder music, larger beats) through :meth:`Loudness.gain`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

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

    @cached_property
    def _db_curve(self):
        """Smooth curve of the dB envelope: a least-squares cubic B-spline with knots every
        :data:`GAIN_KNOT_S` seconds (C², so neither the gain nor its slope nor its curvature steps)."""
        from scipy.interpolate import make_lsq_spline

        t, db = self.t, self.db
        if t.size < 8 or t[-1] - t[0] < 2 * GAIN_KNOT_S:
            return None
        n_int = int((t[-1] - t[0]) / GAIN_KNOT_S)
        inner = np.linspace(t[0], t[-1], n_int + 1)[1:-1]
        knots = np.concatenate([[t[0]] * 4, inner, [t[-1]] * 4])
        return make_lsq_spline(t, db, knots, k=3)

    def level(self, t, *, nu: int = 0) -> np.ndarray:
        """Unclipped normalised level ``(db(t) - floor) / (ceiling - floor)`` (``nu=0``) or its time derivative
        (``nu=1``, 1/s) at times ``t`` (s): a smooth (C²) curve through the envelope, held outside it."""
        t = np.asarray(t, dtype=np.float64)
        curve = self._db_curve
        if curve is None:  # too short for a spline: the mean level, constant
            db = np.full(t.shape, float(self.db.mean()) if self.db.size else 0.0)
            return (db - self.floor) / (self.ceiling - self.floor) if nu == 0 else np.zeros(t.shape)
        tc = np.clip(t, self.t[0], self.t[-1])
        out = curve(tc, nu)
        if nu:
            out = np.where((t < self.t[0]) | (t > self.t[-1]), 0.0, out)
            return out / (self.ceiling - self.floor)
        return (out - self.floor) / (self.ceiling - self.floor)

    def gain(self, t, *, min_gain: float = 0.6, max_gain: float = 1.0, nu: int = 0) -> np.ndarray:
        """Amplitude factor at times ``t``: ``min_gain + (max_gain - min_gain) * soft_clip(level(t))``.

        The level is a least-squares cubic spline of the smoothed dB envelope (knots every 0.25 s) and
        :func:`soft_clip` bends it into [0, 1] with quadratic arcs instead of corners, so the gain is C¹ in
        time: no velocity kinks in a gesture scaled by it (the piecewise-linear, hard-clipped gain put jerk
        spikes of thousands of m/s³ into 1 kHz targets; docs/conduct.md).

        Parameters
        ----------
        t : array, shape (n,)
            Times in seconds.
        min_gain, max_gain : float
            Gain at the quietest (``value = 0``) and loudest (``value = 1``) levels; ``0 <= min_gain <= max_gain``.
        nu : {0, 1}
            0 for the gain, 1 for its time derivative (1/s).

        Returns
        -------
        array, shape (n,)
            Gains, always within ``[min_gain, max_gain]`` (or their derivatives).
        """
        if not (np.isfinite(min_gain) and np.isfinite(max_gain)) or min_gain < 0 or max_gain < min_gain:
            raise ParameterError(
                f"need 0 <= min_gain <= max_gain, got min_gain={min_gain!r}, max_gain={max_gain!r}"
            )
        if nu not in (0, 1):
            raise ParameterError(f"nu must be 0 or 1, got {nu!r}")
        x = self.level(t)
        if nu == 0:
            return np.clip(min_gain + (max_gain - min_gain) * soft_clip(x), min_gain, max_gain)
        return (max_gain - min_gain) * soft_clip(x, nu=1) * self.level(t, nu=1)

    def gain_function(self, *, min_gain: float = 0.6, max_gain: float = 1.0) -> GainFunction:
        """The C¹ gain as a callable ``g(t)`` with ``g.derivative(t)``, for :func:`ictus.conduct.adapt.adapt`."""
        return GainFunction(self, float(min_gain), float(max_gain))


@dataclass(frozen=True, eq=False)
class GainFunction:
    """``g(t)`` and ``g.derivative(t)`` of a :class:`Loudness` gain between ``min_gain`` and ``max_gain``."""

    loudness: Loudness
    min_gain: float
    max_gain: float

    def __call__(self, t) -> np.ndarray:
        return self.loudness.gain(t, min_gain=self.min_gain, max_gain=self.max_gain)

    def derivative(self, t) -> np.ndarray:
        """dg/dt (1/s) at times ``t``."""
        return self.loudness.gain(t, min_gain=self.min_gain, max_gain=self.max_gain, nu=1)


#: Knot spacing (s) of the spline through the dB envelope behind :meth:`Loudness.gain`.
GAIN_KNOT_S = 0.25
#: Width of the quadratic arcs with which :func:`soft_clip` enters its bounds (in units of the level).
SOFT_CLIP_WIDTH = 0.1


def soft_clip(x, *, width: float = SOFT_CLIP_WIDTH, nu: int = 0) -> np.ndarray:
    """Clip ``x`` to [0, 1] with C¹ corners: quadratic arcs over ``[-w, w]`` and ``[1 - w, 1 + w]``.

    ``soft_clip(x) = x`` on ``[w, 1 - w]``, 0 below ``-w``, 1 above ``1 + w``; value and slope are continuous
    everywhere (a hard clip has a slope step at 0 and 1). ``nu=1`` gives the slope.

    Examples
    --------
    >>> soft_clip(np.array([-1.0, 0.0, 0.5, 1.0, 2.0])).round(3).tolist()
    [0.0, 0.025, 0.5, 0.975, 1.0]
    """
    x = np.asarray(x, dtype=np.float64)
    w = float(width)
    lo_arc = (x > -w) & (x < w)
    hi_arc = (x > 1 - w) & (x < 1 + w)
    if nu == 0:
        out = np.clip(x, 0.0, 1.0)
        out = np.where(lo_arc, (x + w) ** 2 / (4 * w), out)
        return np.where(hi_arc, 1.0 - (1 + w - x) ** 2 / (4 * w), out)
    out = ((x >= w) & (x <= 1 - w)).astype(np.float64)
    out = np.where(lo_arc, (x + w) / (2 * w), out)
    return np.where(hi_arc, (1 + w - x) / (2 * w), out)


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
