import numpy as np
import pytest

from ictus.errors import ParameterError
from ictus.music.types import Beats
from ictus.robot.report import goal_timing, limit_violations, tracking_errors
from ictus.robot.run import run_robot


def test_goal_timing_measures_a_known_delay():
    t = np.arange(0, 4.0, 0.001)
    w = 2 * np.pi * 0.5
    target = np.column_stack([np.cos(w * t), np.sin(w * t), 0 * t])
    beats = Beats(
        times=np.arange(0.5, 3.6, 0.5), beat_in_bar=np.r_[1, 2, 3, 4, 1, 2, 3], meter=4, source="file"
    )
    np.testing.assert_allclose(goal_timing(t, target, target, beats), 0.0, atol=1e-9)
    late = np.column_stack([np.cos(w * (t - 0.0123)), np.sin(w * (t - 0.0123)), 0 * t])
    np.testing.assert_allclose(goal_timing(t, late, target, beats), 0.0123, atol=1e-4)
    assert tracking_errors(late, target).max() == pytest.approx(2 * np.sin(w * 0.0123 / 2), rel=1e-3)


def test_limit_violations_counts_ticks_and_joints():
    q = np.array([[0.0, 0.0], [1.5, 0.0], [0.0, -2.0]])
    qd = np.array([[0.0, 3.0], [0.0, 0.0], [0.0, -3.0]])
    assert limit_violations(q, qd, [-1, -1], [1, 1], [2, 2]) == {"position": 2, "velocity": 2, "total": 4}


@pytest.mark.parametrize(
    ("robot", "controller"), [("panda", "joint"), ("xarm6", "joint"), ("panda", "cartesian")]
)
def test_simulated_arm_tracks_within_limits(beat_circle, robot, controller):
    traj = beat_circle(seconds=2.0, bpm=110, radius=0.12)
    res = run_robot(traj, robot, controller=controller, rate=1000.0)
    r = res.report
    assert r["limit_violations"] == 0
    assert r["tracking_rmse_mm"] < 3.0
    assert r["goal_error_ms_median"] < 10.0
    assert r["robot"] == robot and r["engine"].startswith("pybullet")
    assert res.run.q.shape == (res.run.t.size, len(r["joint_names"]))
    # the physics, not the plan: measured joint states differ from the targets, but closely
    err = np.abs(res.run.q - res.limited.plan.q)
    assert 0 < err.max() < 0.02


def test_gravity_is_carried_by_the_joint_torques():
    """Holding still, the shoulder carries the arm's weight under gravity and nothing without it."""
    from ictus.robot.arm import Arm
    from ictus.robot.ik import JointPlan
    from ictus.robot.simulate import simulate_robot

    torques = {}
    for gravity in (True, False):
        with Arm("panda", gravity=gravity) as arm:
            n = 200
            q = np.tile(np.asarray(arm.spec.rest), (n, 1))
            zero = np.zeros_like(q)
            plan = JointPlan(
                t=np.arange(n) / 1000, q=q, qd=zero, qdd=zero, hand=np.zeros((n, 3)), residual=np.zeros(n)
            )
            run = simulate_robot(arm, plan)
            torques[gravity] = run.torque[-1]
            assert np.abs(run.q - q).max() < 1e-3
    assert abs(torques[True][1]) > 10.0  # N·m at the shoulder
    assert np.abs(torques[False]).max() < 0.5


@pytest.mark.parametrize(("kwargs", "match"), [({"rate": 50}, "--rate"), ({"controller": "qp"}, "--controller"),
                                               ({"kappa_p": -1}, "--kp"), ({"kappa_p": 1e6}, "too stiff")])  # fmt: skip
def test_bad_options(beat_circle, kwargs, match):
    with pytest.raises(ParameterError, match=match):
        run_robot(beat_circle(seconds=0.5), "panda", **kwargs)
