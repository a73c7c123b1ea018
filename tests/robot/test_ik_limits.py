import numpy as np
import pytest

from ictus.errors import DataError
from ictus.robot.arm import Arm
from ictus.robot.ik import plan_path
from ictus.robot.limits import plan_within_limits
from ictus.robot.placement import Placement
from ictus.robot.targets import at_rate


@pytest.fixture(scope="module")
def panda():
    with Arm("panda") as arm:
        yield arm


def test_plan_follows_the_path_within_limits_and_velocity_is_consistent(panda, beat_circle):
    traj = beat_circle(seconds=1.5, bpm=100)
    x, v = Placement(centre=(0.6, 0.0, 0.45)).apply(traj)
    t = traj.t
    plan = plan_path(panda, t, x, v)
    assert plan.residual.max() < 5e-3  # 100 Hz ticks: the closed loop lags a little
    x, v = Placement(centre=(0.6, 0.0, 0.45)).apply(traj)
    from ictus.music.types import Trajectory

    placed = Trajectory(
        t=traj.t, position=x, velocity=v, channels=tuple("abcdef"), beats=traj.beats, rate=100
    )
    t, x1, v1 = at_rate(placed, 1000.0)
    plan = plan_path(panda, t, x1, v1)
    assert plan.residual.max() < 2e-4
    lim = panda.limits
    assert np.all(plan.q >= lim.lower) and np.all(plan.q <= lim.upper)
    # joint velocity targets are the derivative of the joint position targets (Jacobian image of the hand's)
    np.testing.assert_allclose(np.gradient(plan.q, t, axis=0)[5:-5], plan.qd[5:-5], atol=2e-3)
    np.testing.assert_allclose(np.einsum("ij,nj->ni", panda.jacobian(plan.q[500]), plan.qd[500:501])[0],
                               v1[500], atol=2e-3)  # fmt: skip


def test_fast_and_large_is_scaled_down_to_the_margin(panda, beat_circle):
    traj = beat_circle(seconds=2.0, bpm=180, radius=0.1, turns=4)
    lp = plan_within_limits(panda, traj, Placement(centre=(0.6, 0.0, 0.45), scale=1.5), rate=250.0)
    assert lp.amplitude_scale < 1.0
    from ictus.robot.limits import plan_torques

    ratio = np.maximum(np.abs(lp.plan.qd).max(axis=0) / panda.limits.velocity,
                       np.abs(plan_torques(panda, lp.plan)).max(axis=0) / panda.limits.effort)  # fmt: skip
    assert ratio.max() <= 0.9 + 1e-9
    assert ratio.max() > 0.8  # scaled to the margin, not far below it
    j = lp.binding_joint + 1
    assert f"amplitude {lp.amplitude_scale:.2f}× to keep joint {j} ≤ 90% of" in lp.note


def test_refusal_names_joint_beat_and_speed(panda, beat_circle):
    traj = beat_circle(seconds=2.0, bpm=180, radius=0.1, turns=4)
    with pytest.raises(DataError, match=r"joint \d \(panda_joint\d\) would (reach [\d.]+ rad/s|need [\d.]+ N·m) at "
                                        r"beat \d+ \(bar \d+, beat \d\) at \d+\.\d\d s, over 90% of its"):  # fmt: skip
        plan_within_limits(panda, traj, Placement(centre=(0.6, 0.0, 0.45), scale=1.5), rate=250.0,
                           on_limit="refuse")  # fmt: skip


@pytest.mark.parametrize("centre", [(1.5, 0.0, 0.5), (0.5, 0.0, 0.0)])
def test_out_of_reach(panda, beat_circle, centre):
    with pytest.raises(DataError, match="placement out of reach of panda"):
        plan_within_limits(panda, beat_circle(seconds=1.0), Placement(centre=centre), rate=250.0)
