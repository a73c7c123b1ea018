"""Dynamic movement primitives (Ijspeert et al. 2013): the rhythmic one for bars, the discrete one for open shapes.

Formulas as in pydmps 0.2 (``DMPs_rhythmic``, ``DMPs_discrete``: gains α = 25, β = α / 4, basis centres and
widths, goal, locally weighted regression of the forcing term, Euler roll-out), written here in numpy.
"""

from __future__ import annotations

from numbers import Integral
from typing import Any, ClassVar

import numpy as np
from sklearn.utils._param_validation import Interval, StrOptions

from ictus.baselines._base import dense_knots, spline_gesture
from ictus.data import Gestures
from ictus.errors import ParameterError
from ictus.learn.base import BaseGeneraliser, Progress

__all__ = ["DMPGeneraliser", "discrete_dmp", "rhythmic_dmp"]

ALPHA = 25.0  # pydmps (Schaal 2012): ay; by = ay / 4 (critically damped)
DEFAULT_N_BASIS = 20
STEPS_PER_SAMPLE = 8  # Euler steps between two samples of the roll-out


def _derivatives(y: np.ndarray, step: float, periodic: bool) -> tuple[np.ndarray, np.ndarray]:
    if periodic:  # central differences that wrap round the bar line
        dy = (np.roll(y, -1, axis=0) - np.roll(y, 1, axis=0)) / (2 * step)
        ddy = (np.roll(y, -1, axis=0) - 2 * y + np.roll(y, 1, axis=0)) / step**2
        return dy, ddy
    dy = np.gradient(y, step, axis=0)
    return dy, np.gradient(dy, step, axis=0)


def _weights(psi: np.ndarray, f_target: np.ndarray, regression: str) -> np.ndarray:
    if regression == "lwr":  # pydmps: every weight the psi-weighted average of the target (local regression)
        return (psi.T @ f_target) / (psi.sum(axis=0)[:, None] + 1e-10)
    # least squares of the normalised basis (the forcing term as the DMP evaluates it) on the target
    phi = psi / psi.sum(axis=1, keepdims=True)
    return np.linalg.lstsq(phi, f_target, rcond=None)[0]


def rhythmic_dmp(
    y: np.ndarray, n_basis: int, *, n_periods: int = 4, regression: str = "lwr"
) -> tuple[np.ndarray, np.ndarray]:
    """Fit a rhythmic DMP to one period ``y`` (n, d) and roll it out to its limit cycle.

    Phase :math:`x = 2\\pi n / N` (one bar); basis :math:`\\psi_i(x) = \\exp(h(\\cos(x - c_i) - 1))`,
    :math:`c_i = 2\\pi i / B`, :math:`h = B`; goal :math:`g = (\\min y + \\max y) / 2`; target forcing term
    :math:`f = y'' - \\alpha(\\beta(g - y) - y')` (derivatives in phase units);
    :math:`w_i = \\sum_n \\psi_i f / \\sum_n \\psi_i` (``regression="lwr"``, pydmps) or the least-squares
    weights of the normalised basis (``"least_squares"``); then :math:`y'' = \\alpha(\\beta(g - y) - y') +
    \\sum \\psi_i w_i / \\sum \\psi_i`, Euler from :math:`y_0`, ``n_periods`` periods, the last one kept.

    Returns
    -------
    position, velocity : arrays, shape (n, d)
        The last period at the sample phases; velocity per unit of phase (multiply by 2π / T for m/s).
    """
    n, d = y.shape
    step = 2 * np.pi / n
    x = np.arange(n) * step
    centres = np.arange(n_basis) * 2 * np.pi / n_basis
    h = float(n_basis)
    beta = ALPHA / 4
    goal = 0.5 * (y.min(axis=0) + y.max(axis=0))
    dy, ddy = _derivatives(y, step, periodic=True)
    f_target = ddy - ALPHA * (beta * (goal - y) - dy)
    psi = np.exp(h * (np.cos(x[:, None] - centres[None, :]) - 1))  # (n, B)
    w = _weights(psi, f_target, regression)  # (B, d)
    dt = step / STEPS_PER_SAMPLE
    n_steps = n * STEPS_PER_SAMPLE
    phases = np.arange(n_periods * n_steps) * dt
    psi_run = np.exp(h * (np.cos(phases[:, None] - centres[None, :]) - 1))
    forcing = (psi_run @ w) / psi_run.sum(axis=1, keepdims=True)
    pos, vel = _euler(y[0].copy(), np.zeros(d), goal, forcing, dt)
    last = slice((n_periods - 1) * n_steps, n_periods * n_steps, STEPS_PER_SAMPLE)
    return pos[last], vel[last]


def discrete_dmp(y: np.ndarray, n_basis: int, *, regression: str = "lwr") -> tuple[np.ndarray, np.ndarray]:
    """Fit a discrete DMP to one movement ``y`` (n, d) over canonical time [0, 1] and roll it out.

    Canonical system :math:`\\dot x = -a_x x`, :math:`a_x = 1`; centres :math:`c_i = e^{-a_x s_i}` with
    :math:`s_i` evenly spaced in [0, 1], widths :math:`h_i = B^{1.5} / c_i / a_x`; front term
    :math:`x (g - y_0)` with goal :math:`g = y_{N-1}`;
    :math:`w_i = \\sum x \\psi_i f / (\\sum x^2 \\psi_i) / (g - y_0)` (pydmps ``DMPs_discrete``,
    ``regression="lwr"``), or least squares of :math:`x \\psi_i / \\sum_j \\psi_j` on :math:`f / (g - y_0)`.

    Returns
    -------
    position, velocity : arrays, shape (n, d)
        Velocity per unit of canonical time (divide by the duration for m/s).
    """
    n, d = y.shape
    step = 1.0 / (n - 1)
    s = np.arange(n) * step
    ax = 1.0
    beta = ALPHA / 4
    centres = np.exp(-ax * np.linspace(0, 1, n_basis))
    h = n_basis**1.5 / centres / ax
    y0, goal = y[0], y[-1]
    span = np.where(np.abs(goal - y0) > 1e-12, goal - y0, 1e-12)
    dy, ddy = _derivatives(y, step, periodic=False)
    f_target = ddy - ALPHA * (beta * (goal - y) - dy)
    x = np.exp(-ax * s)
    psi = np.exp(-h[None, :] * (x[:, None] - centres[None, :]) ** 2)
    if regression == "lwr":
        w = ((x[:, None] * psi).T @ f_target) / ((x[:, None] ** 2 * psi).sum(axis=0)[:, None] + 1e-10) / span
    else:
        phi = psi / psi.sum(axis=1, keepdims=True) * x[:, None]
        w = np.linalg.lstsq(phi, f_target / span, rcond=None)[0]
    dt = step / STEPS_PER_SAMPLE
    n_steps = (n - 1) * STEPS_PER_SAMPLE + 1
    xr = np.exp(-ax * np.arange(n_steps) * dt)
    psi_run = np.exp(-h[None, :] * (xr[:, None] - centres[None, :]) ** 2)
    forcing = (psi_run @ w) / psi_run.sum(axis=1, keepdims=True) * xr[:, None] * span
    pos, vel = _euler(y0.copy(), np.zeros(d), goal, forcing, dt)
    return pos[::STEPS_PER_SAMPLE], vel[::STEPS_PER_SAMPLE]


def _euler(y: np.ndarray, dy: np.ndarray, goal: np.ndarray, forcing: np.ndarray, dt: float):
    # pydmps' step: acceleration from the current state, then velocity, then position with the new velocity
    beta = ALPHA / 4
    pos = np.empty_like(forcing)
    vel = np.empty_like(forcing)
    for i in range(forcing.shape[0]):
        pos[i] = y
        vel[i] = dy
        ddy = ALPHA * (beta * (goal - y) - dy) + forcing[i]
        dy = dy + ddy * dt
        y = y + dy * dt
    return pos, vel


class DMPGeneraliser(BaseGeneraliser):
    """A DMP fitted to the mean cycle: rhythmic (Ijspeert's periodic primitive) for bars, discrete for open shapes.

    The DMP's forcing term is linear in the demonstration, so fitting it to every cycle and averaging the weights
    equals fitting it to the mean cycle (up to the goal, which is the mean's); ictus fits the mean. Positions and
    velocities are both fitted (one DMP per channel), and the roll-out is the generalised gesture (dense spline,
    like the other baselines). No alignment: timing variation between cycles is averaged as in the mean.

    Parameters
    ----------
    n_basis : int
        Basis functions per channel (default 20).
    periodic : bool
        Rhythmic DMP and periodic spline (conducting), or discrete DMP and open spline (LASA).
    regression : {"least_squares", "lwr"}
        How the forcing-term weights are fitted: least squares of the normalised basis (default), or pydmps'
        locally weighted regression, which smooths the forcing term so much that on model 1 with 20 basis
        functions the roll-out is 24 mm RMS from the mean cycle it imitates (least squares: 0.4 mm).

    Attributes
    ----------
    position_, velocity_ : arrays, shape (n_samples, n_dims)
        The roll-out of every channel and its time derivative (per second).
    gesture_ : GeneralisedGesture
        ``method="rhythmic_dmp"`` (``"discrete_dmp"`` when not periodic).
    """

    method = "rhythmic_dmp"
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "n_basis": [Interval(Integral, 2, None, closed="left")],
        "periodic": ["boolean"],
        "regression": [StrOptions({"least_squares", "lwr"})],
    }

    def __init__(
        self, *, n_basis: int = DEFAULT_N_BASIS, periodic: bool = True, regression: str = "least_squares"
    ) -> None:
        self.n_basis = n_basis
        self.periodic = periodic
        self.regression = regression

    def _fit(self, gestures: Gestures, progress: Progress) -> None:
        periodic = bool(self.periodic)
        n = int(self.n_basis)
        if n > gestures.n_samples // 2:
            raise ParameterError(f"n_basis={n} is too many for {gestures.n_samples} samples per cycle")
        mean = np.asarray(gestures.data).mean(axis=0)
        if periodic:
            pos, vel = rhythmic_dmp(mean, n, regression=self.regression)
            vel = vel * 2 * np.pi / gestures.bar_duration  # [1/phase] * [phase/s]
        else:
            pos, vel = discrete_dmp(mean, n, regression=self.regression)
            vel = vel / float(gestures.t[-1] - gestures.t[0])
        self.position_ = pos
        self.velocity_ = vel
        self.gesture_ = spline_gesture(
            gestures,
            pos,
            dense_knots(gestures.t),
            periodic=periodic,
            method=self.method if periodic else "discrete_dmp",
            metadata={
                "n_basis": n,
                "n_cycles": gestures.n_cycles,
                "fitted_to": "mean cycle",
                "regression": self.regression,
            },
        )
