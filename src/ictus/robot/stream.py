"""Joint targets for a live stream: a sink of control ticks (``tick(t, position, velocity)``) that runs one
closed-loop IK step per tick and hands the joint position and velocity targets on.

A stream cannot plan the piece ahead, so where the off-line command scales the amplitude, the stream clips each
joint velocity target to ``speed_margin`` × its limit (and counts the clipped ticks). What it sent can be kept
and written as the same ROS 2 bag as ``ictus robot`` writes.
"""

from __future__ import annotations

import os
from collections.abc import Callable

import numpy as np

from ictus.robot.placement import Placement

Send = Callable[[float, np.ndarray, np.ndarray], None]


class JointStream:
    """Turns hand targets (gesture coordinates) into joint targets of ``robot`` tick by tick.

    Parameters
    ----------
    robot : str
        A robot of :mod:`ictus.robot.models`.
    placement : Placement, optional
        Default: the robot's centre, scale 1, frontal plane.
    origin : array, shape (k,), optional
        The gesture's centre (the pattern centre; default 0).
    send : callable(t, q, qd), optional
        Called with every tick's joint targets (rad, rad/s), e.g. an OSC sender.
    record : bool
        Keep every tick for :meth:`write_bag`.
    speed_margin : float
        Fraction of each velocity limit the targets may use.
    """

    def __init__(self, robot: str, *, placement: Placement | None = None, origin=None, send: Send | None = None,
                 record: bool = False, speed_margin: float = 0.9) -> None:  # fmt: skip
        from ictus.robot.arm import Arm
        from ictus.robot.models import get_robot

        self.spec = get_robot(robot)
        self.placement = placement or Placement(centre=self.spec.centre)
        self.origin = origin
        self.send = send
        self.arm = Arm(self.spec)
        self.speed_limit = speed_margin * self.arm.limits.velocity
        self.stepper = None
        self.last_t: float | None = None
        self.record = record
        self.rows: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []
        self.n_ticks = 0

    @property
    def clipped(self) -> int:
        """Ticks whose joint velocity targets were clipped to the margin."""
        return 0 if self.stepper is None else self.stepper.clipped

    def tick(self, t: float, position: np.ndarray, velocity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint targets (q, q̇) for the hand target at time ``t`` (s); also sent and recorded."""
        from ictus.robot.ik import ClikStepper

        x, v = self.placement.map(position, velocity, self.origin)
        if self.stepper is None:
            self.stepper = ClikStepper(self.arm, x, speed_limit=self.speed_limit)
        dt = 0.0 if self.last_t is None else max(float(t) - self.last_t, 0.0)
        if dt > 0:  # advance the previous tick's state to this one
            self.stepper.q = np.clip(self.stepper.q + self._qd * dt, self.stepper.lo, self.stepper.hi)
        q, qd, _, _ = self.stepper.step(x, v, 0.0)
        self._qd = qd
        self.last_t = float(t)
        self.n_ticks += 1
        if self.send is not None:
            self.send(float(t), q, qd)
        if self.record:
            self.rows.append((float(t), q, qd, x))
        return q, qd

    def beat(self, event) -> None:  # the live sink protocol; beats change nothing here
        """Beats need no action: timing is in the ticks."""

    def tempo(self, bpm: float) -> None:
        """Tempo changes need no action."""

    def write_bag(self, path: str | os.PathLike):
        """The recorded ticks as the ROS 2 bag of ``ictus robot`` (JointTrajectory + PoseStamped)."""
        from ictus.errors import DataError
        from ictus.robot.rosbag import write_bag

        if not self.rows:
            raise DataError("no tick was recorded; create the stream with record=True")
        t = np.array([r[0] for r in self.rows])
        q, qd, x = (np.array([r[i] for r in self.rows]) for i in (1, 2, 3))
        return write_bag(path, t, q, qd, x, joint_names=self.arm.joint_names)

    def close(self) -> None:
        """Release the IK world."""
        self.arm.close()
