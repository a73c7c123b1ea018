"""One step from a raw take to gestures: read → check the vertical → pick markers → beats → preprocess → outliers.

:func:`preprocess_take` is what ``ictus preprocess`` and ``ictus learn TAKE`` (and batch runs) call; the CLI only
parses options and prints :attr:`TakeResult.notes`.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ictus.data import Gestures, Recording
from ictus.errors import DataError, ParameterError

logger = logging.getLogger(__name__)

#: fewer cycles than this make robust z-scores of outliers meaningless: the screening is skipped and said so
MIN_OUTLIER_CYCLES = 8
OUTLIER_MODES = ("flag", "drop", "skip")


def parse_meter(value: int | str | None) -> int | None:
    """Beats per bar from ``4``, ``"4"``, ``"3/4"`` or ``"6/8"`` (compound duple: 2); None stays None."""
    if value is None:
        return None
    if isinstance(value, int | np.integer) and not isinstance(value, bool):
        top, bottom = int(value), 4
    else:
        text = str(value).strip()
        head, _, tail = text.partition("/")
        if not head.isdigit() or (tail and not tail.strip().isdigit()):
            raise ParameterError(f"--meter must look like 4/4, 3/4, 6/8 or a number of beats, got {value!r}")
        top, bottom = int(head), int(tail) if tail else 4
    if not 1 <= top <= 16:
        raise ParameterError(f"--meter must have 1 to 16 beats per bar, got {value!r}")
    if bottom == 8 and top % 3 == 0 and top > 3:
        return top // 3  # 6/8, 9/8, 12/8: compound meters beat in dotted quarters
    return top


def parse_bpm(value: float | str | None) -> float | str | None:
    """``"auto"`` (estimate from the motion), a positive tempo in BPM, or None."""
    if value is None:
        return None
    if isinstance(value, str):
        if value.strip().lower() == "auto":
            return "auto"
        try:
            value = float(value)
        except ValueError:
            raise ParameterError(
                f"--bpm must be a tempo in beats per minute or 'auto', got {value!r}"
            ) from None
    from ictus.io.beats_source import check_bpm

    return check_bpm(value)


@dataclass(frozen=True, eq=False)
class TakeResult:
    """What :func:`preprocess_take` produced and what to tell the user.

    Attributes
    ----------
    gestures : Gestures
        The preprocessed (and outlier-screened) cycles; ``metadata`` carries the provenance.
    recording : Recording
        The recording they came from.
    period : PeriodEstimate or None
        The estimate, with ``--bpm auto``.
    outliers : OutlierReport or None
        None when skipped (asked, or fewer than :data:`MIN_OUTLIER_CYCLES` cycles).
    notes : tuple of str
        One line per decision (vertical, chest frame, period, consistency, outliers), in order.
    """

    gestures: Gestures
    recording: Recording
    period: object | None
    outliers: object | None
    notes: tuple[str, ...]


def preprocess_take(
    path: str | os.PathLike,
    *,
    hand: str | Sequence[str] | None = None,
    chest: str | Sequence[str] | None = None,
    take: str | None = None,
    beats: str | os.PathLike | None = None,
    bpm: float | str | None = None,
    first_beat: float | None = None,
    meter: int | str | None = None,
    unit: str | None = None,
    up: str | None = "auto",
    n_samples: int = 200,
    normalisation: str = "cycle_mean",
    drop_first: int = 1,
    drop_last: int = 1,
    three_d: bool = False,
    window: float = 0.100,
    max_gap: float = 0.2,
    outliers: str = "flag",
    outlier_threshold: float = 3.5,
    beat_detector: Callable | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> TakeResult:
    """Read a motion-capture file (or an ictus recording ``.npz``) and preprocess it into gestures.

    Parameters
    ----------
    path : path
        Any file :func:`ictus.io.readers.read_take` reads, or an ictus recording ``.npz``.
    hand, chest, take, unit
        Marker (joint, rigid-body) names; the recording inside a ``.mat``; a unit override.
    beats, bpm, first_beat, meter
        The metronome: a beat file or audio, or ``bpm`` (``"auto"`` estimates it from the motion,
        :func:`ictus.preprocess.period.estimate_period`), the first (down)beat in seconds, beats per bar
        (``4``, ``"3/4"``, ``"6/8"``; with ``bpm="auto"`` and no meter, estimated).
    up : {"auto", "x", "y", "z", "-x", "-y", "-z"} or None
        ``"auto"``: the file's declaration checked against the body (:func:`ictus.io.body.body_vertical`);
        an axis overrides it; None trusts the chest marker order.
    n_samples, normalisation, drop_first, drop_last, three_d, window, max_gap
        As in :func:`ictus.preprocess.preprocess`.
    outliers : {"flag", "drop", "skip"}
        Screen and record outlier cycles, drop them too, or do not screen. Skipped (and said so) below
        :data:`MIN_OUTLIER_CYCLES` cycles.
    outlier_threshold : float
        Robust z-score limit.
    beat_detector : callable(path, meter) -> array, optional
        Finds the clicks when ``beats`` is an audio file (the CLI passes
        :func:`ictus.music.metronome.beats_from_audio`).
    progress : callable, optional
        ``progress(description, completed, total)``.

    Returns
    -------
    TakeResult

    Raises
    ------
    FormatError, ParameterError, DataError
        Unreadable file, bad options, unusable data (one line each; see the readers and ``preprocess``).

    Examples
    --------
    The shared dance repeats only loosely with the bar, and says so with a :class:`~ictus.errors.QualityWarning`:

    >>> import warnings
    >>> from ictus.io.shared import shared_data_path
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     r = preprocess_take(shared_data_path("mocap_toolbox", "mcdemo_dance2_walk2.mat"), take="dance2",
    ...                         hand="Finger_R", bpm=115)
    >>> r.gestures.n_dims, r.recording.meter
    (4, 4)
    >>> any("hardly repeat" in str(w.message) for w in caught)
    True
    """
    from ictus.io.readers import detect_format, read_recording, read_take, recording_from_take
    from ictus.preprocess.pipeline import too_few_bars

    def refuse_too_few_bars(n_bars: int, reasons: str) -> None:
        """One DataError for a take of ``n_bars`` whole bars that leaves fewer than 3 after the drops."""
        raise DataError(
            f"{path}: "
            + too_few_bars(
                max(n_bars - drop_first - drop_last, 0),
                n_bars,
                dropped_first=min(drop_first, n_bars),
                dropped_last=min(drop_last, max(n_bars - drop_first, 0)),
                reasons=reasons,
            )
        )

    if not isinstance(outliers, str) or outliers not in OUTLIER_MODES:
        raise ParameterError(f"outliers must be one of {', '.join(OUTLIER_MODES)}, got {outliers!r}")
    bpm = parse_bpm(bpm)
    meter_n = parse_meter(meter)
    if up is not None and str(up).strip().lower() == "none":
        up = None
    path = Path(path)
    notes: list[str] = []
    fmt = detect_format(path)
    period = None
    if fmt == "npz" and bpm != "auto":
        if take is not None:
            raise ParameterError(
                f"--take picks one recording of a MoCap Toolbox .mat file; {path} is an ictus .npz"
            )
        rec = read_recording(
            path,
            beats=beats,
            bpm=bpm,
            first_beat=first_beat,
            meter=meter_n,
            unit=unit,
            beat_detector=beat_detector,
        )
    else:
        from ictus.io.body import apply_up_override, body_vertical
        from ictus.io.select import select_markers

        if fmt == "npz":
            from ictus.io.npz import load_recording
            from ictus.io.readers import take_from_recording

            source = take_from_recording(load_recording(path), source=str(path))
        else:
            source = read_take(path, unit=unit, format=fmt, take=take)
        vertical = body_vertical(source)
        if up is not None and str(up).strip().lower() != "auto":
            vertical = apply_up_override(vertical, str(up))
        notes.append(vertical.note)
        selection = select_markers(source, hand=hand, chest=chest)
        if selection.chest_from.startswith("auto") or selection.hand_from.startswith("auto"):
            notes.append(
                f"markers: hand {', '.join(selection.hand)} ({selection.hand_from}); chest "
                f"{', '.join(selection.chest)} ({selection.chest_from})"
            )
        extra = vertical.metadata()
        if bpm == "auto":
            if beats is not None:
                raise ParameterError(
                    "--bpm auto estimates the beats from the motion; drop --beats (or --bpm)"
                )
            from ictus.preprocess.frame import project_hand
            from ictus.preprocess.period import estimate_period

            meta = {**source.metadata, **extra, "chest_markers": list(selection.chest)}
            signal = project_hand(
                source.markers(selection.hand),
                source.markers(selection.chest),
                sample_rate=source.sample_rate,
                metadata=meta,
                up=up,
                three_d=True,
                window=window,
                max_gap=max_gap,
            ).signal
            period = estimate_period(
                signal,
                sample_rate=source.sample_rate,
                meter=meter_n,
                first_beat=first_beat,
                channels=None if three_d else (0, 1, 3, 4),
                n_samples=n_samples,
                drop_first=drop_first,
                drop_last=drop_last,
            )
            notes.extend(period.notes())
            bpm, first_beat, meter_n = period.bpm, period.first_downbeat, period.beats_per_bar
            extra["tempo_estimate"] = period.metadata()
        if bpm is not None:
            # bpm is positive and finite here: parse_bpm checked the user's, an estimate is 60 * beats / bar
            bar_s = 60.0 * (meter_n or 4) / float(bpm)  # [s/bar]
            start = float(first_beat or 0.0)
            last = (source.n_frames - 1) / source.sample_rate
            whole = int(np.floor((last - start) / bar_s + 1e-9)) if last > start else 0
            if 0 <= whole - drop_first - drop_last < 3:
                refuse_too_few_bars(
                    whole, f"{whole} whole bars of {meter_n or 4} beats at {float(bpm):g} BPM in {last:.2f} s"
                )
        rec = recording_from_take(
            source,
            hand=list(selection.hand),
            chest=list(selection.chest),
            beats=beats,
            bpm=bpm,
            first_beat=first_beat,
            meter=meter_n or 4,
            beat_detector=beat_detector,
        )
        rec = Recording(
            hand=rec.hand,
            chest=rec.chest,
            sample_rate=rec.sample_rate,
            beat_times=rec.beat_times,
            meter=rec.meter,
            metadata={**rec.metadata, **extra},
        )
    n_bars = rec.n_bars
    if n_bars - drop_first - drop_last < 3:
        refuse_too_few_bars(n_bars, f"{n_bars} whole bars of {rec.meter} beats in the take")
    from ictus.preprocess.pipeline import preprocess

    gestures = preprocess(
        rec,
        n_samples=n_samples,
        normalisation=normalisation,
        drop_first=drop_first,
        drop_last=drop_last,
        three_d=three_d,
        window=window,
        max_gap=max_gap,
        up=up,
        progress=progress,
    )
    pre = gestures.metadata["preprocess"]
    frame = pre.get("chest_frame", {})
    if frame.get("method") == "shoulder line + vertical":
        notes.append(f"chest frame: {frame['note']}")
    consistency = pre.get("consistency")
    if consistency:
        notes.append(consistency["summary"])
        if consistency.get("warning"):
            import warnings

            from ictus.errors import QualityWarning

            warnings.warn(consistency["warning"], QualityWarning, stacklevel=2)
    report = None
    if outliers != "skip":
        if gestures.n_cycles < MIN_OUTLIER_CYCLES:
            notes.append(
                f"outliers: not screened: {gestures.n_cycles} cycles are too few for robust z-scores "
                f"(need {MIN_OUTLIER_CYCLES})"
            )
        else:
            from ictus.preprocess.outliers import drop_outliers, find_outliers, flag_outliers

            report = find_outliers(gestures, threshold=outlier_threshold)
            gestures, report = (drop_outliers if outliers == "drop" else flag_outliers)(gestures, report)
    return TakeResult(gestures=gestures, recording=rec, period=period, outliers=report, notes=tuple(notes))
