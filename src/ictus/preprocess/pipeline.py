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
from ictus.preprocess.derivative import window_length
from ictus.preprocess.frame import DETECT_UP_ALIGNMENT, MIN_UP_ALIGNMENT, project_hand, resolve_up
from ictus.preprocess.normalise import method_name
from ictus.preprocess.normalise import normalise as apply_normalisation
from ictus.preprocess.segment import bar_lines, segment

__all__ = ["DETECT_UP_ALIGNMENT", "MIN_UP_ALIGNMENT", "Cycles", "extract_cycles", "preprocess", "resolve_up"]

logger = logging.getLogger(__name__)

#: Most samples per bar a cycle may be resampled to (a 10 s bar at 1 kHz); bounds the cycles' memory.
MAX_SAMPLES_PER_BAR = 10_000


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
    frame : dict
        How the chest frame was built (:func:`ictus.preprocess.frame.chest_frame`): ``method``, ``note``.
    """

    data: np.ndarray
    t: np.ndarray
    bars: np.ndarray
    channels: tuple[str, ...]
    bar_duration: float
    excluded: dict[int, str]
    signal: np.ndarray
    lab_up: dict = field(default_factory=dict)
    frame: dict = field(default_factory=dict)


def too_few_bars(
    n_usable: int, n_bars: int, *, dropped_first: int, dropped_last: int, reasons: str = ""
) -> str:
    """The one message for a take too short to give 3 bars, with the ``--keep-first/--keep-last`` hint."""
    text = f"only {n_usable} of {n_bars} bars are usable, need at least 3"
    if reasons:
        text += f" ({reasons})"
    regain = dropped_first + dropped_last
    if n_usable + regain >= 3 and regain:
        flags = " and ".join(
            f for f, n in (("--keep-first", dropped_first), ("--keep-last", dropped_last)) if n
        )
        text += f"; {flags} would keep the warm-up/cool-down bar(s) and reach {n_usable + regain}"
    else:
        text += "; record a longer take (or give a faster tempo if the beats are wrong)"
    return text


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
    n_samples = positive_int(n_samples, "n_samples", minimum=8, maximum=MAX_SAMPLES_PER_BAR)
    drop_first = positive_int(drop_first, "drop_first", minimum=0)
    drop_last = positive_int(drop_last, "drop_last", minimum=0)
    fs = recording.sample_rate
    n_win = window_length(window, fs)
    max_gap = float(max_gap)

    # 1.-3. gaps (hand centre and every chest marker), the chest frame, projection and velocity
    projection = project_hand(
        recording.hand,
        recording.chest,
        sample_rate=fs,
        metadata=recording.metadata,
        up=up,
        three_d=three_d,
        window=window,
        max_gap=max_gap,
    )
    signal, unfilled, up_info = projection.signal, projection.unfilled, projection.lab_up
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
        first = sum(1 for r in excluded.values() if r == "first")
        last = sum(1 for r in excluded.values() if r == "last")
        raise DataError(
            too_few_bars(int(keep.sum()), n_bars, dropped_first=first, dropped_last=last, reasons=reasons)
        )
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
        frame=projection.frame,
    )


def _consistency(cyc: Cycles, data: np.ndarray, recording: Recording) -> dict:
    """The consistency score of the cycles; ``warning`` when it is low or another period is clearly better."""
    from ictus.preprocess.consistency import (
        CLEARLY_BETTER,
        LOW_CONSISTENCY,
        explained_variance,
        position_score,
    )

    scores = explained_variance(data)
    pos = position_score(scores, cyc.channels)
    out: dict = {
        "method": "share of variance explained by the mean cycle, adjusted for the number of cycles",
        "per_channel": {c: float(v) for c, v in zip(cyc.channels, scores, strict=True)},
        "positions": pos,
    }
    bpm = 60.0 * recording.meter / cyc.bar_duration  # [beats/bar] * [60 s/min] / [s/bar]
    summary = f"consistency: the mean cycle explains {100 * pos:.0f} % of the position variance"
    better = None
    try:
        from ictus.preprocess.period import estimate_period

        est = estimate_period(
            cyc.signal,
            sample_rate=recording.sample_rate,
            meter=recording.meter,
            n_samples=50,
            n_grid=9,
            polish=False,
        )
    except (DataError, ParameterError):
        est = None
    hint = None
    if est is not None:
        out["best_period"] = {"bar_period": est.bar_period, "bpm": est.bpm, "positions": est.consistency}
        hint = (
            f"the motion repeats best every {est.bar_period:.2f} s ({est.bpm:.0f} BPM at {recording.meter} "
            f"beats per bar), explaining {100 * est.consistency:.0f} %"
        )
        if est.consistency >= pos + CLEARLY_BETTER and est.consistency >= 1.5 * max(pos, 0.0):
            better = (
                f"{hint}; these bars ({bpm:.0f} BPM) explain {100 * pos:.0f} %: check --bpm/--beats "
                "(or try --bpm auto)"
            )
    out["summary"] = summary
    if better:
        out["warning"] = better
    elif np.isfinite(pos) and pos < LOW_CONSISTENCY:
        out["warning"] = (
            f"the bars hardly repeat: the mean cycle explains only {100 * pos:.0f} % of the position variance "
            "(wrong beats, or a movement that is not periodic with the bar)"
        )
        if hint is not None and est.consistency > pos + CLEARLY_BETTER / 2:
            out["warning"] += f"; {hint}"
    if "warning" in out:  # the library logs it; preprocess_take and the command line warn
        logger.info(out["warning"])
    return out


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
    consistency = _consistency(cyc, data, recording)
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
        "chest_frame": cyc.frame,
        "excluded_bars": {str(b): r for b, r in cyc.excluded.items()},
        "cycle_means": cyc.data.mean(axis=1).tolist(),
        "consistency": consistency,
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
