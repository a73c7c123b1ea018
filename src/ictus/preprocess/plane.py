"""The coronal plane from the chest rigid body, and the hand's position projected onto it (paper §3.2 step 2).

Output coordinates: x lateral (subject's right +), y vertical (up +), z depth (forward +), metres, relative to the
centroid of the chest markers, frame by frame.
"""

from __future__ import annotations

import numpy as np

from ictus._validate import as_float_array
from ictus.errors import DataError, ParameterError


def hand_centre(hand: np.ndarray) -> np.ndarray:
    """Centre of the hand rigid body: the mean of its markers.

    Parameters
    ----------
    hand : array, shape (n_frames, n_markers, 3)
        Hand markers, metres; NaN marks a drop-out.

    Returns
    -------
    array, shape (n_frames, 3)
        Mean marker position; NaN in a frame where any marker is missing (so that a missing marker does not
        shift the centre — the gap filler deals with it).
    """
    hand = as_float_array(hand, "hand markers", shape=(None, None, 3), allow_nan=True)
    return hand.mean(axis=1)


_AXES = {"x": 0, "y": 1, "z": 2}


def up_vector(up: str | np.ndarray | None) -> np.ndarray | None:
    """Lab 'up' direction from ``"z"``, ``"-y"``, a 3-vector or None (unknown)."""
    if up is None:
        return None
    if isinstance(up, str):
        name = up.strip().lower()
        sign = -1.0 if name.startswith("-") else 1.0
        axis = _AXES.get(name.lstrip("+-"))
        if axis is None:
            raise ParameterError(f"up must be one of x, y, z, -x, -y, -z or a 3-vector, got {up!r}")
        vec = np.zeros(3)
        vec[axis] = sign
        return vec
    vec = np.asarray(up, dtype=np.float64)
    if vec.shape != (3,) or not np.isfinite(vec).all() or np.linalg.norm(vec) == 0:
        raise ParameterError(f"up must be a non-zero 3-vector, got {up!r}")
    return vec / np.linalg.norm(vec)


def coronal_frame(
    chest: np.ndarray, *, hand: np.ndarray | None = None, up: str | np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Per-frame coronal plane of the chest rigid body.

    The plane is the least-squares plane of the chest markers (SVD, so more than 3 markers are fine). The
    lateral axis is chest marker 0 → marker 1 projected into the plane; the normal points to the side where
    the hand is (forward); vertical = lateral × normal. With marker 0 on the subject's left and marker 1 on
    the right, x points right and y up. If the lab's ``up`` is known and y points down on average (markers
    ordered right → left), x and y are both flipped (a half turn in the plane), so the result no longer
    depends on the marker order.

    Parameters
    ----------
    chest : array, shape (n_frames, n_markers >= 3, 3)
        Chest markers, metres; frames with NaN give NaN axes.
    hand : array, shape (n_frames, 3), optional
        Hand centre, used only to orient the normal towards the hand (its median side); without it the
        normal is ``(m2 - m0) × (m1 - m0)``.
    up : str or array (3,), optional
        The lab's vertical (``"z"`` for Qualisys/C3D-style labs, ``"y"`` for Motive), see :func:`up_vector`.

    Returns
    -------
    origin : array, shape (n_frames, 3)
        Centroid of the chest markers.
    axes : array, shape (n_frames, 3, 3)
        Rows: unit lateral, vertical and normal (depth) vectors in lab coordinates.

    Raises
    ------
    DataError
        Wrong shape, fewer than 3 markers, or collinear/coincident chest markers.
    ParameterError
        An unreadable ``up``.
    """
    chest = as_float_array(chest, "chest markers", shape=(None, None, 3), allow_nan=True)
    if chest.shape[1] < 3:
        raise DataError(
            f"the chest rigid body needs at least 3 markers to define a plane, got {chest.shape[1]}"
        )
    origin = chest.mean(axis=1)
    valid = ~np.isnan(chest).any(axis=(1, 2))
    centred = np.where(valid[:, None, None], chest - origin[:, None, :], 0.0)
    ref = np.cross(centred[:, 2] - centred[:, 0], centred[:, 1] - centred[:, 0])
    if chest.shape[1] == 3:
        # three markers: their plane exactly (10× faster than the batched SVD)
        area = np.linalg.norm(ref, axis=1)
        span = np.einsum("nmi,nmi->n", centred, centred)
        degenerate = valid & (area <= 1e-6 * np.maximum(span, 1e-300))
        normal = ref / np.where(area > 0, area, 1.0)[:, None]
    else:
        _, sv, vt = np.linalg.svd(centred, full_matrices=False)
        normal = vt[:, 2, :]
        degenerate = valid & (sv[:, 1] < 1e-6)
        # consistent sign per frame
        normal = normal * np.sign(np.einsum("ni,ni->n", normal, ref) + 1e-300)[:, None]
    if degenerate.any():
        i = int(np.argmax(degenerate))
        raise DataError(f"chest markers are collinear or coincident at frame {i}; they cannot define a plane")
    if hand is not None:
        side = np.einsum("ni,ni->n", np.asarray(hand, dtype=np.float64) - origin, normal)
        if np.isfinite(side).any() and np.nanmedian(side) < 0:
            normal = -normal
    lateral = chest[:, 1] - chest[:, 0]
    lateral = lateral - np.einsum("ni,ni->n", lateral, normal)[:, None] * normal
    lateral = lateral / np.linalg.norm(lateral, axis=1, keepdims=True)
    vertical = np.cross(lateral, normal)
    up_vec = up_vector(up)
    if up_vec is not None:
        along = vertical @ up_vec
        if np.isfinite(along).any() and np.nanmedian(along) < 0:
            lateral, vertical = -lateral, -vertical
    axes = np.stack([lateral, vertical, normal], axis=1)
    axes[~valid] = np.nan
    origin[~valid] = np.nan
    return origin, axes


def project(point: np.ndarray, origin: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """Coordinates of ``point`` (n_frames, 3) in the per-frame plane frame ``(origin, axes)``.

    Returns
    -------
    array, shape (n_frames, 3)
        x lateral, y vertical (the orthogonal projection onto the plane) and z depth (signed distance
        from the plane), metres.
    """
    return np.einsum("nij,nj->ni", axes, point - origin)


def plane_coordinates(
    hand: np.ndarray, chest: np.ndarray, *, up: str | np.ndarray | None = None
) -> np.ndarray:
    """Hand rigid-body centre in the chest's coronal frame, shape (n_frames, 3) (x, y, depth), metres.

    Examples
    --------
    >>> import numpy as np
    >>> chest = np.array([[[-0.1, 0, 0], [0.1, 0, 0], [0, 0, -0.1]]] * 2)  # lab Z-up, facing +Y
    >>> hand = np.array([[[0.2, 0.4, 0.1]] * 3] * 2)
    >>> np.round(plane_coordinates(hand, chest)[0], 3).tolist()
    [0.2, 0.133, 0.4]
    """
    centre = hand_centre(hand)
    origin, axes = coronal_frame(chest, hand=centre, up=up)
    return project(centre, origin, axes)
