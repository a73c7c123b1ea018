"""Rigid bodies of the simulator: a chest that sways and turns a little, and a hand carrying three markers.

The lab frame is Z-up (as Qualisys and C3D files); the chest frame's columns are (right, up, forward).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

# Chest markers in the chest frame (right, up, forward), metres: left shoulder, right shoulder, sternum.
# Markers 0 → 1 run along the subject's lateral axis (left to right): the convention preprocessing uses.
CHEST_MARKERS = np.array([[-0.12, 0.05, 0.0], [0.12, 0.05, 0.0], [0.0, -0.12, 0.0]])
CHEST_MARKERS = CHEST_MARKERS - CHEST_MARKERS.mean(axis=0)  # origin = marker centroid
# Hand rigid body (right, up, forward) around its centre; they sum to zero, so the centre is their mean.
HAND_MARKERS = np.array([[0.03, 0.0, 0.0], [-0.015, 0.026, 0.0], [-0.015, -0.026, 0.01]])
HAND_MARKERS = HAND_MARKERS - HAND_MARKERS.mean(axis=0)

# chest frame axes (right, up, forward) expressed in the lab frame when the subject faces lab +Y
_BASE = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]).T  # columns: right=X, up=Z, forward=Y


def chest_pose(
    rng: np.random.Generator,
    t: np.ndarray,
    *,
    sway: float,
    rotation_deg: float,
    heading_deg: float,
    height: float = 1.35,
) -> tuple[np.ndarray, np.ndarray]:
    """Chest origin and orientation over time.

    Parameters
    ----------
    t : array, shape (n_frames,)
        Seconds.
    sway : float
        Amplitude of the chest's translation (metres), slow sinusoids of 0.1–0.4 Hz on each axis.
    rotation_deg : float
        Amplitude of the chest's slow rotation about each of its axes, degrees.
    heading_deg : float
        Fixed heading of the subject about the lab vertical, degrees (0 faces lab +Y).
    height : float
        Height of the chest origin, metres.

    Returns
    -------
    origin : array, shape (n_frames, 3)
        Lab coordinates of the chest origin, metres.
    axes : array, shape (n_frames, 3, 3)
        Orthogonal map from chest frame to lab frame (columns right, up, forward; the frame is left-handed).
    """
    freq = rng.uniform(0.1, 0.4, size=(2, 3))  # [Hz] translation, rotation
    phase = rng.uniform(0, 2 * np.pi, size=(2, 3))
    wave = np.sin(2 * np.pi * freq[:, None, :] * t[None, :, None] + phase[:, None, :])  # (2, n, 3)
    origin = np.array([0.0, 0.0, height]) + sway * wave[0]
    angles = np.deg2rad(rotation_deg) * wave[1]  # about right, up, forward (chest frame)
    heading = Rotation.from_euler("z", heading_deg, degrees=True).as_matrix()
    local = Rotation.from_rotvec(angles).as_matrix()  # (n, 3, 3) small rotations in the chest frame
    axes = heading @ _BASE @ local
    return origin, axes


def markers_from_pose(origin: np.ndarray, axes: np.ndarray, layout: np.ndarray) -> np.ndarray:
    """Marker positions (n_frames, n_markers, 3) of a rigid body with ``layout`` (n_markers, 3) in its frame."""
    return origin[:, None, :] + np.einsum("nij,mj->nmi", axes, layout)


def hand_axes(chest_axes: np.ndarray, phase: np.ndarray, *, wrist_deg: float = 10.0) -> np.ndarray:
    """Hand orientation: the chest's, turned by a wrist movement that follows the gesture phase."""
    angles = np.deg2rad(wrist_deg) * np.stack(
        [np.sin(2 * np.pi * phase), 0.5 * np.cos(2 * np.pi * phase), 0.3 * np.sin(4 * np.pi * phase)], axis=-1
    )
    return chest_axes @ Rotation.from_rotvec(angles).as_matrix()
