"""One robot arm loaded into its own headless pybullet world: joint limits, forward kinematics, Jacobian.

pybullet is imported lazily (it is the ``robot`` extra); each :class:`Arm` owns a ``DIRECT`` client (no window,
no GPU), so the planner, the physics simulation and the camera never share state.
"""

from __future__ import annotations

import contextlib
import itertools
import os
import sys
from dataclasses import dataclass

import numpy as np

from ictus.errors import ParameterError
from ictus.robot.models import RobotSpec, get_robot

GRAVITY = 9.81  # [m/s²]


def import_pybullet():
    """The ``pybullet`` module (its import prints a build banner on fd 1, which is silenced)."""
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    try:
        with _quiet_stdout():
            import pybullet
    except ImportError:
        raise ParameterError(
            "the robot simulation needs pybullet; install it with: pip install 'ictus[robot]'"
        ) from None
    return pybullet


@contextlib.contextmanager
def _quiet_stdout():
    """Silence C-level writes to stdout and stderr (file descriptors 1 and 2) inside the block."""
    try:
        sys.stdout.flush()
        sys.stderr.flush()
        saved = [os.dup(1), os.dup(2)]
    except (OSError, ValueError):  # no real descriptors (e.g. captured streams): nothing to silence
        yield
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        _flush_c_stdout()
        for fd, copy in zip((1, 2), saved, strict=True):
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)


def _flush_c_stdout() -> None:
    """Flush the C library's stdout buffer (what pybullet printed is still in it when fd 1 is not a tty)."""
    import ctypes

    with contextlib.suppress(Exception):
        ctypes.CDLL(None).fflush(None)


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits, arrays of shape (n_joints,): position (rad), velocity (rad/s), effort (N·m)."""

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


class Arm:
    """A robot of :mod:`ictus.robot.models` in its own pybullet client, base fixed at the origin.

    Parameters
    ----------
    robot : str or RobotSpec
    gravity : bool
        Add gravity (−z, 9.81 m/s²) to the world.
    """

    def __init__(self, robot: str | RobotSpec, *, gravity: bool = True) -> None:
        self.spec = get_robot(robot)
        pb = self.pb = import_pybullet()
        import pybullet_data

        with _quiet_stdout():  # pybullet prints a build banner and URDF importer warnings on stdout
            self.client = pb.connect(pb.DIRECT)
        cid = self.client
        pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=cid)
        pb.setGravity(0, 0, -GRAVITY if gravity else 0.0, physicsClientId=cid)
        path = os.path.join(pybullet_data.getDataPath(), self.spec.urdf)
        flags = pb.URDF_USE_INERTIA_FROM_FILE if self.spec.inertia_from_file else 0
        with _quiet_stdout():
            self.body = pb.loadURDF(path, useFixedBase=True, flags=flags, physicsClientId=cid)
        names, movable, lower, upper, vmax, fmax = {}, [], [], [], [], []
        for j in range(pb.getNumJoints(self.body, physicsClientId=cid)):
            info = pb.getJointInfo(self.body, j, physicsClientId=cid)
            names[info[12].decode()] = j
            if info[2] in (pb.JOINT_REVOLUTE, pb.JOINT_PRISMATIC):
                movable.append(j)
                lower.append(info[8])
                upper.append(info[9])
                fmax.append(info[10])
                vmax.append(info[11])
        n = self.spec.n_joints
        self.movable = movable  # every non-fixed joint (the arm's first, then e.g. the Panda's fingers)
        self.joints = movable[:n]
        self.joint_names = [
            pb.getJointInfo(self.body, j, physicsClientId=cid)[1].decode() for j in self.joints
        ]
        self.extra = movable[n:]
        self.extra_rest = [0.5 * (lower[k] + upper[k]) for k in range(n, len(movable))]
        self.hand = names[self.spec.hand_link]
        self.limits = JointLimits(
            lower=np.array(lower[:n]),
            upper=np.array(upper[:n]),
            velocity=np.array(self.spec.velocity_limits or vmax[:n], dtype=np.float64),
            effort=np.array(self.spec.effort_limits or fmax[:n], dtype=np.float64),
        )
        self.extra_effort = np.array(fmax[n:], dtype=np.float64)
        # the link frame's origin in the link's centre-of-mass frame (getLinkState gives the latter's pose)
        inertial = pb.getLinkState(self.body, self.hand, physicsClientId=cid)
        self.hand_local = list(pb.invertTransform(inertial[2], inertial[3])[0])
        self.set_state(np.asarray(self.spec.rest, dtype=np.float64))

    @property
    def n(self) -> int:
        """Number of arm joints."""
        return len(self.joints)

    def set_state(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        """Put the arm at joint angles ``q`` (rad) and velocities ``qd`` (rad/s); extra joints at rest."""
        pb, cid = self.pb, self.client
        qd = np.zeros(self.n) if qd is None else qd
        for j, a, w in zip(self.joints, q.tolist(), qd.tolist(), strict=True):
            pb.resetJointState(self.body, j, a, w, physicsClientId=cid)
        for j, a in zip(self.extra, self.extra_rest, strict=True):
            pb.resetJointState(self.body, j, a, 0.0, physicsClientId=cid)

    def full(self, q: np.ndarray) -> list[float]:
        """Arm angles followed by the extra joints' resting values: one value per movable joint."""
        return [*q.tolist(), *self.extra_rest]

    def hand_position(self, q: np.ndarray) -> np.ndarray:
        """Forward kinematics: the hand link's origin (m) in the base frame at joint angles ``q``, shape (3,)."""
        self.set_state(q)
        return self.current_hand()

    def current_hand(self) -> np.ndarray:
        """The hand link's origin (m) at the world's current joint state, in double precision, shape (3,)."""
        pb = self.pb
        state = pb.getLinkState(
            self.body, self.hand, computeForwardKinematics=True, physicsClientId=self.client
        )
        # state[4] (the link frame) is single precision; the centre of mass pose state[0:2] is double
        return np.array(pb.multiplyTransforms(state[0], state[1], self.hand_local, (0, 0, 0, 1))[0])

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Positional Jacobian of the hand origin, shape (3, n_joints) (m/rad).

        (pybullet's ``localPosition`` is measured from the link frame's origin, tested against finite
        differences of :meth:`hand_position`.)
        """
        zeros = [0.0] * len(self.movable)
        lin, _ = self.pb.calculateJacobian(
            self.body, self.hand, [0.0, 0.0, 0.0], self.full(q), zeros, zeros, physicsClientId=self.client
        )
        return np.asarray(lin)[:, : self.n]

    def hand_reach(self) -> tuple[np.ndarray, float]:
        """Shoulder position (m, the second joint's origin at rest) and the distance to the hand at full stretch."""
        pb, cid = self.pb, self.client
        self.set_state(np.zeros(self.n))
        origins = [np.array(pb.getLinkState(self.body, j, physicsClientId=cid)[4]) for j in self.joints]
        hand = np.array(pb.getLinkState(self.body, self.hand, physicsClientId=cid)[4])
        shoulder = origins[1]
        chain = [*origins[1:], hand]
        reach = float(sum(np.linalg.norm(b - a) for a, b in itertools.pairwise(chain)))
        self.set_state(np.asarray(self.spec.rest, dtype=np.float64))
        return shoulder, reach

    def close(self) -> None:
        """Disconnect the pybullet client (idempotent)."""
        if self.client is not None:
            with contextlib.suppress(Exception):
                self.pb.disconnect(physicsClientId=self.client)
            self.client = None

    def __enter__(self) -> Arm:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
