"""Causal loudness gain for live conducting: block levels in, a C¹ gain curve out.

Each block's level (dB) drives a critically damped second-order low-pass in continuous time, held constant
over the block (zero-order hold); the loudest level so far drives a slower one. Their difference, mapped
between a floor and a ceiling and bent into [0, 1] by :func:`~ictus.music.loudness.soft_clip`, gives the gain.
A second-order filter's output is C¹ whatever its piecewise-constant input, so the gesture's velocity never
steps when the music gets louder; and the value at time ``t`` depends only on blocks that ended before ``t``.
"""

from __future__ import annotations

import math

import numpy as np

from ictus.errors import ParameterError
from ictus.music.loudness import SOFT_CLIP_WIDTH, soft_clip

#: Natural frequencies (rad/s) of the level and of the reference (loudest so far) filters.
LEVEL_OMEGA = 3.0
REFERENCE_OMEGA = 0.5
#: Block powers are averaged over about this long (s) before they drive the level filter.
POWER_AVERAGE_S = 0.4
#: Levels below this (dB full scale) count as this (digital silence would be −120 dB).
FLOOR_DBFS = -80.0


class _CriticalLowPass:
    """``y'' = ω² (u − y) − 2ω y'`` with ``u`` constant between updates; exact solution at any later time."""

    def __init__(self, omega: float) -> None:
        self.omega = float(omega)
        self.t0 = float("nan")
        self.y0 = 0.0
        self.dy0 = 0.0
        self.u = 0.0

    def at(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Value and slope at times ``t >= t0`` (earlier times are clamped to ``t0``)."""
        w = self.omega
        s = np.maximum(np.asarray(t, dtype=np.float64) - self.t0, 0.0)
        e0 = self.y0 - self.u
        c = self.dy0 + w * e0
        decay = np.exp(-w * s)
        return self.u + (e0 + c * s) * decay, (self.dy0 - w * s * c) * decay

    def at1(self, t: float) -> tuple[float, float]:
        """:meth:`at` for one time, in plain floats."""
        w = self.omega
        s = max(t - self.t0, 0.0)
        e0 = self.y0 - self.u
        c = self.dy0 + w * e0
        decay = math.exp(-w * s)
        return self.u + (e0 + c * s) * decay, (self.dy0 - w * s * c) * decay

    def update(self, t: float, u: float) -> None:
        """From time ``t`` on, the input is ``u``."""
        if math.isnan(self.t0):
            self.t0, self.y0, self.dy0, self.u = float(t), float(u), 0.0, float(u)
            return
        y, dy = self.at1(float(t))
        self.t0, self.y0, self.dy0, self.u = float(t), y, dy, float(u)


def _soft_clip1(x: float, w: float = SOFT_CLIP_WIDTH) -> tuple[float, float]:
    """:func:`~ictus.music.loudness.soft_clip` and its slope at one point, in plain floats."""
    y = min(max(x, -w), 1.0 + w)
    if y < w:
        return (y + w) ** 2 / (4 * w), (y + w) / (2 * w)
    if y > 1.0 - w:
        return 1.0 - (1.0 + w - y) ** 2 / (4 * w), (1.0 + w - y) / (2 * w)
    return y, 1.0


class CausalGain:
    """Streaming amplitude gain from the loudness of what has been heard so far.

    Parameters
    ----------
    min_gain, max_gain : float
        Gain at the quiet end and at the loud end (fraction of the learned amplitude).
    floor, ceiling : float
        Levels (dB relative to the loudest so far, smoothed) mapped to ``min_gain`` and ``max_gain``.

    Examples
    --------
    >>> g = CausalGain()
    >>> g.update(0.0, power=1e-4); g.update(0.5, power=1e-1)
    >>> value, slope = g.at(0.6)
    >>> 0.6 <= float(value) <= 1.0
    True
    """

    def __init__(
        self, *, min_gain: float = 0.6, max_gain: float = 1.0, floor: float = -30.0, ceiling: float = -3.0
    ) -> None:
        if not (0 <= min_gain <= max_gain) or not np.isfinite(max_gain):
            raise ParameterError(f"need 0 <= min_gain <= max_gain, got {min_gain!r}, {max_gain!r}")
        if not floor < ceiling:
            raise ParameterError(f"floor must be below ceiling (dB), got {floor!r}, {ceiling!r}")
        self.min_gain, self.max_gain = float(min_gain), float(max_gain)
        self.floor, self.ceiling = float(floor), float(ceiling)
        self._level = _CriticalLowPass(LEVEL_OMEGA)
        self._reference = _CriticalLowPass(REFERENCE_OMEGA)
        self._peak = -np.inf
        self._power: float | None = None
        self._t_last = float("nan")

    def update(self, t: float, *, power: float) -> None:
        """A block that ended at time ``t`` (s) had mean-square ``power``: it drives the filters from ``t`` on.

        The power is first averaged over about :data:`POWER_AVERAGE_S` (an exponential moving average, so single
        hits and the silence between clicks do not swing the level by tens of dB from one block to the next).
        """
        dt = t - self._t_last if math.isfinite(self._t_last) else 0.0
        self._t_last = t
        a = math.exp(-max(dt, 0.0) / POWER_AVERAGE_S)
        self._power = float(power) if self._power is None else a * self._power + (1 - a) * float(power)
        db = max(10.0 * math.log10(max(self._power, 1e-12)), FLOOR_DBFS)
        self._peak = max(self._peak, db)
        self._level.update(t, db)
        self._reference.update(t, self._peak)

    def at(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Gain and its time derivative (1/s) at time(s) ``t`` after the last update; (1, 0) before any."""
        if np.isnan(self._level.t0):
            t = np.asarray(t, dtype=np.float64)
            return np.full(t.shape, self.max_gain), np.zeros(t.shape)
        y, dy = self._level.at(t)
        r, dr = self._reference.at(t)
        span = self.ceiling - self.floor
        x = (y - r - self.floor) / span
        scale = self.max_gain - self.min_gain
        return self.min_gain + scale * soft_clip(x), scale * soft_clip(x, nu=1) * (dy - dr) / span

    def at_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`at` at the few times of one block, computed point by point in plain floats (the same
        formulas; numpy's per-call overhead dominates arrays this short)."""
        ts = np.asarray(t, dtype=np.float64).ravel()
        if math.isnan(self._level.t0):
            return np.full(ts.shape, self.max_gain), np.zeros(ts.shape)
        g, dg = np.empty(ts.size), np.empty(ts.size)
        span = self.ceiling - self.floor
        scale = self.max_gain - self.min_gain
        for i, ti in enumerate(ts.tolist()):
            y, dy = self._level.at1(ti)
            r, dr = self._reference.at1(ti)
            v, slope = _soft_clip1((y - r - self.floor) / span)
            g[i], dg[i] = self.min_gain + scale * v, scale * slope * (dy - dr) / span
        return g, dg
