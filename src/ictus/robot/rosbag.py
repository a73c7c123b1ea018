"""A ROS 2 bag of what the robot is to do: one ``trajectory_msgs/msg/JointTrajectory`` per control tick and the hand
targets as ``geometry_msgs/msg/PoseStamped``, written with ``rosbags`` (MCAP storage; no ROS installation).

Each JointTrajectory message holds one point, the joint position and velocity targets of that tick with
``time_from_start = 0``, stamped with the tick's time (the stream a joint controller follows); the hand target is
stamped at the same time, in the frame of the robot's base (``base_link``). Time 0 of the piece is stamped as
``stamp_offset`` (default 0 ns), so the bag's clock is the music's.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from ictus.errors import ParameterError

JOINT_TOPIC = "/ictus/joint_trajectory"
HAND_TOPIC = "/ictus/hand_target"
FRAME = "base_link"


def _rosbags():
    try:
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise ParameterError(
            "writing ROS 2 bags needs rosbags; install it with: pip install 'ictus[robot]'"
        ) from None
    return Writer, StoragePlugin, get_typestore(Stores.ROS2_HUMBLE)


def write_bag(
    path: str | os.PathLike,
    t: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    hand: np.ndarray,
    *,
    joint_names: list[str],
    stamp_offset_ns: int = 0,
) -> Path:
    """Write the bag folder ``path`` (replaced as a whole, atomically).

    Parameters
    ----------
    t : array, shape (n,)
        Tick times (s).
    q, qd : arrays, shape (n, n_joints)
        Joint position (rad) and velocity (rad/s) targets.
    hand : array, shape (n, 3)
        Hand position targets (m) in the base frame.
    joint_names : list of str
    """
    writer_cls, plugin, ts = _rosbags()
    m = ts.types
    Header, Time = m["std_msgs/msg/Header"], m["builtin_interfaces/msg/Time"]
    Duration = m["builtin_interfaces/msg/Duration"]
    Traj, Point = m["trajectory_msgs/msg/JointTrajectory"], m["trajectory_msgs/msg/JointTrajectoryPoint"]
    Pose, PoseStamped = m["geometry_msgs/msg/Pose"], m["geometry_msgs/msg/PoseStamped"]
    P, Q = m["geometry_msgs/msg/Point"], m["geometry_msgs/msg/Quaternion"]
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp_parent = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    tmp = tmp_parent / target.name
    zero = Duration(sec=0, nanosec=0)
    empty = np.zeros(0)
    names = list(joint_names)
    stamps = stamp_offset_ns + np.round(np.asarray(t) * 1e9).astype(np.int64)
    try:
        with writer_cls(tmp, version=8, storage_plugin=plugin.MCAP) as writer:
            cj = writer.add_connection(JOINT_TOPIC, Traj.__msgtype__, typestore=ts)
            ch = writer.add_connection(HAND_TOPIC, PoseStamped.__msgtype__, typestore=ts)
            ser = ts.serialize_cdr
            orient = Q(x=0.0, y=0.0, z=0.0, w=1.0)
            for k, ns in enumerate(stamps.tolist()):
                stamp = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
                header = Header(stamp=stamp, frame_id=FRAME)
                point = Point(positions=q[k], velocities=qd[k], accelerations=empty, effort=empty,
                              time_from_start=zero)  # fmt: skip
                writer.write(
                    cj, ns, ser(Traj(header=header, joint_names=names, points=[point]), Traj.__msgtype__)
                )
                pose = Pose(position=P(x=float(hand[k, 0]), y=float(hand[k, 1]), z=float(hand[k, 2])),
                            orientation=orient)  # fmt: skip
                writer.write(ch, ns, ser(PoseStamped(header=header, pose=pose), PoseStamped.__msgtype__))
        for item in [tmp, *tmp.rglob("*")]:
            item.chmod(0o755 if item.is_dir() else 0o644)
        if target.exists():
            shutil.rmtree(target)
        os.replace(tmp, target)
    finally:
        shutil.rmtree(tmp_parent, ignore_errors=True)
    return target


def read_bag(path: str | os.PathLike) -> dict[str, list]:
    """Messages of the bag by topic: ``{topic: [(timestamp_ns, message), …]}`` (for tests and tools)."""
    from rosbags.rosbag2 import Reader

    _, _, ts = _rosbags()
    out: dict[str, list] = {}
    with Reader(Path(path)) as reader:
        for conn, stamp, raw in reader.messages():
            out.setdefault(conn.topic, []).append((stamp, ts.deserialize_cdr(raw, conn.msgtype)))
    return out
