"""The chest's frame and the lab's vertical (paper §3.2 step 2): which way is up, and a frame the chest can carry.

:func:`resolve_up` chooses the vertical (declared, checked by the body, detected from the chest or given);
:func:`chest_frame` builds the per-frame coronal frame, from the chest's plane when it can carry one and from the
shoulder line and the vertical when it cannot (markers nearly collinear, or spanning < 5 cm vertically);
:func:`project_hand` gives the hand's coordinates and velocities in it.
"""

from __future__ import annotations

import logging
import warnings
from dataclasses import dataclass, field

import numpy as np

from ictus.errors import DataError, ParameterError, QualityWarning
from ictus.preprocess.derivative import derivative, window_length
from ictus.preprocess.gaps import fill_gaps
from ictus.preprocess.plane import coronal_frame, hand_centre, project, up_vector

logger = logging.getLogger(__name__)

#: a chest whose markers span less than this along the vertical (m) cannot carry a vertical axis
MIN_CHEST_VERTICAL_SPAN = 0.05
#: chest markers closer than this (RMS, m) to their best-fitting line are collinear
MIN_CHEST_WIDTH = 0.01

#: |cos| between the chest's in-plane vertical and a declared lab vertical below which the declaration is
#: not believed (the chest would be tilted by more than 60°)
MIN_UP_ALIGNMENT = 0.5
#: |cos| a lab axis needs with the chest's vertical to be taken as the vertical when none is declared (37°)
DETECT_UP_ALIGNMENT = 0.8


def _median_direction(vectors: np.ndarray) -> np.ndarray | None:
    ok = np.isfinite(vectors).all(axis=1)
    if not ok.any():
        return None
    m = np.median(vectors[ok], axis=0)
    norm = np.linalg.norm(m)
    return m / norm if norm > 0 else None


def _up_name(vec: np.ndarray) -> str:
    k = int(np.argmax(np.abs(vec)))
    if np.count_nonzero(vec) == 1:
        return ("-" if vec[k] < 0 else "") + "xyz"[k]
    return "[" + ", ".join(f"{v:.3g}" for v in vec) + "]"


def resolve_up(
    up: str | np.ndarray | None, metadata: dict, vertical: np.ndarray
) -> tuple[np.ndarray | None, dict]:
    """Choose the lab's vertical used to orient the coronal frame (so that y points up).

    Parameters
    ----------
    up : "auto", str, array (3,) or None
        ``"auto"``: ``metadata["lab_up"]`` (which the readers and the simulator write) if the chest's vertical
        agrees with it (``|cos| >= MIN_UP_ALIGNMENT``); otherwise — no declaration, or a wrong one (e.g. a
        Motive export in the Z-up "measurement" convention) — the lab axis closest to the chest's vertical,
        taken positive (every motion-capture convention has its up axis positive), if ``|cos| >=
        DETECT_UP_ALIGNMENT``; else None. A given axis or vector is used as it is (a
        :class:`~ictus.errors.QualityWarning` if the chest disagrees). None: trust the chest marker order.
    metadata : dict
        The recording's metadata.
    vertical : array, shape (n_frames, 3)
        The chest frame's vertical axis per frame (lab coordinates), sign from the marker order.

    Returns
    -------
    (array (3,) or None, dict)
        The unit up vector (or None) and ``{"used", "source", "alignment"}`` for the provenance
        (``alignment`` = |cos| of the median chest vertical with it).
    """
    direction = _median_direction(vertical)

    def alignment(vec: np.ndarray) -> float:
        return float(abs(direction @ vec)) if direction is not None else float("nan")

    if up is None:
        return None, {"used": None, "source": "none: chest marker order (0 left, 1 right)", "alignment": None}
    if not (isinstance(up, str) and up.strip().lower() == "auto"):
        vec = up_vector(up)
        a = alignment(vec)
        if a < MIN_UP_ALIGNMENT:
            warnings.warn(
                f"the chest's vertical is {np.degrees(np.arccos(min(a, 1.0))):.0f}° from the given up axis "
                f"{_up_name(vec)}; check --up (x, y, z, -y …) or use --up auto",
                QualityWarning,
                stacklevel=5,
            )
        return vec, {"used": _up_name(vec), "source": "given", "alignment": a}
    declared = metadata.get("lab_up")
    why = str(metadata.get("lab_up_source", "recording metadata"))
    if declared is not None and metadata.get("lab_up_checked"):
        # checked against the whole body (ictus.io.body.body_vertical): the chest plane cannot overrule it
        vec = up_vector(declared)
        return vec, {"used": _up_name(vec), "source": why, "alignment": alignment(vec), "checked": True}
    doubted = None
    if declared is not None:
        try:
            vec = up_vector(declared)
        except ParameterError:
            logger.warning("recording metadata lab_up=%r is not an axis; ignored", declared)
        else:
            a = alignment(vec)
            if not a < MIN_UP_ALIGNMENT:  # NaN (no valid frame) keeps the declaration
                return vec, {"used": _up_name(vec), "source": f"metadata: {why}", "alignment": a}
            doubted = (
                f"the recording says the lab's up axis is {declared} ({why}) but the chest's vertical is "
                f"{np.degrees(np.arccos(min(a, 1.0))):.0f}° from it"
            )
    vec, info = (
        None,
        {"used": None, "source": "none: chest marker order (0 left, 1 right)", "alignment": None},
    )
    if direction is not None:
        k = int(np.argmax(np.abs(direction)))
        if abs(direction[k]) >= DETECT_UP_ALIGNMENT:
            vec = np.zeros(3)
            vec[k] = 1.0
            info = {
                "used": "xyz"[k],
                "source": "detected: the lab axis closest to the chest's vertical, taken positive",
                "alignment": float(abs(direction[k])),
            }
    if doubted is not None:
        instead = f"using +{info['used']} instead" if vec is not None else "trusting the chest marker order"
        warnings.warn(f"{doubted}; {instead} (override with --up)", QualityWarning, stacklevel=5)
        info["doubted"] = str(declared)
    return vec, info


def _bridge(x: np.ndarray) -> np.ndarray:
    """Linearly bridge any remaining NaN runs (long gaps) so filters can run; the caller masks them."""
    out = x.copy()
    idx = np.arange(x.shape[0])
    for col in range(x.shape[1]):
        bad = np.isnan(out[:, col])
        if bad.all():
            out[:, col] = 0.0
        elif bad.any():
            out[bad, col] = np.interp(idx[bad], idx[~bad], out[~bad, col])
    return out


@dataclass(frozen=True, eq=False)
class Projection:
    """The hand in the chest's frame, frame by frame.

    Attributes
    ----------
    signal : array, shape (n_frames, 2 * n_dims)
        Positions (m, x lateral, y vertical[, z depth]) then velocities (m/s); long gaps linearly bridged.
    unfilled : array of bool, shape (n_frames,)
        Frames left in a gap longer than ``max_gap``.
    lab_up : dict
        How the vertical was chosen (:func:`resolve_up`).
    frame : dict
        How the frame was built: ``method`` ("chest plane" or "shoulder line + vertical"), ``note``.
    """

    signal: np.ndarray
    unfilled: np.ndarray
    lab_up: dict = field(default_factory=dict)
    frame: dict = field(default_factory=dict)


def chest_span(chest: np.ndarray, up: np.ndarray) -> tuple[float, float]:
    """Median over frames of the chest markers' extent along ``up`` (m) and of their RMS distance from their
    best-fitting line (m): the vertical a chest plane can carry, and whether its markers are collinear."""
    ok = ~np.isnan(chest).any(axis=(1, 2))
    if not ok.any():
        return float("nan"), float("nan")
    c = chest[ok]
    heights = c @ up
    span = float(np.median(heights.max(axis=1) - heights.min(axis=1)))
    centred = c - c.mean(axis=1, keepdims=True)
    sv = np.linalg.svd(centred, compute_uv=False)  # (n, min(m, 3))
    width = float(np.median(np.sqrt(np.sum(sv[:, 1:] ** 2, axis=1) / c.shape[1])))
    return span, width


def shoulder_frame(
    chest: np.ndarray, up: np.ndarray, *, hand: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, str]:
    """A coronal frame from the shoulder line and the lab's vertical, for a chest that cannot carry a plane.

    The lateral axis is the line through the two chest markers farthest apart (the shoulders), made horizontal;
    y is ``up``; the depth axis is horizontal, perpendicular to both, towards the hand; x = depth × y points
    to the subject's right whatever the marker order.

    Returns
    -------
    origin (n_frames, 3), axes (n_frames, 3, 3), and the names (indices) of the two markers used.
    """
    n_markers = chest.shape[1]
    med = np.nanmedian(chest, axis=0)
    dist = np.linalg.norm(med[:, None] - med[None], axis=-1)
    a, b = np.unravel_index(int(np.nanargmax(dist)), dist.shape)
    a, b = int(min(a, b)), int(max(a, b))
    origin = chest.mean(axis=1)
    line = chest[:, b] - chest[:, a]
    line = line - (line @ up)[:, None] * up
    norm = np.linalg.norm(line, axis=1, keepdims=True)
    lateral = line / np.where(norm > 0, norm, np.nan)
    depth = np.cross(np.broadcast_to(up, lateral.shape), lateral)  # up × lateral
    if hand is not None:
        side = np.einsum("ni,ni->n", np.asarray(hand, dtype=np.float64) - origin, depth)
        if np.isfinite(side).any() and np.nanmedian(side) < 0:
            depth = -depth
    lateral = np.cross(depth, np.broadcast_to(up, depth.shape))  # depth × up: the subject's right
    vertical = np.broadcast_to(up, lateral.shape).copy()
    axes = np.stack([lateral, vertical, depth], axis=1)
    bad = ~np.isfinite(axes).all(axis=(1, 2)) | np.isnan(chest).any(axis=(1, 2))
    axes[bad] = np.nan
    origin[bad] = np.nan
    del n_markers
    return origin, axes, f"{a},{b}"


def _left_right(names: list[str] | None) -> tuple[list[int], list[int]]:
    from ictus.io.body import side

    if not names:
        return [], []
    sides = [side(n) for n in names]
    return [i for i, s in enumerate(sides) if s == "left"], [i for i, s in enumerate(sides) if s == "right"]


def orient_frame(
    axes: np.ndarray,
    *,
    origin: np.ndarray,
    chest: np.ndarray,
    hand: np.ndarray | None,
    up: np.ndarray,
    names: list[str] | None = None,
) -> tuple[np.ndarray, str]:
    """Turn a frame (rows lateral, vertical, depth) so that y points ``up``, z forward and x to the right.

    Forward is the side of the chest the hand is on, measured *horizontally* (a hand hanging below a tilted chest
    plane must not decide which way the body faces); then x and y are half-turned together if y points down; then,
    when the chest markers' names say which are left and which are right (``Shoulder_L``, ``RSHO`` …), x points
    from the left ones to the right ones (and z follows), whatever the hand does. Returns the axes and how.
    """
    lat, ver, dep = axes[:, 0].copy(), axes[:, 1].copy(), axes[:, 2].copy()
    how = []
    if hand is not None:
        rel = np.asarray(hand, dtype=np.float64) - origin
        rel_h = rel - (rel @ up)[:, None] * up
        dep_h = dep - (dep @ up)[:, None] * up
        side_h = np.einsum("ni,ni->n", rel_h, dep_h)
        if np.isfinite(side_h).any() and np.nanmedian(side_h) < 0:
            lat, dep = -lat, -dep  # (x, y, z) -> (-x, y, -z): a half turn about y
        how.append("forward = the hand's side of the chest")
    along = ver @ up
    flipped = bool(np.isfinite(along).any() and np.nanmedian(along) < 0)
    if flipped:
        lat, ver = -lat, -ver  # a half turn about z
    left, right = _left_right(names)
    if left and right:
        ref = chest[:, right].mean(axis=1) - chest[:, left].mean(axis=1)
        toward = np.einsum("ni,ni->n", lat, ref)
        if np.isfinite(toward).any() and np.nanmedian(toward) < 0:
            lat, dep = -lat, -dep
        how = [
            f"x from the left markers ({', '.join(names[i] for i in left)}) to the right ones "
            f"({', '.join(names[i] for i in right)})"
        ]
    out = np.stack([lat, ver, dep], axis=1)
    return out, "; ".join(how) + ("; half-turned so that y is up" if flipped else "")


def chest_frame(
    chest: np.ndarray,
    *,
    hand: np.ndarray | None,
    up: str | np.ndarray | None,
    metadata: dict,
    names: list[str] | None = None,
) -> tuple[np.ndarray, np.ndarray, dict, dict]:
    """The coronal frame per frame, how the vertical was chosen (see :func:`resolve_up`) and how the frame was built.

    The chest's least-squares plane is used when it can carry the vertical; when its markers are nearly collinear
    (RMS distance to their line < :data:`MIN_CHEST_WIDTH`) or span less than :data:`MIN_CHEST_VERTICAL_SPAN`
    along a known vertical — two shoulders and the sternal notch, say — the frame is built from the shoulder
    line and that vertical (:func:`shoulder_frame`); with no known vertical such a chest is refused.

    Raises
    ------
    DataError
        A chest that cannot carry a plane and no vertical to build the frame from: the message names the markers
        and suggests ones that span the torso.
    """
    names = names or [f"chest marker {i}" for i in range(chest.shape[1])]
    listed = ", ".join(names)
    suggestion = (
        "add a marker lower on the torso (xiphoid/STRN, T8/T10, a chest rigid body) with --chest, or give the "
        "vertical with --up"
    )
    span, width = float("nan"), float("nan")
    declared = metadata.get("lab_up")
    trusted = None
    if declared is not None and metadata.get("lab_up_checked"):
        trusted = up_vector(declared)
    elif up is not None and not (isinstance(up, str) and up.strip().lower() == "auto"):
        trusted = up_vector(up)
    ok = ~np.isnan(chest).any(axis=(1, 2))
    if ok.any():
        c = chest[ok]
        centred = c - c.mean(axis=1, keepdims=True)
        sv = np.linalg.svd(centred, compute_uv=False)
        width = float(np.median(np.sqrt(np.sum(sv[:, 1:] ** 2, axis=1) / c.shape[1])))
    if trusted is not None:
        span, width = chest_span(chest, trusted)
    flat = np.isfinite(span) and span < MIN_CHEST_VERTICAL_SPAN
    collinear = np.isfinite(width) and width < MIN_CHEST_WIDTH
    if flat or collinear:
        what = (
            f"the chest markers ({listed}) are nearly collinear ({width * 100:.1f} cm from a line)"
            if collinear and not flat
            else f"the chest markers ({listed}) span only {span * 100:.1f} cm vertically"
        )
        if trusted is None:
            vec, info = resolve_up(up, {k: v for k, v in metadata.items()}, np.full((1, 3), np.nan))
            if vec is None:
                raise DataError(
                    f"{what}: they cannot carry a coronal plane and the vertical is unknown; {suggestion}"
                )
            trusted = vec
        else:
            vec, info = resolve_up(up, metadata, np.full((1, 3), np.nan))
            if vec is None:
                vec = trusted
        origin, axes, pair = shoulder_frame(chest, trusted, hand=hand)
        i, j = (int(k) for k in pair.split(","))
        axes, how = orient_frame(axes, origin=origin, chest=chest, hand=None, up=trusted, names=names)
        info["flipped"] = False
        frame = {
            "method": "shoulder line + vertical",
            "note": f"{what}, too little for a plane: frame from the shoulder line {names[i]}–{names[j]} and "
            f"the vertical {_up_name(trusted)}",
            "chest_vertical_span": span,
            "orientation": how or "x along the marker order, z towards the hand",
        }
        return origin, axes, info, frame
    try:
        origin, axes = coronal_frame(chest, hand=hand, up=None)
    except DataError as exc:
        raise DataError(f"{exc} ({listed}); {suggestion}") from None
    up_vec, info = resolve_up(up, metadata, axes[:, 1])
    how = "z towards the hand, x along the marker order (no vertical known)"
    if up_vec is not None:
        axes, how = orient_frame(axes, origin=origin, chest=chest, hand=hand, up=up_vec, names=names)
        # flipped: x points from chest marker 1 to marker 0, i.e. the markers were ordered right → left
        along = np.einsum("ni,ni->n", axes[:, 0], chest[:, 1] - chest[:, 0])
        info["flipped"] = bool(np.isfinite(along).any() and np.nanmedian(along) < 0)
    frame = {
        "method": "chest plane",
        "note": f"frame from the plane of the chest markers ({listed})",
        "orientation": how,
    }
    if np.isfinite(span):
        frame["chest_vertical_span"] = span
    return origin, axes, info, frame


def project_hand(
    hand: np.ndarray,
    chest: np.ndarray,
    *,
    sample_rate: float,
    metadata: dict,
    up: str | np.ndarray | None = "auto",
    three_d: bool = False,
    window: float = 0.100,
    max_gap: float = 0.2,
) -> Projection:
    """Gap-fill, project the hand centre into the chest frame and differentiate it (paper §3.2 steps 1–3).

    Parameters are those of :func:`ictus.preprocess.preprocess`; ``hand`` (n_frames, k, 3) and ``chest``
    (n_frames, m >= 3, 3) are lab positions in metres.
    """
    fs = float(sample_rate)
    window_length(window, fs)
    centre, centre_gap = fill_gaps(hand_centre(hand), sample_rate=fs, max_gap=max_gap)
    chest_f, chest_gap = fill_gaps(chest, sample_rate=fs, max_gap=max_gap)
    names = list(metadata.get("chest_markers", [])) or None
    if names is not None and len(names) != chest.shape[1]:
        names = None
    origin, axes, info, frame = chest_frame(chest_f, hand=centre, up=up, metadata=metadata, names=names)
    pos = project(centre, origin, axes)
    if not three_d:
        pos = pos[:, :2]
    pos = _bridge(pos)
    vel = derivative(pos, sample_rate=fs, window=window)
    return Projection(
        signal=np.concatenate([pos, vel], axis=1), unfilled=centre_gap | chest_gap, lab_up=info, frame=frame
    )
