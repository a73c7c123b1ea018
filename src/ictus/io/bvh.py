"""Read and write BVH (Biovision Hierarchy) motion files: the skeleton, its channels, and joint positions by FK.

The ``HIERARCHY`` section is parsed into :class:`Joint` objects; every frame of the ``MOTION`` section is turned
into world positions of every joint (and End Site) by forward kinematics with each joint's own rotation order,
so joints can be chosen like markers (``--hand RightWrist``). Conventions: ``docs/mocap-formats.md``.
"""

from __future__ import annotations

import logging
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ictus.errors import FormatError, ParameterError
from ictus.io._table import at, read_text
from ictus.io.atomic import atomic_open
from ictus.io.take import Take, canonical_unit, unit_override, unit_scale, up_metadata

logger = logging.getLogger(__name__)

ROTATIONS = ("Xrotation", "Yrotation", "Zrotation")
POSITIONS = ("Xposition", "Yposition", "Zposition")
#: skeletons shorter than this many file units are taken to be in metres, others in centimetres
METRE_HEIGHT_LIMIT = 5.0
_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")


@dataclass(frozen=True)
class Joint:
    """One node of the BVH skeleton.

    Attributes
    ----------
    name : str
        Joint name (End Sites are named ``<parent>_End``).
    parent : int
        Index of the parent joint, -1 for a root.
    offset : array, shape (3,)
        Offset from the parent in file units.
    channels : tuple of str
        Channel names in file order (``Xposition`` … ``Zrotation``); empty for an End Site.
    first_channel : int
        Column of the first channel in a MOTION row.
    end_site : bool
        Whether this is an End Site (no channels, a leaf).
    """

    name: str
    parent: int
    offset: np.ndarray
    channels: tuple[str, ...]
    first_channel: int
    end_site: bool = False


@dataclass(frozen=True, eq=False)
class BVH:
    """A parsed BVH file: the skeleton, the channel values per frame, the frame time."""

    joints: tuple[Joint, ...]
    motion: np.ndarray  # (n_frames, n_channels), file units and degrees
    frame_time: float
    source: str

    @property
    def n_frames(self) -> int:
        return int(self.motion.shape[0])


class _Tokens:
    """Whitespace-separated tokens of the HIERARCHY section with their 1-based line numbers."""

    def __init__(self, lines: list[str], source: str):
        self.items: list[tuple[str, int]] = []
        self.source = source
        for k, line in enumerate(lines):
            self.items += [(tok, k + 1) for tok in line.split()]
        self.pos = 0

    def next(self, what: str) -> tuple[str, int]:
        if self.pos >= len(self.items):
            last = self.items[-1][1] if self.items else 1
            raise FormatError(f"{at(self.source, last)}: the HIERARCHY ends early; expected {what}")
        tok = self.items[self.pos]
        self.pos += 1
        return tok

    def expect(self, word: str) -> int:
        tok, line = self.next(repr(word))
        if tok != word:
            raise FormatError(f"{at(self.source, line)}: expected {word!r}, found {tok!r}")
        return line

    def peek(self) -> str | None:
        return self.items[self.pos][0] if self.pos < len(self.items) else None

    def number(self, what: str) -> float:
        tok, line = self.next(what)
        if not _NUMBER.match(tok):
            raise FormatError(f"{at(self.source, line)}: {what} is {tok!r}, not a number")
        return float(tok)


def _check_channels(channels: list[str], joint: str, line: int, source: str) -> None:
    unknown = [c for c in channels if c not in ROTATIONS + POSITIONS]
    if unknown:
        raise FormatError(
            f"{at(source, line)}: joint {joint!r} has channel {unknown[0]!r}; BVH channels are "
            "Xposition Yposition Zposition Xrotation Yrotation Zrotation"
        )
    for kind in (ROTATIONS, POSITIONS):
        axes = [c for c in channels if c in kind]
        if len(set(axes)) != len(axes):
            raise FormatError(
                f"{at(source, line)}: joint {joint!r} repeats a channel in {' '.join(channels)}; a rotation "
                "order names each axis once (e.g. Zrotation Xrotation Yrotation)"
            )


def _parse_hierarchy(tokens: _Tokens) -> list[Joint]:
    joints: list[Joint] = []
    n_channels = 0
    names: set[str] = set()

    def joint(kind_line: int, parent: int, name: str) -> None:
        nonlocal n_channels
        if name in names:
            raise FormatError(f"{at(tokens.source, kind_line)}: joint name {name!r} is used twice")
        names.add(name)
        tokens.expect("{")
        tokens.expect("OFFSET")
        offset = np.array([tokens.number(f"the OFFSET of {name!r}") for _ in range(3)])
        tok, line = tokens.next("CHANNELS")
        if tok != "CHANNELS":
            raise FormatError(
                f"{at(tokens.source, line)}: joint {name!r} needs a CHANNELS line, found {tok!r}"
            )
        count_tok, line = tokens.next("the number of channels")
        if not count_tok.isdigit() or not 0 <= int(count_tok) <= 6:
            raise FormatError(f"{at(tokens.source, line)}: CHANNELS count {count_tok!r} is not 0..6")
        channels = [tokens.next(f"channel of {name!r}")[0] for _ in range(int(count_tok))]
        _check_channels(channels, name, line, tokens.source)
        index = len(joints)
        joints.append(Joint(name, parent, offset, tuple(channels), n_channels))
        n_channels += len(channels)
        while True:
            tok, line = tokens.next(f"JOINT, End Site or '}}' closing {name!r}")
            if tok == "}":
                return
            if tok == "JOINT":
                child, cline = tokens.next("a joint name")
                joint(cline, index, child)
            elif tok == "End":
                tokens.expect("Site")
                tokens.expect("{")
                tokens.expect("OFFSET")
                end = np.array([tokens.number(f"the End Site OFFSET of {name!r}") for _ in range(3)])
                tokens.expect("}")
                end_name = f"{name}_End"
                while end_name in names:
                    end_name += "_"
                names.add(end_name)
                joints.append(Joint(end_name, index, end, (), n_channels, end_site=True))
            else:
                raise FormatError(
                    f"{at(tokens.source, line)}: unexpected {tok!r} inside joint {name!r} (expected JOINT, "
                    "End Site or '}')"
                )

    while tokens.peek() is not None:
        tok, line = tokens.next("ROOT")
        if tok != "ROOT":
            raise FormatError(f"{at(tokens.source, line)}: expected ROOT, found {tok!r}")
        name, nline = tokens.next("the root's name")
        joint(nline, -1, name)
    if not joints:
        raise FormatError(f"{tokens.source}: the HIERARCHY has no ROOT joint")
    return joints


def parse_bvh(path: str | os.PathLike) -> BVH:
    """Parse a BVH file into its skeleton and channel values.

    Raises
    ------
    FormatError
        Missing ``HIERARCHY``/``MOTION``, unknown or repeated channels (a rotation order must name each axis once),
        a ``Frames:`` count the MOTION rows do not reach (truncated file), rows with too few or too many values,
        non-numeric or non-finite values, a non-positive ``Frame Time``. The message names the file and the line.
    """
    source = str(path)
    text = read_text(path, what="BVH file")
    lines = text.splitlines()
    first = next((k for k, ln in enumerate(lines) if ln.strip()), 0)
    if lines[first].strip() != "HIERARCHY":
        raise FormatError(f"{at(source, first + 1)}: not a BVH file (it must start with HIERARCHY)")
    motion_at = next((k for k, ln in enumerate(lines) if ln.strip() == "MOTION"), None)
    if motion_at is None:
        raise FormatError(f"{source}: no MOTION section; the file is truncated or not a BVH file")
    tokens = _Tokens(lines[:motion_at], source)
    tokens.expect("HIERARCHY")
    joints = _parse_hierarchy(tokens)
    n_channels = sum(len(j.channels) for j in joints)
    if n_channels == 0:
        raise FormatError(f"{source}: the skeleton has no channels; there is no motion to read")

    def header(k: int, key: str) -> str:
        if k >= len(lines) or not lines[k].strip().startswith(key):
            raise FormatError(f"{at(source, k + 1)}: expected '{key} …' after MOTION")
        return lines[k].strip()[len(key) :].strip()

    count = header(motion_at + 1, "Frames:")
    if not count.isdigit() or int(count) < 1:
        raise FormatError(f"{at(source, motion_at + 2)}: Frames: {count!r} is not a positive frame count")
    n_frames = int(count)
    step = header(motion_at + 2, "Frame Time:")
    if not _NUMBER.match(step) or not float(step) > 0:
        raise FormatError(
            f"{at(source, motion_at + 3)}: Frame Time: {step!r} is not a positive number of seconds"
        )
    rows = lines[motion_at + 3 :]
    while rows and not rows[-1].strip():
        rows.pop()
    start = motion_at + 4  # 1-based line of the first frame
    if len(rows) < n_frames:
        raise FormatError(
            f"{source}: Frames: {n_frames} but only {len(rows)} frame lines follow; the MOTION section is truncated"
        )
    if len(rows) > n_frames:
        raise FormatError(
            f"{at(source, start + n_frames)}: more frame lines than the {n_frames} Frames: announces"
        )
    motion = np.empty((n_frames, n_channels))
    for k, row in enumerate(rows):
        cells = row.split()
        if len(cells) != n_channels:
            raise FormatError(
                f"{at(source, start + k)}: {len(cells)} values where the skeleton has {n_channels} channels; the "
                "line is cut or the hierarchy does not match the motion"
            )
        try:
            motion[k] = [float(c) for c in cells]
        except ValueError:
            bad = next(c for c in cells if not _NUMBER.match(c))
            raise FormatError(f"{at(source, start + k)}: value {bad!r} is not a number") from None
        if not np.isfinite(motion[k]).all():
            raise FormatError(f"{at(source, start + k)}: a channel value is not finite (nan or inf)")
    return BVH(joints=tuple(joints), motion=motion, frame_time=float(step), source=source)


def _axis_rotation(axis: str, degrees: np.ndarray) -> np.ndarray:
    """Rotation matrices (n, 3, 3) about lab ``axis`` by ``degrees`` (right-handed, column vectors)."""
    a = np.radians(degrees)
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(a), np.zeros_like(a)
    rows = {
        "X": [[one, zero, zero], [zero, c, -s], [zero, s, c]],
        "Y": [[c, zero, s], [zero, one, zero], [-s, zero, c]],
        "Z": [[c, -s, zero], [s, c, zero], [zero, zero, one]],
    }[axis]
    return np.moveaxis(np.array(rows), (0, 1), (-2, -1))


def joint_positions(bvh: BVH) -> np.ndarray:
    """World positions of every joint and End Site, shape (n_frames, n_joints, 3), file units.

    Forward kinematics: a joint's local transform is a translation by its OFFSET (plus its position channels,
    when it has them) followed by its rotation channels composed **in the order the file lists them**
    (``Zrotation Xrotation Yrotation`` → ``R = Rz Rx Ry``, intrinsic), applied to column vectors; the world
    transform is the parent's times the local one.
    """
    n = bvh.n_frames
    rot = np.empty((len(bvh.joints), n, 3, 3))
    pos = np.empty((len(bvh.joints), n, 3))
    for i, joint in enumerate(bvh.joints):
        local_t = np.broadcast_to(joint.offset, (n, 3)).copy()
        local_r = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
        for k, channel in enumerate(joint.channels):
            values = bvh.motion[:, joint.first_channel + k]
            if channel in POSITIONS:
                local_t[:, POSITIONS.index(channel)] += values
            else:
                local_r = local_r @ _axis_rotation(channel[0], values)
        if joint.parent < 0:
            rot[i], pos[i] = local_r, local_t
        else:
            p = joint.parent
            pos[i] = pos[p] + np.einsum("nij,nj->ni", rot[p], local_t)
            rot[i] = rot[p] @ local_r
    return np.transpose(pos, (1, 0, 2))


def _namespace(names: list[str]) -> str | None:
    """The ``ns:`` prefix every joint name shares (Mixamo's ``mixamorig:``), else None."""
    if not names or not all(":" in n for n in names):
        return None
    prefixes = {n.split(":", 1)[0] for n in names}
    return f"{prefixes.pop()}:" if len(prefixes) == 1 else None


def read_bvh(path: str | os.PathLike, *, unit: str | None = None) -> Take:
    """Read a BVH file as a :class:`Take` of joint positions (every joint and End Site is a "marker").

    Parameters
    ----------
    path : path
        The ``.bvh`` file.
    unit : str, optional
        Length unit of OFFSETs and position channels (``cm``, ``m``, ``mm``, ``inch``). BVH does not state it;
        by default a skeleton under 5 units tall is taken to be in metres, any other in centimetres (the
        usual unit of BVH exporters), and ``metadata["unit_guess"]`` says so.

    Returns
    -------
    Take
        Positions in metres, shape (n_frames, n_joints, 3), at ``1 / Frame Time`` Hz. A namespace every joint
        shares (``mixamorig:``) is dropped from the names (``metadata["joint_namespace"]``); the rest pose's
        parent of every joint is in ``metadata["parents"]``. BVH skeletons are Y-up by convention
        (``lab_up = "y"``, a hint that preprocessing checks against the body).

    Raises
    ------
    FormatError
        See :func:`parse_bvh`.
    """
    bvh = parse_bvh(path)
    names = [j.name for j in bvh.joints]
    ns = _namespace([j.name for j in bvh.joints if not j.end_site])
    if ns:
        names = [n[len(ns) :] if n.startswith(ns) else n for n in names]
    xyz = joint_positions(bvh)
    meta: dict = {
        "frame_time": bvh.frame_time,
        "parents": {names[i]: (names[j.parent] if j.parent >= 0 else None) for i, j in enumerate(bvh.joints)},
        "rotation_orders": sorted(
            {"".join(c[0] for c in j.channels if c in ROTATIONS) for j in bvh.joints if j.channels}
        ),
    }
    if ns:
        meta["joint_namespace"] = ns[:-1]
    unit = None if unit is None else unit_override(unit, "")
    if unit is None:
        rest = np.zeros((len(bvh.joints), 3))
        for i, j in enumerate(bvh.joints):
            rest[i] = j.offset + (rest[j.parent] if j.parent >= 0 else 0.0)
        height = float(np.max(np.ptp(rest, axis=0))) if len(bvh.joints) > 1 else 0.0
        unit = "m" if 0 < height < METRE_HEIGHT_LIMIT else "cm"
        meta["unit_guess"] = (
            f"{unit} (BVH does not state its unit; the rest skeleton is {height:.3g} units tall; "
            "pass --unit to say otherwise)"
        )
    scale = unit_scale(unit, source=f"{path} (--unit)")
    meta.update(up_metadata("y", "BVH convention (Y up)"))
    rate = 1.0 / bvh.frame_time
    if abs(rate - round(rate)) < 1e-4 * rate:  # 'Frame Time: 0.033333' is 30 Hz written with 6 digits
        rate = float(round(rate))
    return Take(
        marker_names=tuple(names),
        positions=xyz * scale,
        sample_rate=rate,
        unit=canonical_unit(unit, source=str(path)),
        first_frame=0,
        format="bvh",
        source=str(path),
        metadata=meta,
    )


def write_bvh(bvh: BVH, path: str | os.PathLike) -> Path:
    """Write a parsed :class:`BVH` back as a BVH file (tabs, 6 decimals), atomically; ``parse_bvh`` reads it back."""
    path = Path(path)
    children: dict[int, list[int]] = {}
    for i, j in enumerate(bvh.joints):
        children.setdefault(j.parent, []).append(i)
    if not bvh.joints or bvh.joints[0].end_site:
        raise ParameterError("a BVH needs at least one joint with channels")
    out: list[str] = ["HIERARCHY"]

    def emit(i: int, depth: int) -> None:
        j = bvh.joints[i]
        pad = "\t" * depth
        off = " ".join(f"{v:.6f}" for v in j.offset)
        if j.end_site:
            out.extend([f"{pad}End Site", f"{pad}{{", f"{pad}\tOFFSET {off}", f"{pad}}}"])
            return
        out.append(f"{pad}{'ROOT' if j.parent < 0 else 'JOINT'} {j.name}")
        out.append(f"{pad}{{")
        out.append(f"{pad}\tOFFSET {off}")
        out.append(f"{pad}\tCHANNELS {len(j.channels)} {' '.join(j.channels)}".rstrip())
        for c in children.get(i, []):
            emit(c, depth + 1)
        out.append(f"{pad}}}")

    for root in children.get(-1, []):
        emit(root, 0)
    out += ["MOTION", f"Frames: {bvh.n_frames}", f"Frame Time: {bvh.frame_time:.7g}"]
    out += [" ".join(f"{v:.6f}" for v in row) for row in bvh.motion]
    with atomic_open(path, "w") as fh:
        fh.write("\n".join(out) + "\n")
    return path
