"""Human variability for the simulator: subject style, time warps, per-cycle scale and shape, drift, drop-outs.

Every function is pure: randomness comes in as a :class:`numpy.random.Generator`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator

N_HARMONICS = 3  # shape perturbations use harmonics 1..3 of the bar (0.5–1.5 Hz at 120 BPM)


@dataclass(frozen=True)
class SubjectStyle:
    """How one subject performs every model: fixed for a (subject, model) pair.

    Attributes
    ----------
    size : float
        Overall size factor of the pattern.
    aspect : float
        Extra factor on the vertical axis.
    rotation : float
        Tilt of the pattern in the coronal plane, radians.
    shape : array, shape (N_HARMONICS, 2, 2)
        Fourier coefficients (harmonic, cos/sin, x/y) of a personal smooth shape deformation, metres.
    timing : array, shape (2,)
        Amplitude (fraction of a bar) and phase (radians) of a personal periodic timing profile.
    centre : array, shape (3,)
        Pattern centre relative to the chest in the chest frame (right, up, forward), metres.
    """

    size: float
    aspect: float
    rotation: float
    shape: np.ndarray
    timing: np.ndarray
    centre: np.ndarray


def subject_style(subject: int, model: int, *, strength: float = 1.0) -> SubjectStyle:
    """Draw the style of ``subject`` performing ``model``; ``strength`` 0 gives the plain model.

    Seeded from ``(subject, model)`` only, so a subject's style does not depend on the take's seed.
    """
    rng = np.random.default_rng([20260, int(subject), int(model)])
    s = float(strength)
    size = 1.0 + s * rng.uniform(-0.15, 0.15)
    aspect = 1.0 + s * rng.uniform(-0.12, 0.12)
    rotation = s * np.deg2rad(rng.uniform(-8.0, 8.0))
    shape = (
        s * rng.normal(0.0, 0.008, size=(N_HARMONICS, 2, 2)) / np.arange(1, N_HARMONICS + 1)[:, None, None]
    )
    timing = np.array([s * rng.uniform(0.0, 0.025), rng.uniform(0, 2 * np.pi)])
    centre = np.array(
        [
            0.28 + s * rng.uniform(-0.05, 0.05),
            -0.05 + s * rng.uniform(-0.05, 0.05),
            0.38 + s * rng.uniform(-0.04, 0.04),
        ]
    )
    return SubjectStyle(
        size=size, aspect=aspect, rotation=rotation, shape=shape, timing=timing, centre=centre
    )


def style_phase(phase: np.ndarray, timing: np.ndarray, meter: int = 4) -> np.ndarray:
    """Subject's periodic timing profile: a monotone map of phase onto itself, ``phase + a sin(2πMφ + c)/(2πM)``.

    ``M`` = ``meter`` (one period per beat). With ``a < 1`` it is strictly increasing; every beat instant moves
    by the same ``a sin(c) / (2πM)`` of a bar.
    """
    amp, ph = float(timing[0]), float(timing[1])
    w = 2 * np.pi * meter
    return phase + amp * np.sin(w * phase + ph) / w


def fourier_deformation(phase: np.ndarray, coefs: np.ndarray, *, deriv: int = 0) -> np.ndarray:
    """Smooth periodic deformation of a curve.

    Parameters
    ----------
    phase : array, shape (n,)
        Template phase (bar = 1).
    coefs : array, shape (H, 2, 2) or (n, H, 2, 2)
        Fourier coefficients (harmonic, cos/sin, x/y), metres; one set or one per sample.
    deriv : {0, 1}
        1 returns the derivative with respect to phase (metres per bar).

    Returns
    -------
    array, shape (n, 2)
        x, y displacement, metres.
    """
    h = np.arange(1, coefs.shape[-3] + 1)
    arg = 2 * np.pi * phase[:, None] * h[None, :]  # (n, H)
    if deriv == 0:
        basis = np.stack([np.cos(arg), np.sin(arg)], axis=-1)  # (n, H, 2)
    else:
        w = 2 * np.pi * h[None, :]
        basis = np.stack([-w * np.sin(arg), w * np.cos(arg)], axis=-1)
    if coefs.ndim == 3:
        return np.einsum("nhc,hcd->nd", basis, coefs)
    return np.einsum("nhc,nhcd->nd", basis, coefs)


def smooth_per_bar(values: np.ndarray, bar_position: np.ndarray) -> np.ndarray:
    """Interpolate one value per bar smoothly (C2) along a continuous bar position.

    Parameters
    ----------
    values : array, shape (n_bars, ...)
        Value of each bar, attached to the middle of the bar.
    bar_position : array, shape (n,)
        Continuous position in bars (bar ``m`` spans ``[m, m + 1)``).

    Returns
    -------
    array, shape (n, ...)
        Values held constant beyond the first and last bar centres.
    """
    values = np.asarray(values, dtype=np.float64)
    n_bars = values.shape[0]
    x = np.clip(bar_position - 0.5, 0.0, n_bars - 1.0)
    if n_bars < 2:
        return np.broadcast_to(values[0], (bar_position.size, *values.shape[1:])).copy()
    return CubicSpline(np.arange(n_bars, dtype=np.float64), values, axis=0, bc_type="clamped")(x)


def gesture_clock(
    rng: np.random.Generator,
    *,
    n_bars: int,
    bar_duration: float,
    meter: int,
    warp: float,
    beat_jitter: float,
    margin_bars: int = 2,
) -> tuple[PchipInterpolator, np.ndarray]:
    """Monotone map from metronome time to the hand's gesture time (both seconds from the first downbeat).

    The hand reaches beat ``j`` ``δ_j`` seconds late, with ``δ_j ~ N(0, beat_jitter)`` independently, plus
    a smooth per-bar warp ``a_m T sin(2π u) / (2π)``, ``a_m ~ N(0, warp)`` (u the bar phase). Knots at
    every half beat are joined by a monotone PCHIP, so the map is C1 and strictly increasing.

    Returns
    -------
    clock : PchipInterpolator
        ``g = clock(tau)``.
    bar_warp : array, shape (n_bars + 2 * margin_bars,)
        The drawn ``a_m`` (bars from ``-margin_bars``).
    """
    n_sub = 2 * meter  # knots per bar (beats and half beats)
    n_total = n_bars + 2 * margin_bars
    j = np.arange(-margin_bars * n_sub, (n_bars + margin_bars) * n_sub + 1)
    tau = j * bar_duration / n_sub  # [s]
    u = (j % n_sub) / n_sub  # bar phase of each knot
    bar_warp = rng.normal(0.0, warp, size=n_total) if warp > 0 else np.zeros(n_total)
    bar_of_knot = np.clip(j // n_sub + margin_bars, 0, n_total - 1)
    offset = bar_warp[bar_of_knot] * bar_duration * np.sin(2 * np.pi * u) / (2 * np.pi)
    beat_delay = (
        rng.normal(0.0, beat_jitter, size=j.size // 2 + 1) if beat_jitter > 0 else np.zeros(j.size // 2 + 1)
    )
    delay = np.zeros(j.size)
    is_beat = j % 2 == 0
    delay[is_beat] = beat_delay[: int(is_beat.sum())]
    # half-beat knots: mean of the neighbouring beats' delays, keeps the clock smooth
    delay[~is_beat] = 0.5 * (delay[np.flatnonzero(~is_beat) - 1] + delay[np.flatnonzero(~is_beat) + 1])
    g = tau - delay + offset
    # keep it strictly increasing whatever the draw (slope at least 30 % of real time)
    min_step = 0.3 * bar_duration / n_sub
    g = g[0] + np.concatenate([[0.0], np.cumsum(np.maximum(np.diff(g), min_step))])
    return PchipInterpolator(tau, g, extrapolate=True), bar_warp


def dropout_mask(
    rng: np.random.Generator,
    *,
    n_frames: int,
    n_markers: int,
    sample_rate: float,
    rate: float,
    duration: float,
) -> np.ndarray:
    """Boolean mask (n_frames, n_markers), True where a marker is occluded.

    Drop-outs start as a Poisson process of ``rate`` per second per marker; lengths are exponential with mean
    ``duration`` seconds (at least one frame).
    """
    mask = np.zeros((n_frames, n_markers), dtype=bool)
    if rate <= 0 or duration <= 0:
        return mask
    total = n_frames / sample_rate
    n_events = rng.poisson(rate * total * n_markers)
    if n_events == 0:
        return mask
    starts = rng.integers(0, n_frames, size=n_events)
    markers = rng.integers(0, n_markers, size=n_events)
    lengths = np.maximum(1, np.round(rng.exponential(duration, size=n_events) * sample_rate)).astype(int)
    # vectorised painting of the runs with a difference array
    diff = np.zeros((n_frames + 1, n_markers), dtype=np.int64)
    np.add.at(diff, (starts, markers), 1)
    np.add.at(diff, (np.minimum(starts + lengths, n_frames), markers), -1)
    mask = np.cumsum(diff[:-1], axis=0) > 0
    return mask
