"""Synthetic gestures with a known piecewise structure, for the learn tests (until/besides the simulator).

A closed polygon of ``n_strokes`` straight minimum-jerk strokes per bar: every stroke has its own direction,
so each is a distinct cluster in (position, velocity) space. Cycles are smoothly time-warped copies plus noise.
"""

from __future__ import annotations

import numpy as np

from ictus.data import CHANNELS_2D, Gestures

VIA = np.array([[0.0, 0.0], [0.0, -0.3], [-0.25, -0.2], [0.25, -0.2], [0.05, 0.1]])
FRACTIONS = np.array([0.3, 0.2, 0.25, 0.25])  # stroke durations as a share of the bar


def template(u: np.ndarray, via: np.ndarray = VIA, fractions: np.ndarray = FRACTIONS) -> np.ndarray:
    """Position (m) and velocity (m / bar) at bar phases ``u`` in [0, 1): shape (n, 4)."""
    via = np.vstack([via, via[:1]]) if not np.allclose(via[0], via[-1]) else via
    bounds = np.r_[0.0, np.cumsum(fractions)]
    bounds /= bounds[-1]
    u = np.mod(u, 1.0)
    seg = np.clip(np.searchsorted(bounds, u, side="right") - 1, 0, len(fractions) - 1)
    dur = bounds[seg + 1] - bounds[seg]
    s = (u - bounds[seg]) / dur
    shape = 10 * s**3 - 15 * s**4 + 6 * s**5
    dshape = (30 * s**2 - 60 * s**3 + 30 * s**4) / dur
    delta = via[seg + 1] - via[seg]
    pos = via[seg] + shape[:, None] * delta
    vel = dshape[:, None] * delta
    return np.c_[pos, vel]


def make_gestures(
    n_cycles: int = 20,
    n_samples: int = 200,
    bar_duration: float = 2.0,
    *,
    warp: float = 0.03,
    noise: float = 0.005,
    seed: int = 0,
) -> Gestures:
    """Warped, noisy cycles of :func:`template`; velocities in m/s, positions cycle-mean normalised."""
    rng = np.random.default_rng(seed)
    u = np.arange(n_samples) / n_samples
    data = np.empty((n_cycles, n_samples, 4))
    for c in range(n_cycles):
        a = rng.normal(scale=warp, size=2)
        # monotone smooth warp of the phase (fixed ends)
        w = (
            u
            + a[0] * np.sin(2 * np.pi * u) / (2 * np.pi) * 4
            + a[1] * np.sin(4 * np.pi * u) / (4 * np.pi) * 4
        )
        x = template(w)
        x[:, 2:] *= (1 + a[0] * 4 * np.cos(2 * np.pi * u) + a[1] * 4 * np.cos(4 * np.pi * u))[:, None]
        x[:, 2:] /= bar_duration
        x += rng.normal(scale=noise, size=x.shape) * np.r_[1, 1, 10, 10]
        data[c] = x
    data[..., :2] -= data[..., :2].mean(axis=1, keepdims=True)
    t = np.arange(n_samples) * bar_duration / n_samples
    return Gestures(
        data=data,
        t=t,
        channels=CHANNELS_2D,
        bars=np.arange(n_cycles),
        bar_duration=bar_duration,
        metadata={"synthetic": True},
    )


def truth(n_samples: int = 200, bar_duration: float = 2.0) -> np.ndarray:
    """The noise-free, unwarped template with the mean position removed, shape (n_samples, 4)."""
    u = np.arange(n_samples) / n_samples
    x = template(u)
    x[:, 2:] /= bar_duration
    x[:, :2] -= x[:, :2].mean(axis=0)
    return x


def staircase(
    n_cycles: int = 12,
    n_levels: int = 5,
    n_samples: int = 200,
    bar_duration: float = 2.0,
    *,
    jitter: int = 3,
    noise: float = 0.02,
    seed: int = 0,
) -> tuple[Gestures, np.ndarray]:
    """Piecewise-constant 4-D cycles with ``n_levels`` well-separated plateaus and 2-sample ramps between them.

    Returns the gestures and the true plateau starts (samples, shape (n_levels - 1,)) of the unjittered cycle.
    """
    rng = np.random.default_rng(seed)
    levels = rng.normal(size=(n_levels, 4))
    levels += 3 * np.arange(n_levels)[:, None] * np.array([1.0, -1.0, 0.5, 0.25])  # well apart
    fractions = rng.uniform(0.6, 1.4, size=n_levels)
    starts = np.round(np.cumsum(fractions / fractions.sum())[:-1] * n_samples).astype(int)
    data = np.empty((n_cycles, n_samples, 4))
    n = np.arange(n_samples)
    for c in range(n_cycles):
        b = starts + rng.integers(-jitter, jitter + 1, size=starts.size)
        idx = np.searchsorted(b, n, side="right")
        x = levels[idx]
        for k in b:  # 2-sample ramps
            x[k] = 0.5 * (levels[np.searchsorted(b, k, side="right") - 1] + x[k])
        data[c] = x + rng.normal(scale=noise, size=x.shape)
    t = np.arange(n_samples) * bar_duration / n_samples
    g = Gestures(
        data=data,
        t=t,
        channels=CHANNELS_2D,
        bars=np.arange(n_cycles),
        bar_duration=bar_duration,
        normalisation="none",
    )
    return g, starts


def ellipse(n_cycles: int = 40, n_samples: int = 200, bar_duration: float = 2.0) -> np.ndarray:
    """Noise-free identical cycles of an ellipse, shape (n_cycles, n_samples, 4).

    Its velocities are a linear function of its positions, so the 4-D samples span only a plane: the data
    covariance is singular (the case that made scikit-learn's DPGMM fail with a covariance collapse).
    """
    phase = 2 * np.pi * np.arange(n_samples) / n_samples
    w = 2 * np.pi / bar_duration  # [rad/s]
    cycle = np.column_stack(
        [0.2 * np.cos(phase), 0.1 * np.sin(phase), -0.2 * w * np.sin(phase), 0.1 * w * np.cos(phase)]
    )
    return np.repeat(cycle[None], n_cycles, axis=0)
