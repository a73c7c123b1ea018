import numpy as np

from ictus.robot.arm import Arm
from ictus.robot.ik import plan_path
from ictus.robot.placement import Placement
from ictus.robot.rosbag import JOINT_TOPIC, read_bag
from ictus.robot.stream import JointStream


def test_stream_gives_the_planners_joint_targets_tick_by_tick(beat_circle, tmp_path):
    traj = beat_circle(seconds=0.5, rate=500.0)
    placement = Placement(centre=(0.6, 0.0, 0.45))
    sent = []
    stream = JointStream("panda", placement=placement, record=True, send=lambda t, q, qd: sent.append(t))
    try:
        for t, p, v in zip(traj.t, traj.position, traj.velocity, strict=True):
            stream.tick(t, p, v)
        x, v = placement.apply(traj)
        with Arm("panda") as arm:
            plan = plan_path(arm, traj.t, x, v)
        q = np.array([r[1] for r in stream.rows])
        np.testing.assert_allclose(q, plan.q, atol=1e-9)
        assert sent == traj.t.tolist() and stream.clipped == 0
        stream.write_bag(tmp_path / "bag")
        assert len(read_bag(tmp_path / "bag")[JOINT_TOPIC]) == traj.t.size
    finally:
        stream.close()


def test_stream_clips_joint_speeds_it_cannot_plan_away(beat_circle):
    traj = beat_circle(seconds=0.5, rate=500.0, bpm=180, turns=4, radius=0.15)
    stream = JointStream("panda", placement=Placement(centre=(0.6, 0.0, 0.45)))
    try:
        qds = np.array(
            [stream.tick(t, p, v)[1] for t, p, v in zip(traj.t, traj.position, traj.velocity, strict=True)]
        )
        assert stream.clipped > 0
        assert np.all(np.abs(qds) <= 0.9 * stream.arm.limits.velocity + 1e-12)
    finally:
        stream.close()
