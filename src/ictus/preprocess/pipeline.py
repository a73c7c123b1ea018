"""The whole of paper §3.2: recording → gap filling → coronal projection → velocity → bars → normalisation.

:func:`extract_cycles` stops before normalisation (the figures need the raw cycles); :func:`preprocess` goes on
to :class:`~ictus.data.Gestures`.
"""

from __future__ import annotations

import logging
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.ndimage import binary_dilation

from ictus._validate import positive_float, positive_int
from ictus.data import CHANNELS_2D, CHANNELS_3D, Gestures, Recording
from ictus.errors import DataError, ParameterError, QualityWarning
from ictus.preprocess.derivative import derivative, window_length
from ictus.preprocess.gaps import fill_gaps
from ictus.preprocess.normalise import method_name
from ictus.preprocess.normalise import normalise as apply_normalisation
from ictus.preprocess.plane import coronal_frame, hand_centre, project, up_vector
from ictus.preprocess.segment import bar_lines, segment

logger = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class Cycles:
    """Un-normalised cycles of a recording and what happened to every bar.

    Attributes
    ----------
    data : array, shape (n_cycles, n_samples, n_dims)
        Positions (m, relative to the chest centroid) then velocities (m/s) of every kept bar.
    t : array, shape (n_samples,)
        Seconds from the bar line (``n * bar_duration / n_samples``).
    bars : array of int, shape (n_cycles,)
        Index of each kept bar in the recording.
    channels : tuple of str
        ``CHANNELS_2D`` or ``CHANNELS_3D``.
    bar_duration : float
        Mean duration of the kept bars, seconds.
    excluded : dict of int to str
        Bars left out and why (``"first"``, ``"last"``, ``"gap"``, ``"outside recording"``).
    signal : array, shape (n_frames, n_dims)
        The continuous projected positions and velocities (long gaps linearly bridged).
    lab_up : dict
        How the lab's vertical was chosen (:func:`resolve_up`): ``used``, ``source``, ``alignment``.
    """

    data: np.ndarray
    t: np.ndarray
    bars: np.ndarray
    channels: tuple[str, ...]
    bar_duration: float
    excluded: dict[int, str]
    signal: np.ndarray
    lab_up: dict = field(default_factory=dict)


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
                stacklevel=4,
            )
        return vec, {"used": _up_name(vec), "source": "given", "alignment": a}
    declared = metadata.get("lab_up")
    why = str(metadata.get("lab_up_source", "recording metadata"))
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
        warnings.warn(f"{doubted}; {instead} (override with --up)", QualityWarning, stacklevel=4)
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


def extract_cycles(
    recording: Recording,
    *,
    n_samples: int = 200,
    drop_first: int = 1,
    drop_last: int = 1,
    three_d: bool = False,
    window: float = 0.100,
    max_gap: float = 0.2,
    up: str | np.ndarray | None = "auto",
) -> Cycles:
    """Project, differentiate and segment ``recording`` into bars (paper §3.2 steps 1–3).

    Parameters are those of :func:`preprocess`. Bars touched by a gap longer than ``max_gap`` (or by the
    derivative window around it) are excluded and reported with a :class:`~ictus.errors.QualityWarning`.

    Raises
    ------
    DataError
        Fewer than 3 bars left. ParameterError for bad parameters.
    """
    if not isinstance(recording, Recording):
        raise ParameterError(f"recording must be an ictus.data.Recording, got {type(recording).__name__}")
    n_samples = positive_int(n_samples, "n_samples", minimum=8)
    drop_first = positive_int(drop_first, "drop_first", minimum=0)
    drop_last = positive_int(drop_last, "drop_last", minimum=0)
    fs = recording.sample_rate
    n_win = window_length(window, fs)
    max_gap = float(max_gap)

    # 1. gaps: the hand centre (NaN if any hand marker is missing) and every chest marker
    centre, centre_gap = fill_gaps(hand_centre(recording.hand), sample_rate=fs, max_gap=max_gap)
    chest, chest_gap = fill_gaps(recording.chest, sample_rate=fs, max_gap=max_gap)
    unfilled = centre_gap | chest_gap

    # 2. coronal plane and projection
    origin, axes = coronal_frame(chest, hand=centre, up=None)
    up_vec, up_info = resolve_up(up, recording.metadata, axes[:, 1])
    if up_vec is not None:
        along = axes[:, 1] @ up_vec
        if np.isfinite(along).any() and np.nanmedian(along) < 0:
            axes[:, :2] = -axes[:, :2]  # a half turn in the plane: the chest markers were right → left
            up_info["flipped"] = True
        else:
            up_info["flipped"] = False
    pos = project(centre, origin, axes)
    if not three_d:
        pos = pos[:, :2]
    pos = _bridge(pos)

    # 3. velocity
    vel = derivative(pos, sample_rate=fs, window=window)
    signal = np.concatenate([pos, vel], axis=1)
    bad_frames = (
        binary_dilation(unfilled, structure=np.ones(n_win, dtype=bool)) if unfilled.any() else unfilled
    )

    # 4. bars
    lines = bar_lines(recording.beat_times, recording.meter)
    cycles, inside = segment(signal, sample_rate=fs, lines=lines, n_samples=n_samples)
    n_bars = lines.size - 1
    excluded: dict[int, str] = {int(b): "outside recording" for b in np.flatnonzero(~inside)}
    recorded = np.flatnonzero(inside)  # first / last are counted among the bars actually recorded
    for b in recorded[: min(drop_first, recorded.size)]:
        excluded[int(b)] = "first"
    for b in recorded[max(recorded.size - drop_last, 0) :]:
        excluded.setdefault(int(b), "last")
    if bad_frames.any():
        frame_t = np.arange(recording.n_frames) / fs
        bar_of_frame = np.searchsorted(lines, frame_t[bad_frames], side="right") - 1
        gap_bars = np.unique(bar_of_frame[(bar_of_frame >= 0) & (bar_of_frame < n_bars)])
        new = [int(b) for b in gap_bars if int(b) not in excluded]
        for b in new:
            excluded[b] = "gap"
        if new:
            warnings.warn(
                f"{len(new)} bar(s) excluded for marker gaps longer than {max_gap:g} s: {new}",
                QualityWarning,
                stacklevel=3,
            )
    keep = np.array([b not in excluded for b in range(n_bars)], dtype=bool)
    if keep.sum() < 3:
        reasons = ", ".join(f"bar {b}: {r}" for b, r in sorted(excluded.items()))
        raise DataError(f"only {int(keep.sum())} of {n_bars} bars are usable, need at least 3 ({reasons})")
    durations = np.diff(lines)[keep]
    bar_duration = float(durations.mean())
    t = np.arange(n_samples) * bar_duration / n_samples
    logger.debug("kept %d of %d bars; excluded %s", int(keep.sum()), n_bars, excluded)
    return Cycles(
        data=cycles[keep],
        t=t,
        bars=np.flatnonzero(keep).astype(np.int64),
        channels=CHANNELS_3D if three_d else CHANNELS_2D,
        bar_duration=bar_duration,
        excluded=dict(sorted(excluded.items())),
        signal=signal,
        lab_up=up_info,
    )


def preprocess(
    recording: Recording,
    *,
    n_samples: int = 200,
    normalisation: str = "cycle_mean",
    drop_first: int = 1,
    drop_last: int = 1,
    three_d: bool = False,
    window: float = 0.100,
    max_gap: float = 0.2,
    up: str | np.ndarray | None = "auto",
    progress: Callable[[str, int, int], None] | None = None,
) -> Gestures:
    """Turn a recording into normalised basic gestures (paper §3.2).

    Parameters
    ----------
    recording : Recording
        Hand and chest markers with beat times.
    n_samples : int
        Samples per bar (paper: 200, i.e. 100 Hz over a 2 s bar).
    normalisation : {"cycle_mean", "detrend_scale", "none"}
        Method 2 (default), method 1, or none (hyphenated spellings accepted).
    drop_first, drop_last : int
        Bars dropped at the start and the end (warm-up / cool-down; paper: 1 each).
    three_d : bool
        Keep the depth coordinate (channels ``pos_x, pos_y, pos_z, vel_x, vel_y, vel_z``).
    window : float
        Derivative regression window, seconds (paper: 0.100).
    max_gap : float
        Longest marker gap (s) filled by interpolation; bars with longer gaps are excluded.
    up : {"auto", "x", "y", "z", "-x", "-y", "-z"}, array (3,) or None
        The lab's vertical, used only to make y point up whatever the chest marker order; ``"auto"`` takes
        ``recording.metadata["lab_up"]`` (written by the readers and the simulator) when the chest agrees
        with it, else the lab axis closest to the chest's vertical (see :func:`resolve_up`); None trusts the
        marker order (0 left, 1 right). The choice is recorded in ``metadata["preprocess"]["lab_up"]``.
    progress : callable, optional
        ``progress(description, completed, total)``.

    Returns
    -------
    Gestures
        ``(n_cycles, n_samples, 4 or 6)``; ``bars`` the kept bar indices; metadata: the recording's,
        plus ``preprocess`` (parameters, ``excluded_bars`` {bar: reason}, ``cycle_means`` (n_cycles, n_dims)
        of the un-normalised cycles).

    Raises
    ------
    DataError
        Fewer than 3 usable bars. ParameterError for bad parameters.

    Examples
    --------
    >>> from ictus.simulate import simulate
    >>> preprocess(simulate(n_bars=40, random_state=0).recording).shape
    (38, 200, 4)
    """
    method = method_name(normalisation)
    positive_float(window, "window")
    cyc = extract_cycles(
        recording,
        n_samples=n_samples,
        drop_first=drop_first,
        drop_last=drop_last,
        three_d=three_d,
        window=window,
        max_gap=max_gap,
        up=up,
    )
    if progress is not None:
        progress("preprocess", 1, 2)
    data = apply_normalisation(cyc.data, method)
    meta = dict(recording.metadata)
    meta["preprocess"] = {
        "n_samples": int(n_samples),
        "normalisation": method,
        "drop_first": int(drop_first),
        "drop_last": int(drop_last),
        "three_d": bool(three_d),
        "window": float(window),
        "max_gap": float(max_gap),
        "up": up if isinstance(up, str) or up is None else [float(v) for v in np.ravel(up)],
        "sample_rate": recording.sample_rate,
        "n_bars": int(recording.n_bars),
        "lab_up": cyc.lab_up,
        "excluded_bars": {str(b): r for b, r in cyc.excluded.items()},
        "cycle_means": cyc.data.mean(axis=1).tolist(),
    }
    if progress is not None:
        progress("preprocess", 2, 2)
    return Gestures(
        data=data,
        t=cyc.t,
        channels=cyc.channels,
        bars=cyc.bars,
        bar_duration=cyc.bar_duration,
        meter=recording.meter,
        normalisation=method,
        metadata=meta,
    )
