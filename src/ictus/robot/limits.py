"""Plan before moving: inverse kinematics over the whole piece, joint speeds (from the Jacobian) and torques
(inverse dynamics) against the limits, and the amplitude scaling (or the refusal) that keeps every joint within
a margin of its velocity and effort limits.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from ictus.errors import DataError, ParameterError
from ictus.music.types import Beats, Trajectory
from ictus.robot.arm import Arm
from ictus.robot.ik import REACH_TOLERANCE, JointPlan, check_reach, plan_path
from ictus.robot.placement import Placement
from ictus.robot.targets import at_rate

logger = logging.getLogger(__name__)

ON_LIMIT = ("scale", "refuse")
#: Fraction of each joint's velocity limit the plan may use.
SPEED_MARGIN = 0.9
#: Rate (Hz) of the quick plans that search the amplitude; the final plan runs at the control rate.
SEARCH_RATE = 200.0


@dataclass(frozen=True, eq=False)
class LimitedPlan:
    """A joint plan that respects the limits, and how it got there.

    Parameters
    ----------
    plan : JointPlan
        Joint targets at the control rate.
    placement : Placement
        The placement used (its ``scale`` is the requested scale times ``amplitude_scale``).
    target_position, target_velocity : arrays, shape (n, 3)
        Hand targets in the base frame at the control rate (m, m/s).
    amplitude_scale : float
        Factor applied to the requested amplitude (1 = as requested).
    speed_ratio, effort_ratio : arrays, shape (n_joints,)
        Planned peak |q̇| / velocity limit and peak |τ| / effort limit per joint (τ by inverse dynamics).
    binding_joint : int
        Index of the most loaded joint.
    note : str
        What was done, for people ("amplitude 0.82× to keep joint 4 ≤ 90 % of 2.17 rad/s").
    """

    plan: JointPlan
    placement: Placement
    target_position: np.ndarray
    target_velocity: np.ndarray
    amplitude_scale: float
    speed_ratio: np.ndarray
    effort_ratio: np.ndarray
    binding_joint: int
    note: str


def _targets(trajectory: Trajectory, placement: Placement, rate: float):
    x, v = placement.apply(trajectory)
    k = x.shape[1]
    staged = Trajectory(
        t=trajectory.t, position=x, velocity=v, channels=tuple(f"c{i}" for i in range(2 * k)),
        beats=trajectory.beats, rate=trajectory.rate,
    )  # fmt: skip
    return at_rate(staged, rate)


def _beat_label(beats: Beats, t: float) -> str:
    """'beat 23 (bar 6, beat 3) at 12.34 s' for the beat at or just before ``t`` (s)."""
    i = int(np.searchsorted(beats.times, t, side="right")) - 1
    if i < 0:
        return f"{t:.2f} s, before beat 1 (in the lead-in to the first beat)"
    bar = int(np.sum(beats.beat_in_bar[: i + 1] == 1)) or 1
    return f"beat {i + 1} (bar {bar}, beat {int(beats.beat_in_bar[i])}) at {t:.2f} s"


def plan_within_limits(
    arm: Arm,
    trajectory: Trajectory,
    placement: Placement,
    *,
    rate: float = 1000.0,
    on_limit: str = "scale",
    speed_margin: float = SPEED_MARGIN,
    **ik_options,
) -> LimitedPlan:
    """Plan the piece on ``arm``; scale the amplitude down (or refuse) where a joint would exceed
    ``speed_margin`` of its velocity limit.

    Parameters
    ----------
    arm : Arm
        The planning arm.
    trajectory : Trajectory
        The conducted targets (2-D or 3-D gesture coordinates).
    placement : Placement
        Plane, centre and requested scale.
    rate : float
        Control rate (Hz).
    on_limit : {"scale", "refuse"}
    speed_margin : float
        Allowed fraction of each velocity limit, in (0, 1].

    Returns
    -------
    LimitedPlan

    Raises
    ------
    DataError
        Out of reach, or (``on_limit="refuse"``) a joint too fast: the message names the first beat, the joint
        and its speed.
    """
    if not isinstance(on_limit, str) or on_limit not in ON_LIMIT:
        raise ParameterError(f"--on-limit must be scale or refuse, got {on_limit!r}")
    if not 0 < speed_margin <= 1:
        raise ParameterError(f"speed margin must be in (0, 1], got {speed_margin!r}")
    vmax, emax = arm.limits.velocity, arm.limits.effort
    t, x, v = _targets(trajectory, placement, SEARCH_RATE)
    check_reach(arm, x, t)
    factor = 1.0
    vmargin, emargin = speed_margin * vmax, speed_margin * emax
    for _ in range(8):  # quick plans at 200 Hz find the amplitude; the residual is judged on the accepted one
        t, x, v = _targets(trajectory, placement.with_scale(placement.scale * factor), SEARCH_RATE)
        quick = plan_path(arm, t, x, v, **ik_options)
        torque = plan_torques(arm, quick)
        speed_use, effort_use = np.abs(quick.qd) / vmargin, np.abs(torque) / emargin
        use = max(speed_use.max(), effort_use.max())
        if use > 1.0 and on_limit == "refuse":
            raise DataError(_refusal(arm, trajectory.beats, t, quick.qd, torque, speed_use, effort_use,
                                     placement.scale, speed_margin))  # fmt: skip
        if use <= 1.0:
            break
        factor *= 0.98 / use
    _check_residual(arm, quick, t, tolerance=_tolerance(SEARCH_RATE))
    for _ in range(4):
        used = placement.with_scale(placement.scale * factor)
        t, x, v = _targets(trajectory, used, rate)
        plan = plan_path(arm, t, x, v, **ik_options)
        torque = plan_torques(arm, plan)
        speed_use, effort_use = np.abs(plan.qd) / vmargin, np.abs(torque) / emargin
        if max(speed_use.max(), effort_use.max()) <= 1.0:
            _check_residual(arm, plan, t, tolerance=_tolerance(rate))
            break
        if on_limit == "refuse":
            raise DataError(_refusal(arm, trajectory.beats, t, plan.qd, torque, speed_use, effort_use,
                                     placement.scale, speed_margin))  # fmt: skip
        factor *= 0.99 / max(speed_use.max(), effort_use.max())
    else:
        raise DataError(
            f"{arm.spec.name}: no amplitude keeps the joints within {speed_margin:.0%} of their speed and "
            "effort limits here; move --centre"
        )
    peak = np.abs(plan.qd).max(axis=0) / vmax
    effort_peak = np.abs(torque).max(axis=0) / emax
    by_effort = effort_peak.max() > peak.max()
    j = int(np.argmax(effort_peak if by_effort else peak))
    what = f"{emax[j]:.3g} N·m" if by_effort else f"{vmax[j]:.2f} rad/s"
    if factor < 1.0:
        note = (
            f"amplitude {factor:.2f}× to keep joint {j + 1} ≤ {speed_margin:.0%} of {what} "
            f"(scale {placement.scale:g} → {used.scale:.3g})"
        )
    else:
        note = (
            f"amplitude as requested (scale {placement.scale:g}); most loaded joint {j + 1} at "
            f"{max(peak[j], effort_peak[j]):.0%} of {what}"
        )
    logger.info(note)
    return LimitedPlan(
        plan=plan, placement=used, target_position=x, target_velocity=v, amplitude_scale=float(factor),
        speed_ratio=peak, effort_ratio=effort_peak, binding_joint=j, note=note,
    )  # fmt: skip


def plan_torques(arm: Arm, plan: JointPlan) -> np.ndarray:
    """Joint torques (N·m) the plan needs, by inverse dynamics under gravity, shape (n, n_joints)."""
    pb, body, cid = arm.pb, arm.body, arm.client
    extra = [0.0] * len(arm.extra)
    out = np.empty_like(plan.q)
    for k in range(plan.t.size):
        tau = pb.calculateInverseDynamics(
            body, arm.full(plan.q[k]), [*plan.qd[k].tolist(), *extra], [*plan.qdd[k].tolist(), *extra],
            physicsClientId=cid,
        )  # fmt: skip
        out[k] = tau[: arm.n]
    return out


def _refusal(arm, beats, t, qd, torque, speed_use, effort_use, scale, margin) -> str:
    """The refusal message, naming the first beat where a joint goes over the margin, the joint and the value."""
    over = (speed_use > 1.0) | (effort_use > 1.0)
    k, j = np.argwhere(over)[0]
    where = _beat_label(beats, float(t[k]))
    lim = arm.limits
    if speed_use[k, j] > 1.0:
        what = (f"would reach {abs(qd[k, j]):.2f} rad/s at {where}, over {margin:.0%} of its "
                f"{lim.velocity[j]:.2f} rad/s limit (peak {speed_use[:, j].max() * margin:.0%})")  # fmt: skip
    else:
        what = (f"would need {abs(torque[k, j]):.3g} N·m at {where}, over {margin:.0%} of its "
                f"{lim.effort[j]:.3g} N·m limit (peak {effort_use[:, j].max() * margin:.0%})")  # fmt: skip
    return (
        f"{arm.spec.name} cannot conduct this at --scale {scale:g}: joint {j + 1} ({arm.joint_names[j]}) {what}; "
        "lower --scale, move --centre or use --on-limit scale"
    )


def _tolerance(rate: float) -> float:
    """Largest IK residual (m) that still counts as reached at ``rate`` Hz: the closed loop lags ∝ 1/rate."""
    return max(REACH_TOLERANCE, 2.0 / rate)


def _check_residual(arm: Arm, plan: JointPlan, t: np.ndarray, *, tolerance: float) -> None:
    bad = np.flatnonzero(plan.residual > tolerance)
    if bad.size:
        k = int(bad[0])
        at = np.flatnonzero((plan.q[k] <= arm.limits.lower + 0.051 * (arm.limits.upper - arm.limits.lower))
                            | (plan.q[k] >= arm.limits.upper - 0.051 * (arm.limits.upper - arm.limits.lower)))  # fmt: skip
        why = f" (joint {at[0] + 1} at its position limit)" if at.size else ""
        raise DataError(
            f"placement out of reach of {arm.spec.name}: at {t[k]:.2f} s the hand misses its target by "
            f"{plan.residual[k] * 1000:.1f} mm{why}; move --centre or lower --scale"
        )
