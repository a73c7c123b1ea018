"""The arm executing its joint targets in pybullet's physics, under gravity, with its own torque limits.

Two controllers, both the PD law of paper Eq. 1 on an acceleration, turned into joint torques by the robot's
inverse dynamics (computed torque, ``τ = M(q) a + C(q, q̇) q̇ + g(q)``) and clipped to the effort limits:

* ``"joint"`` (default): ``a = κv (q̂̇ − q̇) + κp (q̂ − q)`` on every joint, with the joint targets of the planner.
* ``"cartesian"``: Eq. 1 on the hand, ``ẍ = κv (x̂̇ − ẋ) + κp (x̂ − x)``, mapped to the joints by the weighted
  damped pseudo-inverse, ``a = J⁺ (ẍ − J̇ q̇) + (I − J⁺J) (κv (q̂̇ − q̇) + κp (q̂ − q))`` (the planned posture
  in the null space).

pybullet's own joint motors are switched off; joint damping and friction of the model files stay (the
controller does not know them, as on a real robot).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import numpy as np

from ictus.errors import ParameterError
from ictus.robot.arm import Arm
from ictus.robot.ik import DAMPING, JointPlan, _dls

logger = logging.getLogger(__name__)

CONTROLLERS = ("joint", "cartesian")
#: Default gains: natural frequency 50 rad/s, critically damped (κv = 2 √κp)
KAPPA_P = 2500.0  # [1/s²]
KAPPA_V = 100.0  # [1/s]


@dataclass(frozen=True, eq=False)
class RobotRun:
    """What the simulated arm did at every control tick.

    Parameters
    ----------
    t : array, shape (n,)
        Tick times (s).
    q, qd : arrays, shape (n, n_joints)
        Measured joint angles (rad) and velocities (rad/s) at the start of each tick.
    torque : array, shape (n, n_joints)
        Commanded (clipped) joint torques (N·m).
    saturated : array of bool, shape (n, n_joints)
        Where the commanded torque hit the effort limit.
    hand : array, shape (n, 3)
        Hand position (m, base frame).
    wall_seconds, cpu_seconds : float
        Wall-clock and process CPU time of the simulation loop (physics and control, nothing else); on a
        shared machine the CPU time is what the loop costs, the wall time also holds the waiting.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    torque: np.ndarray
    saturated: np.ndarray
    hand: np.ndarray
    wall_seconds: float
    cpu_seconds: float
    controller: str
    kappa_p: float
    kappa_v: float

    @property
    def realtime_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        span = float(self.t[-1] - self.t[0]) + float(self.t[1] - self.t[0])
        return span / self.wall_seconds if self.wall_seconds > 0 else float("inf")

    @property
    def realtime_factor_cpu(self) -> float:
        """Simulated seconds per CPU second of the loop (independent of other jobs on the machine)."""
        span = float(self.t[-1] - self.t[0]) + float(self.t[1] - self.t[0])
        return span / self.cpu_seconds if self.cpu_seconds > 0 else float("inf")


def simulate_robot(
    arm: Arm,
    plan: JointPlan,
    *,
    target_position: np.ndarray | None = None,
    target_velocity: np.ndarray | None = None,
    controller: str = "joint",
    kappa_p: float = KAPPA_P,
    kappa_v: float = KAPPA_V,
) -> RobotRun:
    """Run the physics: the arm starts on the plan's first state and tracks the plan tick by tick.

    Parameters
    ----------
    arm : Arm
        A fresh arm (its world is stepped; use another one for planning and rendering).
    plan : JointPlan
        Joint targets; the tick length is the plan's sample interval.
    target_position, target_velocity : arrays, shape (n, 3), optional
        Hand targets (m, m/s), needed by ``controller="cartesian"``.
    controller : {"joint", "cartesian"}
    kappa_p, kappa_v : float
        Gains (1/s², 1/s).

    Returns
    -------
    RobotRun
    """
    if not isinstance(controller, str) or controller not in CONTROLLERS:
        raise ParameterError(f"--controller must be one of {', '.join(CONTROLLERS)}; got {controller!r}")
    if not (np.isfinite(kappa_p) and kappa_p > 0 and np.isfinite(kappa_v) and kappa_v > 0):
        raise ParameterError(f"gains must be positive, got κp={kappa_p!r}, κv={kappa_v!r}")
    cartesian = controller == "cartesian"
    if cartesian and (target_position is None or target_velocity is None):
        raise ParameterError("the Cartesian controller needs the hand's position and velocity targets")
    pb, cid, body = arm.pb, arm.client, arm.body
    t = plan.t
    n, nj = plan.q.shape
    dt = float(t[1] - t[0])
    pb.setTimeStep(dt, physicsClientId=cid)
    movable = arm.movable
    pb.setJointMotorControlArray(
        body, movable, pb.VELOCITY_CONTROL, forces=[0.0] * len(movable), physicsClientId=cid
    )
    for j in [-1, *range(pb.getNumJoints(body, physicsClientId=cid))]:
        pb.changeDynamics(
            body, j, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0, physicsClientId=cid
        )
    arm.set_state(plan.q[0], plan.qd[0])
    effort = np.concatenate([arm.limits.effort, arm.extra_effort])
    extra_rest = np.asarray(arm.extra_rest)
    qs, qds = np.empty((n, nj)), np.empty((n, nj))
    taus, hand = np.empty((n, nj)), np.empty((n, 3))
    sat = np.zeros((n, nj), dtype=bool)
    weight = (arm.limits.velocity / arm.limits.velocity.max()) ** 2
    eye = np.eye(nj)
    kp, kv = float(kappa_p), float(kappa_v)
    q_t, qd_t = plan.q, plan.qd
    jac_prev = None
    get_states, inv_dyn = pb.getJointStates, pb.calculateInverseDynamics
    set_motors, step, torque_mode = pb.setJointMotorControlArray, pb.stepSimulation, pb.TORQUE_CONTROL
    t0, c0 = time.perf_counter(), time.process_time()
    for k in range(n):
        states = get_states(body, movable, physicsClientId=cid)
        q_all = np.array([s[0] for s in states])
        qd_all = np.array([s[1] for s in states])
        q, qd = q_all[:nj], qd_all[:nj]
        x = arm.current_hand()
        acc = kv * (qd_t[k] - qd) + kp * (q_t[k] - q)
        if cartesian:
            jac = arm.jacobian(q)
            jdot_qd = np.zeros(3) if jac_prev is None else (jac - jac_prev) @ qd / dt
            jac_prev = jac
            xd = jac @ qd
            xdd = kv * (target_velocity[k] - xd) + kp * (target_position[k] - x)
            pinv = _dls(jac, DAMPING, weight)
            acc = pinv @ (xdd - jdot_qd) + (eye - pinv @ jac) @ acc
        acc_extra = kv * (0.0 - qd_all[nj:]) + kp * (extra_rest - q_all[nj:])
        acc_all = [*acc.tolist(), *acc_extra.tolist()]
        tau = np.asarray(inv_dyn(body, q_all.tolist(), qd_all.tolist(), acc_all, physicsClientId=cid))
        clipped = np.clip(tau, -effort, effort)
        set_motors(body, movable, torque_mode, forces=clipped.tolist(), physicsClientId=cid)
        step(physicsClientId=cid)
        qs[k], qds[k], hand[k] = q, qd, x
        taus[k] = clipped[:nj]
        sat[k] = np.abs(tau[:nj]) > effort[:nj]
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    run = RobotRun(
        t=t, q=qs, qd=qds, torque=taus, saturated=sat, hand=hand, wall_seconds=wall, cpu_seconds=cpu,
        controller=controller, kappa_p=kp, kappa_v=kv,
    )  # fmt: skip
    logger.info("simulated %d ticks in %.2f s (%.1f× real time)", n, wall, run.realtime_factor)
    return run
