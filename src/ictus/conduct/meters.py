"""A gesture for every meter of a piece: pick the gesture of each meter section, and switch patterns at the bar
line without a jump in position or velocity.

Each section is adapted with its own gesture (:func:`ictus.conduct.adapt.adapt`), extended by one beat on each
side. Over the last beat interval before a section's first downbeat the two adapted trajectories are blended,
``x = (1 − w) x_A + w x_B`` with the C¹ smoothstep ``w = 3s² − 2s³`` (``s`` from 0 to 1 over the interval):
position and velocity are continuous (``w' = 0`` at both ends), the old pattern's last goal point is reached
at the interval's start and the new pattern's beat 1 at the downbeat.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ictus.conduct.adapt import adapt
from ictus.errors import ParameterError
from ictus.learn.gesture import GeneralisedGesture
from ictus.meter import parse_meter
from ictus.music.types import Beats, Trajectory


@dataclass(frozen=True)
class PatternSection:
    """Beats ``start`` … ``stop - 1`` are conducted with the gesture of ``time_signature``.

    ``start`` is a downbeat of that meter (or the first beat); ``start_s`` its time (0 for the first section).
    """

    start: int
    stop: int
    start_s: float
    time_signature: str


def gestures_by_meter(gestures, *, builtin: bool = True) -> dict[str, GeneralisedGesture]:
    """Gestures keyed by time signature label from a gesture, a list of them, a ``{label: gesture}`` mapping
    or a folder of gesture JSON files (paths allowed everywhere); built-ins fill the meters not given.

    Raises
    ------
    ParameterError
        Two gestures for one meter, or a folder without gesture files.
    """
    from ictus.conduct.builtin import BUILTIN_MODELS, builtin_gesture, gesture_time_signature
    from ictus.conduct.offline import load_gesture

    if gestures is None:
        given: list = []
    elif isinstance(gestures, Mapping):
        given = list(gestures.values())
    elif isinstance(gestures, list | tuple):
        given = list(gestures)
    else:
        given = [gestures]
    items: list = []
    for item in given:  # folders stand for the gesture files in them
        if isinstance(item, str | os.PathLike) and Path(item).is_dir():
            found = sorted(Path(item).glob("*.json"))
            if not found:
                raise ParameterError(f"--gesture folder {item} holds no gesture .json files")
            items.extend(found)
        else:
            items.append(item)
    out: dict[str, GeneralisedGesture] = {}
    for item in items:
        g = load_gesture(item)
        label = gesture_time_signature(g)
        if label in out:
            raise ParameterError(f"two gestures for {label} ({item}); give one gesture per meter")
        out[label] = g
    if builtin:
        for label in BUILTIN_MODELS:
            out.setdefault(label, builtin_gesture(label))
    return out


def pattern_sections(beats: Beats) -> list[PatternSection]:
    """The meter sections of ``beats`` (``metadata["meter_sections"]``, else one), each starting on a downbeat."""
    n = beats.n_beats
    raw = beats.metadata.get("meter_sections") or [
        (0.0, beats.metadata.get("time_signature", f"{beats.meter}/4"))
    ]
    starts = []
    for t0, label in raw:
        i = int(np.searchsorted(beats.times, float(t0) - 1e-9)) if starts else 0
        down = np.flatnonzero(beats.beat_in_bar[i:] == 1)
        j = i + int(down[0]) if (starts and down.size) else i
        if starts and (j <= starts[-1][0] or j >= n - 1):
            continue
        starts.append((j, parse_meter(label).label))
    bounds = [s for s, _ in starts] + [n]
    return [
        PatternSection(a, b, 0.0 if k == 0 else float(beats.times[a]), label)
        for k, ((a, label), b) in enumerate(zip(starts, bounds[1:], strict=True))
    ]


def _sub_beats(beats: Beats, lo: int, hi: int, labels: np.ndarray, meter: int) -> Beats:
    return Beats(times=beats.times[lo:hi], beat_in_bar=labels, meter=meter, confidence=beats.confidence,
                 source=beats.source)  # fmt: skip


def conduct_sections(
    gestures: Mapping[str, GeneralisedGesture],
    beats: Beats,
    *,
    rate: float,
    timing: str,
    gain: Callable[[np.ndarray], np.ndarray] | None,
    gain_limits: tuple[float, float],
    t_end: float,
) -> tuple[Trajectory, list[PatternSection]]:
    """Adapt each meter section with its gesture and blend at the switches (module docstring).

    Returns the whole piece's :class:`Trajectory` (``metadata["patterns"]`` lists the sections) and the sections.

    Raises
    ------
    ParameterError
        A section whose meter has no gesture.
    """
    sections = pattern_sections(beats)
    for sec in sections:
        if sec.time_signature not in gestures:
            raise ParameterError(
                f"the music is in {sec.time_signature} from {sec.start_s:.1f} s but no gesture beats "
                f"{sec.time_signature}; give one with --gesture (once per meter, or a folder)"
            )
    trajs = []
    for k, sec in enumerate(sections):
        g = gestures[sec.time_signature]
        m = g.meter
        lo = sec.start - 1 if k > 0 else sec.start
        hi = min(beats.n_beats, sec.stop + 1) if k + 1 < len(sections) else sec.stop
        labels = ((beats.beat_in_bar[lo:hi] - 1) % m + 1).astype(np.int64)
        own = beats.beat_in_bar[sec.start : sec.stop]
        labels[sec.start - lo : sec.start - lo + own.size] = (own - 1) % m + 1
        if k > 0:
            labels[0] = m  # the beat before the downbeat is this pattern's last beat
        if k + 1 < len(sections) and hi > sec.stop:
            labels[-1] = labels[-2] % m + 1  # the pattern carries on one beat into the next section
        sub = _sub_beats(beats, lo, hi, labels, m)
        trajs.append(adapt(g, sub, rate=rate, timing=timing, gain=gain, gain_limits=gain_limits, t_end=t_end))
    t = trajs[0].t
    pos, vel = trajs[0].position.copy(), trajs[0].velocity.copy()
    for k in range(1, len(sections)):
        t0, t1 = beats.times[sections[k].start - 1], beats.times[sections[k].start]
        a, b = trajs[k - 1], trajs[k]
        s = np.clip((t - t0) / (t1 - t0), 0.0, 1.0)
        w = s * s * (3 - 2 * s)
        dw = np.where((t > t0) & (t < t1), 6 * s * (1 - s) / (t1 - t0), 0.0)
        blend = (t >= t0) & (t <= t1)
        after = t > t1
        pos[blend] = (1 - w[blend, None]) * a.position[blend] + w[blend, None] * b.position[blend]
        vel[blend] = (
            (1 - w[blend, None]) * a.velocity[blend] + w[blend, None] * b.velocity[blend]
            + dw[blend, None] * (b.position[blend] - a.position[blend])
        )  # fmt: skip
        pos[after], vel[after] = b.position[after], b.velocity[after]
    meta = {
        **trajs[0].metadata,
        "patterns": [
            {
                "start_s": sec.start_s,
                "time_signature": sec.time_signature,
                "model": _name(gestures[sec.time_signature]),
            }
            for sec in sections
        ],
    }
    traj = Trajectory(
        t=t, position=pos, velocity=vel, channels=trajs[0].channels, beats=beats, rate=rate, gain=trajs[0].gain,
        metadata=meta,
    )  # fmt: skip
    return traj, sections


def _name(g: GeneralisedGesture) -> str:
    if "builtin" in g.metadata:
        return f"built-in {g.metadata['builtin']}"
    return f"model {g.metadata['model']}" if "model" in g.metadata else str(g.method)
