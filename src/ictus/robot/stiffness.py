"""Stiffness along the gesture from the demonstrations' spread: stiff where they agree, compliant where they vary.

The learned gesture's ``spread`` (the variance along the gesture, GMR/ProMP-style) becomes a PD gain schedule:
a robot holds the target firmly where every demonstration passed the same way and yields where they differed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ictus._validate import positive_float
from ictus.errors import DataError, ParameterError

__all__ = ["StiffnessSchedule", "stiffness_schedule"]


@dataclass(frozen=True)
class StiffnessSchedule:
    """Gains at sample times: ``t`` (n,), ``kappa_p`` (n,) in 1/s², ``kappa_v`` (n,) in 1/s (critically damped)."""

    t: np.ndarray
    kappa_p: np.ndarray
    kappa_v: np.ndarray


def stiffness_schedule(
    gesture: Any, t: Any, *, kappa_p_min: float = 100.0, kappa_p_max: float = 2500.0
) -> StiffnessSchedule:
    """PD stiffness over one bar from the gesture's position spread: low variance → stiff.

    With :math:`\\sigma(t)` the RMS position spread over the spatial channels (``gesture.std``) and
    :math:`\\sigma_{min}, \\sigma_{max}` its range over ``t``,

    .. math:: \\kappa_p(t) = \\kappa_{max} \\left(\\kappa_{min} / \\kappa_{max}\\right)^{u(t)}, \\quad
              u = (\\sigma - \\sigma_{min}) / (\\sigma_{max} - \\sigma_{min}), \\quad \\kappa_v = 2 \\sqrt{\\kappa_p}

    (geometric interpolation, so equal ratios of spread give equal ratios of stiffness; critically damped PD of
    Eq. 1). A constant spread gives :math:`\\kappa_{max}` everywhere.

    Parameters
    ----------
    gesture : GeneralisedGesture
        With a ``spread`` (learned by ictus after issue 14).
    t : array, shape (n,)
        Times in seconds.
    kappa_p_min, kappa_p_max : float
        Stiffness range in 1/s² (Eq. 1's :math:`\\kappa_p`); the most variable instant gets the minimum.

    Raises
    ------
    DataError
        The gesture has no spread.
    ParameterError
        ``kappa_p_min`` above ``kappa_p_max`` or not positive.
    """
    lo = positive_float(kappa_p_min, "kappa_p_min")
    hi = positive_float(kappa_p_max, "kappa_p_max")
    if lo > hi:
        raise ParameterError(f"kappa_p_min={lo:g} exceeds kappa_p_max={hi:g}")
    tt = np.asarray(t, dtype=np.float64).reshape(-1)
    if getattr(gesture, "spread", None) is None:
        raise DataError("the gesture carries no spread; learn it again with ictus learn")
    sd = gesture.std(tt)[:, : gesture.n_spatial]
    sigma = np.sqrt(np.sum(sd**2, axis=1))
    span = float(sigma.max() - sigma.min())
    u = (sigma - sigma.min()) / span if span > 0 else np.zeros_like(sigma)
    kappa_p = hi * (lo / hi) ** u
    return StiffnessSchedule(t=tt, kappa_p=kappa_p, kappa_v=2.0 * np.sqrt(kappa_p))


def track_with_schedule(
    target_position: Any, target_velocity: Any, schedule: StiffnessSchedule
) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 1 for a unit point mass with the gains of ``schedule`` (held over each step), every axis alike.

    Each step is the exact first-order-hold discretisation of ``robot.pd`` with that step's gains, so a constant
    schedule reproduces :func:`ictus.robot.pd.simulate_pd` (tested). Starts on the first target.

    Returns
    -------
    position, velocity : arrays, shape (n, n_dims)
    """
    from ictus._validate import as_float_array
    from ictus.robot.pd import _foh_matrices

    xh = as_float_array(target_position, "target_position", ndim=2)
    vh = as_float_array(target_velocity, "target_velocity", shape=xh.shape)
    t = schedule.t
    if t.size != xh.shape[0] or t.size < 3:
        raise DataError(f"schedule has {t.size} times, the targets {xh.shape[0]}")
    steps = np.diff(t)
    pos = np.empty_like(xh)
    vel = np.empty_like(xh)
    pos[0], vel[0] = xh[0], vh[0]
    cache: dict[tuple[float, float, float], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    for k in range(t.size - 1):
        key = (float(schedule.kappa_p[k]), float(schedule.kappa_v[k]), float(steps[k]))
        if key not in cache:
            cache[key] = _foh_matrices(*key)
        ad, g0, g1 = cache[key]
        s = np.stack([pos[k], vel[k]])  # (2, n_dims)
        u0 = np.stack([xh[k], vh[k]])
        u1 = np.stack([xh[k + 1], vh[k + 1]])
        nxt = ad @ s + g0 @ u0 + g1 @ u1
        pos[k + 1], vel[k + 1] = nxt
    return pos, vel
