import numpy as np

from ictus.robot.rosbag import HAND_TOPIC, JOINT_TOPIC, read_bag, write_bag


def test_bag_round_trip_one_point_per_tick(tmp_path):
    n = 250
    t = np.arange(n) / 1000.0
    rng = np.random.default_rng(0)
    q, qd, hand = rng.normal(size=(n, 7)), rng.normal(size=(n, 7)), rng.normal(size=(n, 3))
    path = write_bag(tmp_path / "bag", t, q, qd, hand, joint_names=[f"j{i}" for i in range(7)])
    assert (path / "metadata.yaml").is_file() and any(path.glob("*.mcap"))
    msgs = read_bag(path)
    traj, poses = msgs[JOINT_TOPIC], msgs[HAND_TOPIC]
    assert len(traj) == len(poses) == n
    for k in (0, 17, n - 1):
        stamp, m = traj[k]
        assert stamp == round(t[k] * 1e9)
        assert m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == stamp
        assert len(m.points) == 1 and list(m.joint_names) == [f"j{i}" for i in range(7)]
        np.testing.assert_array_equal(m.points[0].positions, q[k])
        np.testing.assert_array_equal(m.points[0].velocities, qd[k])
        p = poses[k][1].pose.position
        np.testing.assert_array_equal([p.x, p.y, p.z], hand[k])
        assert poses[k][1].header.frame_id == "base_link"
    # rewriting replaces the bag as a whole
    write_bag(path, t[:10], q[:10], qd[:10], hand[:10], joint_names=[f"j{i}" for i in range(7)])
    assert len(read_bag(path)[JOINT_TOPIC]) == 10
