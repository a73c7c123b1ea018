"""How well the simulated arm conducted: tracking error, goal-point timing against the music, limits.

Every metric is a pure function of the run and the targets; :func:`robot_report` gathers them into the
``robot_report.json`` document.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ictus.music.types import Beats


def tracking_errors(hand: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Euclidean distance (m) between the hand (n, 3) and its target (n, 3) at every tick."""
    return np.linalg.norm(hand - target, axis=1)


def goal_timing(t: np.ndarray, hand: np.ndarray, target: np.ndarray, beats: Beats) -> np.ndarray:
    """Signed time (s) from each beat to the robot's closest approach to that beat's goal point.

    The goal point of beat b is where the target is at the beat, ``p_b = x̂(t_b)``. The robot's goal time is the
    instant in ``t_b ± ¼`` of the shorter neighbouring beat interval where ``|x(t) − p_b|`` is smallest,
    refined between ticks by a parabola through the three samples around the minimum. Positive = the robot is
    late. Beats whose window leaves the simulated span are NaN. Shape (n_beats,).
    """
    bt = beats.times
    out = np.full(bt.size, np.nan)
    if bt.size < 2:
        return out
    ibi = np.diff(bt)
    half = 0.25 * np.minimum(np.r_[ibi[0], ibi], np.r_[ibi, ibi[-1]])
    dt = float(t[1] - t[0])
    for b, tb in enumerate(bt):
        if tb - half[b] < t[0] or tb + half[b] > t[-1]:
            continue
        goal = np.array([np.interp(tb, t, target[:, i]) for i in range(target.shape[1])])
        lo, hi = np.searchsorted(t, [tb - half[b], tb + half[b]])
        d = np.linalg.norm(hand[lo:hi] - goal, axis=1)
        k = int(np.argmin(d))
        shift = 0.0
        if 0 < k < d.size - 1:
            den = d[k - 1] - 2 * d[k] + d[k + 1]
            if den > 0:
                shift = 0.5 * (d[k - 1] - d[k + 1]) / den
        out[b] = t[lo + k] + shift * dt - tb
    return out


def limit_violations(q: np.ndarray, qd: np.ndarray, lower, upper, velocity) -> dict[str, int]:
    """Ticks × joints beyond a position limit or faster than the velocity limit (the limits themselves,
    not the planning margin)."""
    pos = int(np.sum((q < np.asarray(lower)) | (q > np.asarray(upper))))
    vel = int(np.sum(np.abs(qd) > np.asarray(velocity)))
    return {"position": pos, "velocity": vel, "total": pos + vel}


def robot_report(run, limited, arm, beats: Beats, *, engine: str) -> dict[str, Any]:
    """The robot_report.json document for a :class:`~ictus.robot.simulate.RobotRun` of a
    :class:`~ictus.robot.limits.LimitedPlan`."""
    lim = arm.limits
    err = tracking_errors(run.hand, limited.target_position)
    timing = goal_timing(run.t, run.hand, limited.target_position, beats)
    ok = timing[np.isfinite(timing)]
    peak = np.abs(run.qd).max(axis=0) / lim.velocity
    viol = limit_violations(run.q, run.qd, lim.lower, lim.upper, lim.velocity)
    span = lim.upper - lim.lower
    pos_use = np.maximum((run.q - lim.lower) / span, (lim.upper - run.q) / span).max(axis=0)
    torque = np.abs(run.torque).max(axis=0) / lim.effort
    dt = float(run.t[1] - run.t[0])
    pl = limited.placement
    return {
        "schema": "ictus.robot_report",
        "version": 1,
        "robot": arm.spec.name,
        "robot_title": arm.spec.title,
        "engine": engine,
        "controller": run.controller,
        "kappa_p": run.kappa_p,
        "kappa_v": run.kappa_v,
        "rate": 1.0 / dt,
        "duration_s": float(run.t[-1] - run.t[0] + dt),
        "tracking_rmse_mm": float(np.sqrt(np.mean(err**2)) * 1000),
        "tracking_max_mm": float(err.max() * 1000),
        "goal_error_ms_median": float(np.median(np.abs(ok)) * 1000) if ok.size else None,
        "goal_error_ms_p95": float(np.percentile(np.abs(ok), 95) * 1000) if ok.size else None,
        "goal_error_ms_mean_signed": float(np.mean(ok) * 1000) if ok.size else None,
        "goal_beats": int(ok.size),
        "joint_speed_peak_ratio": float(peak.max()),
        "joint_speed_peak_joint": int(np.argmax(peak)) + 1,
        "joint_speed_ratio": peak.tolist(),
        "planned_speed_ratio": limited.speed_ratio.tolist(),
        "planned_effort_ratio": limited.effort_ratio.tolist(),
        "limit_violations": viol["total"],
        "limit_violations_detail": viol,
        "position_range_used_max": float(pos_use.max()),
        "effort_peak_ratio": torque.tolist(),
        "effort_saturated_ticks": int(run.saturated.any(axis=1).sum()),
        "amplitude_scale": limited.amplitude_scale,
        "limit_note": limited.note,
        "placement": {"centre": list(pl.centre), "scale": pl.scale, "plane": pl.plane},
        "realtime_factor": run.realtime_factor,
        "realtime_factor_cpu": run.realtime_factor_cpu,
        "simulation_seconds": run.wall_seconds,
        "simulation_cpu_seconds": run.cpu_seconds,
        "joint_names": arm.joint_names,
        "limits": {
            "lower": lim.lower.tolist(), "upper": lim.upper.tolist(), "velocity": lim.velocity.tolist(),
            "effort": lim.effort.tolist(), "source": arm.spec.limits_source,
        },
    }  # fmt: skip
