"""Off-screen pictures of the arm: pybullet's TinyRenderer (software, no GPU, no display) in its own world.

The camera stands in front of the robot, where the orchestra would be, a little to its left and above,
looking at the middle of the gesture plane. :meth:`RobotCamera.to_pixels` projects base-frame points with the
same matrices, so overlays (target, goal points) land on the rendered arm.
"""

from __future__ import annotations

import numpy as np

from ictus.robot.arm import Arm


class RobotCamera:
    """Renders ``robot`` at given joint angles, ``size = (width, height)`` pixels, looking at ``look_at`` (m)."""

    def __init__(
        self, robot: str, *, look_at, size: tuple[int, int] = (480, 360), distance: float = 1.55
    ) -> None:
        self.arm = Arm(robot, gravity=False)
        pb = self.arm.pb  # no floor: TinyRenderer's cost grows with the covered pixels (a floor triples it)
        self.width, self.height = (int(v) // 2 * 2 for v in size)
        target = np.array([0.5 * float(look_at[0]), 0.0, float(look_at[2])])
        eye = target + distance * np.array([np.cos(np.radians(25)), np.sin(np.radians(25)), 0.3])
        self.view = pb.computeViewMatrix(eye.tolist(), target.tolist(), [0, 0, 1])
        self.proj = pb.computeProjectionMatrixFOV(40.0, self.width / self.height, 0.05, 10.0)
        v = np.asarray(self.view).reshape(4, 4).T  # pybullet matrices are column-major
        p = np.asarray(self.proj).reshape(4, 4).T
        self._pv = p @ v

    def image(self, q: np.ndarray) -> np.ndarray:
        """RGB picture (height, width, 3) uint8 of the arm at joint angles ``q`` (rad)."""
        pb = self.arm.pb
        self.arm.set_state(np.asarray(q, dtype=np.float64))
        _, _, rgba, _, _ = pb.getCameraImage(
            self.width, self.height, self.view, self.proj, renderer=pb.ER_TINY_RENDERER,
            shadow=0, flags=pb.ER_NO_SEGMENTATION_MASK, physicsClientId=self.arm.client,
        )  # fmt: skip
        return np.asarray(rgba, dtype=np.uint8).reshape(self.height, self.width, 4)[..., :3]

    def to_pixels(self, points: np.ndarray) -> np.ndarray:
        """(row, col) pixel coordinates of base-frame points (..., 3) m, shape (..., 2)."""
        pts = np.asarray(points, dtype=np.float64)
        flat = pts.reshape(-1, 3)
        clip = np.column_stack([flat, np.ones(len(flat))]) @ self._pv.T
        ndc = clip[:, :3] / clip[:, 3:4]
        col = (ndc[:, 0] + 1) * 0.5 * self.width
        row = (1 - ndc[:, 1]) * 0.5 * self.height
        return np.column_stack([row, col]).reshape(*pts.shape[:-1], 2)

    def close(self) -> None:
        """Release the rendering world."""
        self.arm.close()
