"""The robot arms ictus can drive: model files bundled with pybullet, their limits, resting posture and placement.

Every model is a URDF shipped inside the ``pybullet`` wheel (``pybullet_data``), so it installs offline with the
package. Joint position limits come from the URDF; velocity and effort limits too, except where the URDF carries
placeholders (the KUKA iiwa file says 10 rad/s and 300 N·m for every joint), which are replaced by the
manufacturer's data-sheet values and marked so.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ictus.errors import ParameterError


@dataclass(frozen=True)
class RobotSpec:
    """A robot arm: its model file, hand link, resting posture and default gesture plane.

    Parameters
    ----------
    name : str
        The ``--robot`` name.
    title : str
        Make and model, for reports.
    urdf : str
        Path of the URDF inside ``pybullet_data``.
    hand_link : str
        Link whose origin is the conducting hand (the baton's grip).
    rest : tuple of float
        Resting posture (rad), one per arm joint: the start of the inverse kinematics and its null-space target.
    centre : tuple of float
        Default centre of the gesture plane in the base frame (m; x forward, y left, z up).
    velocity_limits, effort_limits : tuple of float or None
        Data-sheet limits (rad/s, N·m) replacing the URDF's; ``None`` keeps the URDF's.
    limits_source : str
        Where the velocity and effort limits come from.
    inertia_from_file : bool
        Use the URDF's inertia tensors (``False``: pybullet derives them from the collision shapes, for files
        whose tensors are invalid).
    """

    name: str
    title: str
    urdf: str
    hand_link: str
    rest: tuple[float, ...]
    centre: tuple[float, float, float]
    velocity_limits: tuple[float, ...] | None = None
    effort_limits: tuple[float, ...] | None = None
    limits_source: str = "URDF"
    inertia_from_file: bool = True

    @property
    def n_joints(self) -> int:
        """Number of arm joints (fingers excluded)."""
        return len(self.rest)


_DEG = np.pi / 180.0

ROBOTS: dict[str, RobotSpec] = {
    spec.name: spec
    for spec in (
        RobotSpec(
            name="panda",
            title="Franka Emika Panda (7 DoF)",
            urdf="franka_panda/panda.urdf",
            hand_link="panda_grasptarget",
            rest=(0.0, -0.35, 0.0, -2.2, 0.0, 1.85, 0.785),
            centre=(0.65, 0.0, 0.45),
            inertia_from_file=False,  # the file gives every link the placeholder inertia diag(0.1) kg·m²
        ),
        RobotSpec(
            name="iiwa14",
            title="KUKA LBR iiwa 14 R820 (7 DoF)",
            urdf="kuka_iiwa/model.urdf",
            hand_link="lbr_iiwa_link_7",
            rest=(0.0, 0.45, 0.0, -1.5, 0.0, 0.9, 0.0),
            centre=(0.65, 0.0, 0.45),
            velocity_limits=tuple(v * _DEG for v in (85, 85, 100, 75, 130, 135, 135)),
            effort_limits=(320.0, 320.0, 176.0, 176.0, 110.0, 40.0, 40.0),
            limits_source="KUKA LBR iiwa 14 R820 data sheet (the URDF's 10 rad/s, 300 N·m are placeholders)",
        ),
        RobotSpec(
            name="xarm6",
            title="UFACTORY xArm 6 (6 DoF)",
            urdf="xarm/xarm6_robot.urdf",
            hand_link="link6",
            rest=(0.0, -0.3, -1.1, 0.0, 1.4, 0.0),
            centre=(0.55, 0.0, 0.3),
            limits_source="URDF (joint speeds 180 °/s as in the xArm 6 data sheet)",
            inertia_from_file=False,  # links 2 and 3 of the file have invalid inertia tensors
        ),
    )
}


def robot_names() -> list[str]:
    """The ``--robot`` names, in a fixed order."""
    return list(ROBOTS)


def get_robot(name: str | RobotSpec) -> RobotSpec:
    """The :class:`RobotSpec` called ``name``; raises :class:`ParameterError` naming the known robots."""
    if isinstance(name, RobotSpec):
        return name
    key = str(name).strip().lower()
    if key not in ROBOTS:
        raise ParameterError(f"unknown robot {name!r}; available: {', '.join(ROBOTS)} (see --robot list)")
    return ROBOTS[key]
