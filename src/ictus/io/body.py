"""What the markers say about the body: landmarks by name, the body's vertical, hand-like and chest-like markers.

A lab's declared vertical (C3D ``POINT:Y_SCREEN``, Qualisys' or Motive's convention, BVH's Y-up) is a hint; the
body is the evidence: head and shoulders above the chest, the chest above the hips, the hips above the knees and
feet, and a standing body is taller than it is wide. :func:`body_vertical` weighs them and says what it did.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ictus.io.take import Take

#: body levels from top to bottom, each a name pattern (plain names, Vicon Plug-in-Gait, BVH joints, Mixamo)
LEVELS: tuple[tuple[str, re.Pattern], ...] = (
    ("head", re.compile(r"head|skull|forehead|temple|[lr]fhd|[lr]bhd|^[lr]?ear", re.IGNORECASE)),
    ("shoulders", re.compile(r"shoulder|acromion|[lr]sho$|^[lr]?sho\b|collar|clavicle|clav|c7|neck", re.I)),
    ("chest", re.compile(r"sternum|strn|xiph|chest|thorax|t8|t10|spine|torso", re.IGNORECASE)),
    ("hips", re.compile(r"hip|pelvis|asi[s]?$|psi[s]?$|sacr|waist|[lr]asi|[lr]psi|upleg", re.IGNORECASE)),
    ("knees", re.compile(r"knee|[lr]kne|(?<!up)leg$", re.IGNORECASE)),
    ("feet", re.compile(r"ankle|heel|toe|foot|[lr]ank|[lr]hee|mt[15]|meta", re.IGNORECASE)),
)
#: names of markers on the front of the torso, its back, and the shoulders (for choosing a chest automatically)
FRONT = re.compile(r"sternum|strn|xiph|clav|chest|jugul|manubr|thorax", re.IGNORECASE)
BACK = re.compile(r"\bc7\b|^c7|t8|t10|spine|rbak|back", re.IGNORECASE)
SHOULDER = re.compile(r"shoulder|acromion|^[lr]sho$|sho[_\s-]?[lr]$", re.IGNORECASE)
HAND = re.compile(
    r"hand|wand|baton|wrist|finger|fin$|[lr]fin|thumb|index|pinkie|pinky|[lr]wr[ab]|radius|ulna",
    re.IGNORECASE,
)
_LEFT = re.compile(r"(^l(?=[A-Z_\s-])|^left|[_\s-]l$|left|^l_)", re.IGNORECASE)
_RIGHT = re.compile(r"(^r(?=[A-Z_\s-])|^right|[_\s-]r$|right|^r_)", re.IGNORECASE)
#: |cos| with a lab axis a direction needs to be taken as that axis (37°)
AXIS_ALIGNMENT = 0.8
#: smallest height difference (m) between body levels that counts as evidence
MIN_LEVEL_GAP = 0.15
#: a marker cloud must be this much taller along one axis than along any other to tell the vertical
TALLEST_RATIO = 1.3
#: and at least this tall (m): a standing or seated adult, not a tabletop set-up
MIN_BODY_HEIGHT = 1.0


def side(name: str) -> str | None:
    """``"left"``, ``"right"`` or None from a marker name (``Shoulder_L``, ``LSHO``, ``LeftArm``, ``R_wrist`` …)."""
    plain = name.split(":")[-1]
    left, right = bool(_LEFT.search(plain)), bool(_RIGHT.search(plain))
    if left == right:
        return None
    return "left" if left else "right"


def level_of(name: str) -> str | None:
    """The body level a marker name belongs to (``head`` … ``feet``), or None (hands, elbows, unknown names)."""
    plain = name.split(":")[-1]
    if HAND.search(plain) or re.search(r"elbow|[lr]elb|forearm|arm$", plain, re.IGNORECASE):
        return None
    for level, pattern in LEVELS:
        if pattern.search(plain):
            return level
    return None


def _axis_name(vec: np.ndarray) -> str:
    k = int(np.argmax(np.abs(vec)))
    return ("-" if vec[k] < 0 else "") + "xyz"[k]


def _axis_vector(name: str) -> np.ndarray:
    vec = np.zeros(3)
    vec["xyz".index(name.lstrip("-"))] = -1.0 if name.startswith("-") else 1.0
    return vec


@dataclass(frozen=True)
class Vertical:
    """The lab's vertical as the body shows it, and how that compares with what the file declares.

    Attributes
    ----------
    used : str or None
        The axis used as up (``"z"``, ``"-y"`` …), None when neither the file nor the body tells.
    declared : str or None
        What the file (or its format's convention) declares.
    declared_source : str
        Where the declaration comes from.
    evidence : str
        What the body showed (``"head 1.41 m above feet along +z"``), or why it could not be checked.
    agrees : bool or None
        Whether the body confirms the declaration (None: nothing to compare).
    checked : bool
        Whether the body could tell the sign (landmarks) — then preprocessing trusts it over the chest plane.
    note : str
        One line for the user: what was declared, what was used, why.
    """

    used: str | None
    declared: str | None
    declared_source: str
    evidence: str
    agrees: bool | None
    checked: bool
    note: str
    levels: dict[str, float] = field(default_factory=dict)

    def metadata(self) -> dict:
        """The keys a :class:`~ictus.data.Recording` carries (``lab_up``, ``lab_up_source``, ``lab_up_check`` …)."""
        out: dict = {"lab_up_check": self.note, "lab_up_checked": bool(self.checked)}
        if self.used is not None:
            out["lab_up"] = self.used
            out["lab_up_source"] = (
                f"body: {self.evidence}" if self.checked or self.agrees is False else self.declared_source
            )
        if self.declared is not None:
            out["lab_up_declared"] = self.declared
            out["lab_up_declared_source"] = self.declared_source
        return out


def _median_position(take: Take, names: list[str]) -> np.ndarray | None:
    xyz = take.markers(names)  # (n_frames, k, 3)
    centre = np.nanmean(np.where(np.isnan(xyz), np.nan, xyz), axis=1) if xyz.shape[1] else None
    if centre is None:
        return None
    ok = np.isfinite(centre).all(axis=1)
    return np.median(centre[ok], axis=0) if ok.any() else None


def landmark_direction(take: Take) -> tuple[np.ndarray | None, str, dict[str, np.ndarray]]:
    """The body's up direction from named landmarks: the mean of (higher level − lower level) unit vectors.

    Returns
    -------
    (array (3,) or None, str, dict)
        The unit direction (None when fewer than two levels are named or they are less than
        :data:`MIN_LEVEL_GAP` apart), a description of the evidence, and each level's median position (m).
    """
    groups: dict[str, list[str]] = {}
    for name in take.marker_names:
        level = level_of(name)
        if level is not None:
            groups.setdefault(level, []).append(name)
    centres = {}
    for level, _ in LEVELS:
        if level in groups:
            with np.errstate(all="ignore"):
                c = _median_position(take, groups[level])
            if c is not None:
                centres[level] = c
    order = [lv for lv, _ in LEVELS if lv in centres]
    if len(order) < 2:
        return None, "no two body levels (head, shoulders, chest, hips, knees, feet) are named", centres
    total = np.zeros(3)
    for i, hi in enumerate(order):
        for lo in order[i + 1 :]:
            d = centres[hi] - centres[lo]
            norm = np.linalg.norm(d)
            if norm > 0:
                total += d / norm * min(norm, 1.0)  # longer spans weigh more, capped at 1 m
    top, bottom = order[0], order[-1]
    span = float(np.linalg.norm(centres[top] - centres[bottom]))
    if span < MIN_LEVEL_GAP or np.linalg.norm(total) == 0:
        return None, f"the {top} and {bottom} markers are only {span * 100:.0f} cm apart", centres
    direction = total / np.linalg.norm(total)
    axis = _axis_name(direction)
    k = "xyz".index(axis.lstrip("-"))
    rise = float((centres[top] - centres[bottom])[k]) * (1 if not axis.startswith("-") else -1)
    text = f"{top} {rise:.2f} m above {bottom} along {'+' if not axis.startswith('-') else ''}{axis}"
    return direction, text, centres


def tallest_axis(take: Take) -> tuple[str | None, str]:
    """The lab axis along which the marker cloud is tallest in a typical frame (a standing body), unsigned."""
    pos = take.positions
    if take.n_markers < 4:
        return None, "too few markers to measure the body's extent"
    with np.errstate(all="ignore"):
        extent = np.nanmax(pos, axis=1) - np.nanmin(pos, axis=1)  # (n_frames, 3)
    ok = np.isfinite(extent).all(axis=1) & (np.sum(~np.isnan(pos[..., 0]), axis=1) >= 4)
    if not ok.any():
        return None, "no frame with at least 4 markers"
    typical = np.median(extent[ok], axis=0)
    order = np.argsort(-typical)
    if typical[order[0]] < MIN_BODY_HEIGHT:
        return None, f"the marker cloud is {typical[order[0]]:.2f} m across at most, smaller than a body"
    if typical[order[1]] <= 0 or typical[order[0]] < TALLEST_RATIO * typical[order[1]]:
        return None, (
            f"the marker cloud is not clearly taller along one axis "
            f"({', '.join(f'{a} {v:.2f} m' for a, v in zip('xyz', typical, strict=True))})"
        )
    axis = "xyz"[int(order[0])]
    return (
        axis,
        f"the markers span {typical[order[0]]:.2f} m along {axis} ({typical[order[1]]:.2f} m at most across)",
    )


def body_vertical(take: Take, *, declared: str | None = None, declared_source: str | None = None) -> Vertical:
    """Check the lab's declared vertical against the body and choose the one to use.

    Evidence, strongest first: named landmarks (head/shoulders above chest above hips above knees/feet — gives
    axis **and** sign), then the axis along which the marker cloud is tallest (axis only). Where they disagree
    with the declaration the body wins; the note says so in one line.

    Parameters
    ----------
    take : Take
        All markers of the capture (not only hand and chest).
    declared, declared_source : str, optional
        Default: ``take.metadata["lab_up"]`` and ``["lab_up_source"]``.

    Returns
    -------
    Vertical

    Examples
    --------
    >>> import numpy as np
    >>> from ictus.io.take import Take
    >>> pos = np.array([[[0, 0, 1.7], [0, 0, 1.4], [0, 0, 0.9], [0, 0, 0.05]]] * 3, dtype=float)
    >>> take = Take(marker_names=("Head", "Sternum", "Hip", "Ankle"), positions=pos, sample_rate=100.0,
    ...             metadata={"lab_up": "-z", "lab_up_source": "C3D POINT:Y_SCREEN"})
    >>> body_vertical(take).used
    'z'
    """
    if declared is None:
        declared = take.metadata.get("lab_up")
        declared_source = take.metadata.get("lab_up_source", "the file")
    declared_source = declared_source or "the file"
    if declared is not None:
        declared = str(declared).strip().lower()
        if declared.lstrip("+-") not in ("x", "y", "z"):
            declared = None
    direction, evidence, centres = landmark_direction(take)
    levels = {k: [float(x) for x in v] for k, v in centres.items()}
    said = f"declared {declared} ({declared_source})" if declared else "no vertical declared"
    if direction is not None and float(np.max(np.abs(direction))) >= AXIS_ALIGNMENT:
        used = _axis_name(direction)
        if declared is None:
            note = f"lab vertical: {used}, from the body ({evidence}); the file declares none"
            agrees = None
        elif declared == used:
            note = f"lab vertical: {used}, {said}, confirmed by the body ({evidence})"
            agrees = True
        else:
            note = f"lab vertical: {said}, but {evidence}: using {used}"
            agrees = False
        return Vertical(used, declared, declared_source, evidence, agrees, True, note, levels)
    if direction is not None:
        evidence = f"{evidence}, but that is {np.degrees(np.arccos(np.max(np.abs(direction)))):.0f}° from every lab axis"
    axis, extent = tallest_axis(take)
    if axis is not None:
        if declared is not None and declared.lstrip("-") == axis:
            note = f"lab vertical: {declared}, {said}; its axis agrees with the body's extent ({extent}); sign not checkable ({evidence})"
            return Vertical(declared, declared, declared_source, extent, True, False, note, levels)
        used = axis
        if declared is None:
            note = f"lab vertical: {used} (taken positive), from the body's extent ({extent}); the file declares none"
            agrees = None
        else:
            note = f"lab vertical: {said}, but {extent}: using {used} (taken positive; {evidence})"
            agrees = False
        return Vertical(used, declared, declared_source, extent, agrees, False, note, levels)
    if declared is not None:
        note = f"lab vertical: {declared}, {said}; the body cannot check it ({evidence}; {extent})"
        return Vertical(
            declared, declared, declared_source, f"{evidence}; {extent}", None, False, note, levels
        )
    note = f"lab vertical: unknown: none declared and the body cannot tell ({evidence}; {extent})"
    return Vertical(None, None, declared_source, f"{evidence}; {extent}", None, False, note, levels)


def apply_up_override(vertical: Vertical, up: str) -> Vertical:
    """The :class:`Vertical` for a vertical given by the user (``--up``), with what the body said in the note."""
    used = up.strip().lower().lstrip("+")
    body = vertical.used if vertical.checked else None
    tail = ""
    if body is not None and body != used:
        tail = f"; note: {vertical.evidence}, i.e. {body}"
    note = f"lab vertical: {used}, given with --up{tail}"
    return Vertical(
        used, vertical.declared, vertical.declared_source, "given", None, True, note, vertical.levels
    )


def up_vector_of(name: str) -> np.ndarray:
    """Unit vector of an axis name such as ``"z"`` or ``"-y"``."""
    return _axis_vector(name)


def auto_chest(take: Take, exclude: Sequence[str] = ()) -> tuple[str, ...] | None:
    """Chest markers from common landmark names: a left and a right shoulder plus the front-of-torso markers
    (sternum, clavicle, xiphoid, chest …), or, with none of those, the back ones (C7, T8, T10, spine).

    The left shoulder comes first and the right second (the coronal frame's lateral axis). None when the names
    do not give one left and one right shoulder and at least one torso marker.
    """
    names = [n for n in take.marker_names if n not in exclude]
    shoulders = [n for n in names if SHOULDER.search(n.split(":")[-1])]
    left = [n for n in shoulders if side(n) == "left"]
    right = [n for n in shoulders if side(n) == "right"]
    front = [n for n in names if FRONT.search(n.split(":")[-1]) and n not in shoulders]
    back = [n for n in names if BACK.search(n.split(":")[-1]) and n not in shoulders and n not in front]
    torso = front or back
    if len(left) != 1 or len(right) != 1 or not torso:
        return None
    return (left[0], right[0], *torso)


def marker_summary(take: Take) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per marker: its mean position and its range (max − min) on each lab axis over the take, metres.

    A marker never seen has NaN for both.
    """
    seen = ~np.isnan(take.positions[..., 0])
    out = {}
    for i, name in enumerate(take.marker_names):
        xyz = take.positions[seen[:, i], i]
        if xyz.size:
            out[name] = (xyz.mean(axis=0), xyz.max(axis=0) - xyz.min(axis=0))
        else:
            out[name] = (np.full(3, np.nan), np.full(3, np.nan))
    return out


def _periodicity(x: np.ndarray, rate: float) -> float:
    """Highest autocorrelation peak of ``x`` (n, 3) at lags 0.3–4 s: 1 = perfectly periodic."""
    x = x - x.mean(axis=0)
    n = x.shape[0]
    lo, hi = int(0.3 * rate), min(int(4.0 * rate), n // 2)
    if hi <= lo + 2:
        return 0.0
    spec = np.fft.rfft(x, 2 * n, axis=0)
    acf = np.fft.irfft(np.abs(spec) ** 2, axis=0)[:n].sum(axis=1)
    if acf[0] <= 0:
        return 0.0
    acf = acf / acf[0] * n / (n - np.arange(n))
    seg = acf[lo:hi]
    peaks = np.flatnonzero((seg[1:-1] > seg[:-2]) & (seg[1:-1] >= seg[2:])) + 1
    return float(max(seg[peaks].max(), 0.0)) if peaks.size else 0.0


def guess_roles(take: Take, *, n_hands: int = 3) -> tuple[list[str], tuple[str, ...], str]:
    """Markers that look like a conducting hand, and a chest, for ``ictus info``.

    Hand-like: the largest periodic motion relative to the centroid of all markers — RMS distance from
    its own mean × the best autocorrelation peak at 0.3–4 s (markers seen in under half the frames are skipped).
    Chest-like: :func:`auto_chest` from landmark names.

    Returns
    -------
    (list of str, tuple of str, str)
        Up to ``n_hands`` hand-like markers (most hand-like first), the chest markers (maybe empty) and how the
        hands were scored.
    """
    chest = auto_chest(take) or ()
    pos = take.positions
    seen = ~np.isnan(pos[..., 0])
    if take.n_markers < 3 or take.n_frames < 4:
        return [], chest, ""
    with np.errstate(all="ignore"):
        centre = np.nanmean(pos, axis=1)
    scores = {}
    for i, name in enumerate(take.marker_names):
        if seen[:, i].mean() < 0.5 or name in chest:
            continue
        rel = pos[:, i] - centre
        ok = np.isfinite(rel).all(axis=1)
        idx = np.arange(take.n_frames)
        rel = np.stack([np.interp(idx, idx[ok], rel[ok, k]) for k in range(3)], axis=1)
        size = float(np.sqrt(np.mean(np.sum((rel - rel.mean(axis=0)) ** 2, axis=1))))
        scores[name] = size * _periodicity(rel, take.sample_rate)
    ranked = sorted(scores, key=lambda n: -scores[n])[:n_hands]
    ranked = [n for n in ranked if scores[n] > 0.01]  # at least 1 cm of periodic motion
    return ranked, chest, "largest periodic motion relative to the body"
