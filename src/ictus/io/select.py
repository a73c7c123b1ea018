"""Choose the hand and chest markers of a :class:`~ictus.io.take.Take` by rigid-body or marker names.

Names may be rigid bodies, marker groups (``Hand:Marker1``, ``Hand1`` … → ``Hand``) or single markers;
without names the hand and chest are found by their names when that is unambiguous.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

from ictus.errors import DataError, ParameterError
from ictus.io.body import auto_chest
from ictus.io.take import Take

HAND_PATTERN = re.compile(r"hand|wand|baton|wrist|finger", re.IGNORECASE)
CHEST_PATTERN = re.compile(r"chest|torso|sternum|thorax|trunk|clav", re.IGNORECASE)
_TRAILING_INDEX = re.compile(r"[\s_\-.]*\d+$")
_TRAILING_MARKER = re.compile(r"[\s_\-.]*marker$", re.IGNORECASE)


def _prefix(name: str) -> str:
    if ":" in name:
        return name.split(":", 1)[0]
    base = _TRAILING_INDEX.sub("", name)
    return _TRAILING_MARKER.sub("", base) or base or name


@dataclass(frozen=True)
class MarkerSelection:
    """The markers chosen for the hand and the chest, and how they were chosen (for logs and ``info``)."""

    hand: tuple[str, ...]
    chest: tuple[str, ...]
    hand_from: str
    chest_from: str


def marker_groups(take: Take) -> dict[str, tuple[str, ...]]:
    """Rigid bodies, then groups of the other markers by name prefix, in file order.

    A marker outside every rigid body joins the group named by its name without a trailing index and
    separator: ``Hand:Marker1`` → ``Hand``, ``Chest_2`` → ``Chest``, ``RHand`` → ``RHand``.
    """
    groups: dict[str, tuple[str, ...]] = dict(take.rigid_bodies)
    used = {m for members in groups.values() for m in members}
    by_prefix: dict[str, list[str]] = {}
    for name in take.marker_names:
        if name in used:
            continue
        by_prefix.setdefault(_prefix(name), []).append(name)
    for prefix, members in by_prefix.items():
        key = prefix if prefix not in groups else f"{prefix} (markers)"
        groups[key] = tuple(members)
    return groups


def available_names(take: Take, *, limit: int = 12) -> str:
    """A one-line summary of the names a user can pass: rigid bodies, marker groups, markers."""

    def short(names: Sequence[str]) -> str:
        names = list(names)
        text = ", ".join(names[:limit])
        return text + (f" … ({len(names)} in all)" if len(names) > limit else "")

    parts = []
    if take.rigid_bodies:
        parts.append(f"rigid bodies: {short(list(take.rigid_bodies))}")
    groups = [
        g for g, members in marker_groups(take).items() if g not in take.rigid_bodies and len(members) > 1
    ]
    if groups:
        parts.append(f"marker groups: {short(groups)}")
    parts.append(f"markers: {short(take.marker_names)}")
    return "; ".join(parts)


def _split(names: str | Sequence[str], role: str) -> list[str]:
    items = [names] if isinstance(names, str) else names
    if not isinstance(items, list | tuple) or not all(isinstance(item, str) for item in items):
        raise ParameterError(
            f"{role} must be a marker or rigid-body name, a comma-separated string or a list of names, "
            f"got {names!r:.60}"
        )
    out = [part.strip() for item in items for part in item.split(",")]
    return [p for p in out if p]


def _resolve(take: Take, names: str | Sequence[str], role: str) -> tuple[tuple[str, ...], str]:
    groups = marker_groups(take)
    markers = set(take.marker_names)
    chosen: list[str] = []
    parts = _split(names, role)
    if not parts:
        raise ParameterError(f"{role} names are empty; pass a rigid body or marker name")
    for name in parts:
        if name in take.rigid_bodies:
            members = take.rigid_bodies[name]
        elif name in markers:
            members = (name,)
        elif name in groups:
            members = groups[name]
        else:
            lowered = {g.lower(): g for g in groups} | {m.lower(): m for m in markers}
            match = lowered.get(name.lower())
            if match is None:
                raise ParameterError(
                    f"{role} marker {name!r} not found in {take.source}; available: {available_names(take)}"
                )
            members = groups.get(match, (match,)) if match not in markers else (match,)
        chosen += [m for m in members if m not in chosen]
    return tuple(chosen), ", ".join(parts)


def _auto(take: Take, pattern: re.Pattern, role: str, flag: str) -> tuple[tuple[str, ...], str]:
    groups = marker_groups(take)
    candidates = [g for g in groups if pattern.search(g)]
    if len(candidates) == 1 and (role != "chest" or len(groups[candidates[0]]) >= 3):
        return groups[candidates[0]], f"auto: {candidates[0]}"
    if candidates:
        why = f"several names look like the {role}: {', '.join(candidates)}"
    else:
        why = f"no rigid body or marker is named like the {role}"
    raise ParameterError(
        f"cannot tell which markers are the {role} in {take.source}: {why}; pass {flag} NAME "
        f"(available {available_names(take)})"
    )


def select_markers(
    take: Take,
    *,
    hand: str | Sequence[str] | None = None,
    chest: str | Sequence[str] | None = None,
) -> MarkerSelection:
    """Pick the hand and chest markers of ``take``.

    Parameters
    ----------
    take : Take
        The capture.
    hand, chest : str or list of str, optional
        Rigid-body, marker-group or marker names (a comma-separated string or a list); several names are
        joined. ``None`` finds the one group named like a hand (hand, wand, baton …) or a chest (chest,
        torso, sternum …) with at least 3 markers; failing that, a chest is assembled from landmark names
        (:func:`ictus.io.body.auto_chest`: left and right shoulder + sternum/clavicle/xiphoid, or C7/T8/T10/spine).

    Returns
    -------
    MarkerSelection
        Marker names of the hand (at least 1) and of the chest (at least 3, they define the coronal plane).

    Raises
    ------
    ParameterError
        An unknown name, or no/several candidates for auto-detection: the message lists the names available.
    DataError
        Fewer than 3 chest markers, or the hand and chest share markers.

    Examples
    --------
    >>> import numpy as np
    >>> from ictus.io.body import auto_chest
    >>> from ictus.io.take import Take
    >>> names = ("Hand:M1", "Chest:M1", "Chest:M2", "Chest:M3")
    >>> take = Take(marker_names=names, positions=np.zeros((2, 4, 3)), sample_rate=100.0)
    >>> select_markers(take).chest
    ('Chest:M1', 'Chest:M2', 'Chest:M3')
    """
    hand_names, hand_from = (
        _resolve(take, hand, "hand") if hand is not None else _auto(take, HAND_PATTERN, "hand", "--hand")
    )
    landmarks = auto_chest(take, exclude=hand_names) if chest is None else None
    groups = marker_groups(take)
    named = [g for g in groups if CHEST_PATTERN.search(g) and len(groups[g]) >= 3]
    if chest is not None:
        chest_names, chest_from = _resolve(take, chest, "chest")
    elif landmarks is not None and len(named) != 1:
        chest_names, chest_from = landmarks, f"auto from landmark names: {', '.join(landmarks)}"
    else:
        chest_names, chest_from = _auto(take, CHEST_PATTERN, "chest", "--chest")
    if len(chest_names) < 3:
        raise DataError(
            f"the chest ({chest_from}) has {len(chest_names)} marker(s) in {take.source}; it needs at least 3 "
            "to define the coronal plane (pass several, e.g. --chest A,B,C)"
        )
    shared = [m for m in hand_names if m in chest_names]
    if shared:
        raise ParameterError(f"markers {', '.join(shared)} are chosen for both the hand and the chest")
    return MarkerSelection(hand=hand_names, chest=chest_names, hand_from=hand_from, chest_from=chest_from)
