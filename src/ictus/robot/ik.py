"""Inverse kinematics over a whole target path: closed-loop damped least squares with a null-space posture task.

At every control tick ``q̇ = J⁺ (x̂̇ + K (x̂ − x(q))) + (I − J⁺J) k₀ (q_rest − q)`` with the damped pseudo-inverse
``J⁺ = Jᵀ (J Jᵀ + λ² I)⁻¹``, then ``q ← clip(q + q̇ dt)`` inside the joint position limits less a margin. The
joint velocity targets are therefore the Jacobian image of the hand's velocity targets (paper Eq. 1 asks for
position *and* velocity), and the posture task keeps the redundant joints near the resting posture.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from ictus.errors import DataError
from ictus.robot.arm import Arm

logger = logging.getLogger(__name__)

#: Defaults: task gain K [1/s], posture gain k₀ [1/s], damping λ [m], position-limit margin [fraction of range]
TASK_GAIN = 100.0
POSTURE_GAIN = 2.0
DAMPING = 0.01
POSITION_MARGIN = 0.05
#: An IK residual larger than this (m) means the target is out of the arm's reach.
REACH_TOLERANCE = 0.002


@dataclass(frozen=True, eq=False)
class JointPlan:
    """Joint targets for every control tick.

    Parameters
    ----------
    t : array, shape (n,)
        Tick times (s).
    q, qd, qdd : arrays, shape (n, n_joints)
        Joint position (rad), velocity (rad/s) and acceleration (rad/s², numerical) targets.
    hand : array, shape (n, 3)
        Forward kinematics of ``q`` (m).
    residual : array, shape (n,)
        Distance between ``hand`` and the Cartesian target (m).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    hand: np.ndarray
    residual: np.ndarray


def _dls(jac: np.ndarray, damping: float, weight: np.ndarray | None = None) -> np.ndarray:
    """Damped weighted pseudo-inverse W Jᵀ (J W Jᵀ + λ² I)⁻¹, shape (n_joints, 3); W = diag(weight) or I.

    With ``weight`` = the squared velocity limits, the solution minimises Σ (q̇ᵢ / q̇ᵢ,max)²: each joint moves in
    proportion to what it can do.
    """
    jw = jac if weight is None else jac * weight
    jjt = jw @ jac.T
    jjt[np.diag_indices_from(jjt)] += damping * damping
    return np.linalg.solve(jjt, jw).T


def solve_pose(arm: Arm, target: np.ndarray, *, q_start: np.ndarray | None = None, iterations: int = 300,
               damping: float = DAMPING, margin: float = POSITION_MARGIN) -> np.ndarray:  # fmt: skip
    """Joint angles putting the hand on ``target`` (m), from ``q_start`` (default: rest), by iterated DLS."""
    rest = np.asarray(arm.spec.rest, dtype=np.float64)
    lo, hi = _bounds(arm, margin)
    q = (rest if q_start is None else np.asarray(q_start, dtype=np.float64)).copy()
    eye = np.eye(arm.n)
    for _ in range(iterations):
        e = target - arm.hand_position(q)
        jac = arm.jacobian(q)
        pinv = _dls(jac, damping)
        step = pinv @ e + (eye - pinv @ jac) @ (0.1 * (rest - q))
        q = np.clip(q + step, lo, hi)
        if np.linalg.norm(e) < 1e-6:
            break
    return q


def _bounds(arm: Arm, margin: float) -> tuple[np.ndarray, np.ndarray]:
    lim = arm.limits
    pad = margin * (lim.upper - lim.lower)
    return lim.lower + pad, lim.upper - pad


def plan_path(
    arm: Arm,
    t: np.ndarray,
    position: np.ndarray,
    velocity: np.ndarray,
    *,
    task_gain: float = TASK_GAIN,
    posture_gain: float = POSTURE_GAIN,
    damping: float = DAMPING,
    margin: float = POSITION_MARGIN,
) -> JointPlan:
    """Joint position and velocity targets that put the hand on ``position`` (n, 3) with ``velocity`` (n, 3).

    Parameters
    ----------
    arm : Arm
    t : array, shape (n,)
        Uniform tick times (s).
    position, velocity : arrays, shape (n, 3)
        Hand targets in the base frame (m, m/s).
    task_gain, posture_gain : float
        K and k₀ (1/s).
    damping : float
        λ of the damped least squares (m).
    margin : float
        Fraction of each joint's range kept free at both ends.

    Returns
    -------
    JointPlan

    Raises
    ------
    DataError
        The first target cannot be reached.
    """
    n = t.size
    dt = float(t[1] - t[0])
    stepper = ClikStepper(arm, position[0], task_gain=task_gain, posture_gain=posture_gain, damping=damping,
                          margin=margin)  # fmt: skip
    nj = arm.n
    qs, qds = np.empty((n, nj)), np.empty((n, nj))
    hand, residual = np.empty((n, 3)), np.empty(n)
    for k in range(n):
        qs[k], qds[k], hand[k], residual[k] = stepper.step(position[k], velocity[k], dt)
    qdd = np.gradient(qds, dt, axis=0)
    logger.info("planned %d ticks: residual max %.3g mm", n, residual.max() * 1e3)
    return JointPlan(t=t, q=qs, qd=qds, qdd=qdd, hand=hand, residual=residual)


class ClikStepper:
    """One control tick of the closed-loop IK at a time (what :func:`plan_path` runs over a whole piece, and what a
    live stream runs tick by tick).

    Parameters
    ----------
    arm : Arm
    start : array, shape (3,)
        The first hand target (m); the arm starts on its IK solution from the resting posture.
    task_gain, posture_gain, damping, margin :
        As in :func:`plan_path`.
    speed_limit : array, shape (n_joints,), optional
        Clip the joint velocity targets to ±speed_limit (rad/s): for streams, which cannot plan ahead.
    """

    def __init__(self, arm: Arm, start: np.ndarray, *, task_gain: float = TASK_GAIN,
                 posture_gain: float = POSTURE_GAIN, damping: float = DAMPING,
                 margin: float = POSITION_MARGIN, speed_limit: np.ndarray | None = None) -> None:  # fmt: skip
        self.arm = arm
        self.rest = np.asarray(arm.spec.rest, dtype=np.float64)
        self.lo, self.hi = _bounds(arm, margin)
        self.q = solve_pose(arm, np.asarray(start, dtype=np.float64), damping=damping, margin=margin)
        self.eye = np.eye(arm.n)
        self.weight = (arm.limits.velocity / arm.limits.velocity.max()) ** 2
        self.task_gain, self.posture_gain = float(task_gain), float(posture_gain)
        self.damping = float(damping)
        self.speed_limit = None if speed_limit is None else np.asarray(speed_limit, dtype=np.float64)
        self.clipped = 0  # ticks whose joint velocities were clipped to ``speed_limit``

    def step(self, position: np.ndarray, velocity: np.ndarray, dt: float):
        """Targets for this tick: joint angles q (rad), velocities q̇ (rad/s), the hand at q (m) and its distance
        to ``position`` (m); then the state advances by ``dt`` s."""
        q = self.q
        x = self.arm.hand_position(q)
        jac = self.arm.jacobian(q)
        e = position - x
        pinv = _dls(jac, self.damping, self.weight)
        posture = self.posture_gain * (self.rest - q)
        qd = pinv @ (velocity + self.task_gain * e) + (self.eye - pinv @ jac) @ posture
        if self.speed_limit is not None and np.any(np.abs(qd) > self.speed_limit):
            qd = np.clip(qd, -self.speed_limit, self.speed_limit)
            self.clipped += 1
        self.q = np.minimum(np.maximum(q + qd * dt, self.lo), self.hi)
        return q, qd, x, float(np.sqrt(e @ e))


def check_reach(arm: Arm, position: np.ndarray, t: np.ndarray) -> None:
    """Refuse targets beyond the arm's stretched length from its shoulder, naming the first one (DataError)."""
    shoulder, reach = arm.hand_reach()
    dist = np.linalg.norm(position - shoulder, axis=1)
    bad = np.flatnonzero(dist > 0.95 * reach)
    if bad.size:
        k = int(bad[0])
        p = ", ".join(f"{v:.3f}" for v in position[k])
        raise DataError(
            f"placement out of reach of {arm.spec.name}: at {t[k]:.2f} s the hand target ({p}) m is "
            f"{dist[k]:.3f} m from the shoulder, beyond 95 % of its {reach:.3f} m reach; move --centre closer "
            "or lower --scale"
        )
    if position[:, 2].min() < 0.05:
        k = int(np.argmin(position[:, 2]))
        raise DataError(
            f"placement out of reach of {arm.spec.name}: at {t[k]:.2f} s the hand target is "
            f"{position[k, 2]:.3f} m above the floor (< 0.05 m); raise --centre or lower --scale"
        )
