"""PD tracking of a target trajectory by a point mass (paper Eq. 1), and the jerk of a sampled movement.

``ẍ = κv (x̂̇ − ẋ) + κp (x̂ − x)`` is linear, so it is integrated exactly for targets that are linear between
samples (first-order hold) and run as an IIR filter over the whole trajectory at once (no Python loop).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from ictus._validate import as_float_array, positive_float
from ictus.errors import DataError

logger = logging.getLogger(__name__)

#: Default gains: a natural frequency of 30 rad/s, critically damped (κv = 2 √κp).
KAPPA_P = 900.0  # [1/s²]
KAPPA_V = 60.0  # [1/s]


@dataclass(frozen=True, eq=False)
class PDResult:
    """The simulated point mass and its tracking quality.

    Parameters
    ----------
    t : array, shape (n,)
        Sample times (s).
    position, velocity, acceleration, jerk : arrays, shape (n, n_dims)
        State of the mass (m, m/s, m/s², m/s³).
    error : array, shape (n,)
        Euclidean distance to the target position (m).
    rmse, max_error : float
        Root-mean-square and largest position error (m).
    peak_jerk, rms_jerk : float
        Largest and root-mean-square jerk magnitude of the mass (m/s³).
    kappa_p, kappa_v : float
        The gains used.
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    error: np.ndarray
    rmse: float
    max_error: float
    peak_jerk: float
    rms_jerk: float
    kappa_p: float
    kappa_v: float


def _foh_matrices(kappa_p: float, kappa_v: float, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact discretisation of s' = A s + B u with u linear between samples: s₊ = Ad s + G0 u + G1 u₊."""
    from scipy.linalg import expm

    a = np.array([[0.0, 1.0], [-kappa_p, -kappa_v]])
    b = np.array([[0.0, 0.0], [kappa_p, kappa_v]])
    m = np.zeros((6, 6))
    m[:2, :2], m[:2, 2:4], m[2:4, 4:6] = a * dt, b * dt, np.eye(2)
    e = expm(m)
    ad, g1 = e[:2, :2], e[:2, 4:6]  # ∫ e^{A(dt-s)} B (s/dt) ds
    g0 = e[:2, 2:4] - g1
    return ad, g0, g1


def simulate_pd(
    t: np.ndarray,
    target_position: np.ndarray,
    target_velocity: np.ndarray,
    *,
    kappa_p: float = KAPPA_P,
    kappa_v: float = KAPPA_V,
    initial: str = "target",
) -> PDResult:
    """Track the targets with Eq. 1 for a unit point mass, every axis independently.

    Parameters
    ----------
    t : array, shape (n,)
        Uniformly spaced sample times (s), n >= 3.
    target_position, target_velocity : arrays, shape (n, n_dims)
        x̂ (m) and x̂̇ (m/s), taken as linear between samples.
    kappa_p, kappa_v : float
        Stiffness (1/s²) and damping (1/s) gains.
    initial : {"target", "rest"}
        Start on the first target (position and velocity), or at rest at the first target position.

    Returns
    -------
    PDResult

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(1000) / 1000.0
    >>> x = np.column_stack([np.sin(2 * np.pi * t)])
    >>> v = np.column_stack([2 * np.pi * np.cos(2 * np.pi * t)])
    >>> res = simulate_pd(t, x, v)
    >>> round(float(res.max_error), 3)  # m: Eq. 1 has no acceleration term, so a 1 Hz sine lags by ω²/|κp - ω² + iκvω|
    0.042
    """
    from scipy.signal import lfilter, ss2tf

    t = as_float_array(t, "t", ndim=1)
    xh = as_float_array(target_position, "target_position", ndim=2)
    vh = as_float_array(target_velocity, "target_velocity", shape=xh.shape)
    if xh.shape[0] != t.size or t.size < 3:
        raise DataError(
            f"need >= 3 samples with one target per time, got {t.size} times, {xh.shape[0]} targets"
        )
    dt = float(np.median(np.diff(t)))
    if dt <= 0 or np.abs(np.diff(t) - dt).max() > 1e-6 * max(dt, 1.0):
        raise DataError("t must be uniformly spaced and increasing for the PD simulation")
    kp, kv = positive_float(kappa_p, "kappa_p"), positive_float(kappa_v, "kappa_v")
    if not isinstance(initial, str) or initial not in ("target", "rest"):
        raise DataError(f"initial must be 'target' or 'rest', got {initial!r}")
    ad, g0, g1 = _foh_matrices(kp, kv, dt)
    # transfer functions from each state-input component w_j to position and velocity: s₊ = Ad s + w
    nums, den = [], None
    for j in range(2):
        num, den = ss2tf(ad, np.eye(2)[:, [j]], np.eye(2), np.zeros((2, 1)))
        nums.append(num)
    n, n_dims = xh.shape
    pos, vel = np.empty_like(xh), np.empty_like(xh)
    for axis in range(n_dims):
        u = np.column_stack([xh[:, axis], vh[:, axis]])  # (n, 2)
        w = u[:-1] @ g0.T + u[1:] @ g1.T  # (n-1, 2): s_{k+1} = Ad s_k + w_k
        s0 = np.array([xh[0, axis], vh[0, axis] if initial == "target" else 0.0])
        # the initial state enters as an impulse one step before: x'_{k+1} = s_k
        w_full = np.vstack([s0, w])  # (n, 2)
        state = np.zeros((n, 2))
        for j in range(2):
            for out in range(2):
                state[:, out] += lfilter(nums[j][out], den, w_full[:, j])
        # lfilter output k is x'_k = s_{k-1}; shift by one and take the last state one step further
        pos[:, axis] = np.r_[state[1:, 0], 0.0]
        vel[:, axis] = np.r_[state[1:, 1], 0.0]
        last = ad @ np.array([pos[-2, axis], vel[-2, axis]]) + w[-1]
        pos[-1, axis], vel[-1, axis] = last
    acc = kv * (vh - vel) + kp * (xh - pos)  # Eq. 1
    jerk = np.gradient(acc, t, axis=0)
    err = np.linalg.norm(pos - xh, axis=1)
    jmag = np.linalg.norm(jerk, axis=1)
    return PDResult(
        t=t,
        position=pos,
        velocity=vel,
        acceleration=acc,
        jerk=jerk,
        error=err,
        rmse=float(np.sqrt(np.mean(err**2))),
        max_error=float(err.max()),
        peak_jerk=float(jmag.max()),
        rms_jerk=float(np.sqrt(np.mean(jmag**2))),
        kappa_p=kp,
        kappa_v=kv,
    )


def jerk(t: np.ndarray, position: np.ndarray) -> np.ndarray:
    """Third time derivative of a sampled movement by repeated central differences (m/s³), shape like position.

    For a movement whose velocity jumps, the value at the jump grows like ``Δv / dt²``: compare jerks only at
    the same sampling rate.
    """
    t = as_float_array(t, "t", ndim=1)
    x = as_float_array(position, "position", ndim=2)
    if t.size < 4 or x.shape[0] != t.size:
        raise DataError(f"jerk needs >= 4 samples matching t, got {x.shape[0]} for {t.size} times")
    out = x
    for _ in range(3):
        out = np.gradient(out, t, axis=0)
    return out


def peak_jerk_near(
    t: np.ndarray, jerk_values: np.ndarray, times: np.ndarray, *, window: float = 0.05
) -> np.ndarray:
    """Largest jerk magnitude within ``±window`` s of each of ``times``, shape (n_times,) (m/s³)."""
    t = as_float_array(t, "t", ndim=1)
    mag = np.linalg.norm(np.asarray(jerk_values, dtype=np.float64).reshape(t.size, -1), axis=1)
    times = as_float_array(times, "times", ndim=1, allow_empty=True)
    lo = np.searchsorted(t, times - window)
    hi = np.searchsorted(t, times + window, side="right")
    return np.array([mag[a:b].max() if b > a else np.nan for a, b in zip(lo, hi, strict=True)])


def tempo_change_beats(beats_times: np.ndarray, *, min_change: float = 0.03) -> np.ndarray:
    """Indices of the interior beats where the inter-beat interval changes by more than ``min_change`` (relative)."""
    bt = as_float_array(beats_times, "beat times", ndim=1)
    if bt.size < 3:
        return np.zeros(0, dtype=np.int64)
    ibi = np.diff(bt)
    change = np.abs(np.diff(ibi)) / np.minimum(ibi[1:], ibi[:-1])
    return np.flatnonzero(change > min_change) + 1


def timing_jerk(
    gesture,
    beats,
    *,
    rate: float = 1000.0,
    window: float = 0.05,
    min_change: float = 0.03,
    kappa_p: float = KAPPA_P,
    kappa_v: float = KAPPA_V,
) -> dict[str, dict[str, float | int | None]]:
    """Peak jerk near tempo changes of the target and of the PD-tracked mass, for linear and smooth timing.

    Parameters
    ----------
    gesture : GeneralisedGesture
    beats : Beats
    rate : float
        Sampling rate (Hz) of the comparison; the linear map's jerk at a velocity jump grows like ``rate²``.
    window : float
        Half-width (s) of the window around each tempo-change beat.
    min_change : float
        Relative change of the inter-beat interval that counts as a tempo change.

    Returns
    -------
    dict
        ``{"linear": {...}, "smooth": {...}}`` with ``target_peak``, ``target_median`` (median over tempo changes
        of the peak target jerk, m/s³; ``None`` without tempo changes), ``robot_peak``, ``robot_median``,
        ``n_changes``, and ``target_peak_all`` / ``robot_peak_all`` over the whole piece (10 samples trimmed
        at each end, where the finite differences are one-sided).
    """
    from ictus.conduct.adapt import adapt

    idx = tempo_change_beats(beats.times, min_change=min_change)
    out: dict[str, dict[str, float | int | None]] = {}
    for timing in ("linear", "smooth"):
        traj = adapt(gesture, beats, rate=rate, timing=timing)
        j = jerk(traj.t, traj.position)
        res = simulate_pd(traj.t, traj.position, traj.velocity, kappa_p=kappa_p, kappa_v=kappa_v)
        near_t = peak_jerk_near(traj.t, j, beats.times[idx], window=window)
        near_r = peak_jerk_near(traj.t, res.jerk, beats.times[idx], window=window)
        inner = slice(10, -10)
        out[timing] = {
            "target_peak": float(np.nanmax(near_t)) if idx.size else None,
            "target_median": float(np.nanmedian(near_t)) if idx.size else None,
            "robot_peak": float(np.nanmax(near_r)) if idx.size else None,
            "robot_median": float(np.nanmedian(near_r)) if idx.size else None,
            "n_changes": int(idx.size),
            "target_peak_all": float(np.linalg.norm(j[inner], axis=1).max()),
            "robot_peak_all": float(np.linalg.norm(res.jerk[inner], axis=1).max()),
        }
    return out
