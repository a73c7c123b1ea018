"""Read a recording from any supported file, choosing the reader by content and extension.

ictus NPZ, OptiTrack Motive CSV, Qualisys TSV, C3D, MoCap Toolbox ``.mat``, BVH and ictus's plain CSV
(``docs/mocap-formats.md``): a
motion-capture file becomes a :class:`~ictus.io.take.Take`, then a :class:`~ictus.data.Recording` once the
hand and chest markers and the metronome beats are known.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ictus._validate import positive_int
from ictus.data import Recording
from ictus.errors import DataError, FormatError, ParameterError
from ictus.io.inputs import as_path, require_file
from ictus.io.kinds import wrong_kind
from ictus.io.npz import load_recording, read_npz, recording_from_arrays
from ictus.io.take import Take

if TYPE_CHECKING:
    from ictus.io.beats_source import BeatDetector

logger = logging.getLogger(__name__)

FORMATS = ("npz", "motive", "qualisys", "c3d", "mocap_toolbox", "bvh", "plain_csv")
#: a hand that moves less than this (metres) over a whole take is not conducting: wrong unit or markers
MIN_HAND_EXTENT_M = 0.002
_EXTENSIONS = {
    ".npz": "npz",
    ".tsv": "qualisys",
    ".c3d": "c3d",
    ".mat": "mocap_toolbox",
    ".bvh": "bvh",
    ".csv": "plain_csv",
    ".txt": "plain_csv",
}


def detect_format(path: str | os.PathLike) -> str:
    """The format of ``path``: one of :data:`FORMATS`.

    The content decides first (zip archive, ``Format Version`` row, Qualisys header keys, a ``MATLAB`` text
    header, a ``HIERARCHY`` line, the C3D header byte 0x50), then the extension.

    Raises
    ------
    FormatError
        Missing, empty or unrecognised file.
    """
    path = require_file(path)
    with open(path, "rb") as fh:
        head = fh.read(512)
    if not head.strip():
        raise FormatError(f"{path}: the file is empty")
    suffix = path.suffix.lower()
    if head[:4] == b"PK\x03\x04":
        return "npz"
    text = head.lstrip(b"\xef\xbb\xbf")
    if text.startswith(b"Format Version"):
        return "motive"
    if text.startswith((b"NO_OF_FRAMES", b"NO_OF_CAMERAS", b"NO_OF_MARKERS", b"FREQUENCY")):
        return "qualisys"
    if text.startswith(b"MATLAB"):
        return "mocap_toolbox"
    if text.lstrip().startswith(b"HIERARCHY"):
        return "bvh"
    if suffix == ".c3d" or (len(head) >= 2 and head[1] == 0x50 and b"\x00" in head[:16]):
        return "c3d"
    if suffix in _EXTENSIONS:
        return _EXTENSIONS[suffix]
    raise FormatError(
        f"{path}: unrecognised recording format {suffix or '(no extension)'!r}; expected .npz, a Motive .csv, "
        f"a Qualisys .tsv, .c3d, a MoCap Toolbox .mat, .bvh or a plain .csv{wrong_kind(path, 'take')}"
    )


def take_from_recording(recording: Recording, *, source: str = "recording") -> Take:
    """The markers of a :class:`Recording` as a :class:`Take` with rigid bodies ``Hand`` and ``Chest``.

    Markers are named ``Hand:Marker1`` … and ``Chest:Marker1`` … (Motive's convention), so every writer's
    output is recognised again by the hand/chest auto-detection.
    """
    hand = [f"Hand:Marker{i + 1}" for i in range(recording.hand.shape[1])]
    chest = [f"Chest:Marker{i + 1}" for i in range(recording.chest.shape[1])]
    return Take(
        marker_names=(*hand, *chest),
        positions=np.concatenate([recording.hand, recording.chest], axis=1),
        sample_rate=recording.sample_rate,
        rigid_bodies={"Hand": tuple(hand), "Chest": tuple(chest)},
        unit="m",
        first_frame=0,
        format="npz",
        source=source,
        metadata={k: v for k, v in recording.metadata.items() if isinstance(v, str | int | float | bool)},
    )


def read_take(
    path: str | os.PathLike,
    *,
    unit: str | None = None,
    format: str | None = None,
    take: str | None = None,
) -> Take:
    """Read the markers of any supported motion-capture file (or an ictus recording ``.npz``).

    Parameters
    ----------
    path : path
        The file.
    unit : str, optional
        Override the length unit the file states (``mm``, ``cm``, ``m``, ``inch``); not for ``.npz``.
    format : str, optional
        Force a reader (one of :data:`FORMATS`) instead of detecting it.
    take : str, optional
        The recording to read from a file that holds several (a MoCap Toolbox ``.mat``); refused for others.

    Returns
    -------
    Take
        Positions in metres, shape (n_frames, n_markers, 3).

    Raises
    ------
    FormatError
        Unrecognised, truncated or corrupt file; the message names the file and, for text files, the line.
    DataError
        Values that cannot be real positions (farther than 1 km from the origin: wrong values or unit).
    """
    fmt = format or detect_format(path)
    if take is not None and fmt != "mocap_toolbox":
        raise ParameterError(
            f"--take {take} picks one recording of a MoCap Toolbox .mat file; {path} is {fmt} and holds one take"
        )
    if fmt == "mocap_toolbox":
        from ictus.io.mocap_toolbox import read_mocap_toolbox

        return read_mocap_toolbox(path, unit=unit, take=take)
    if fmt == "npz":
        if unit is not None:
            raise ParameterError("an ictus .npz recording is always in metres; drop the unit override")
        return take_from_recording(load_recording(path), source=str(path))
    if fmt == "motive":
        from ictus.io.motive import read_motive as reader
    elif fmt == "qualisys":
        from ictus.io.qualisys import read_qualisys as reader
    elif fmt == "c3d":
        from ictus.io.c3d import read_c3d as reader
    elif fmt == "bvh":
        from ictus.io.bvh import read_bvh as reader
    elif fmt == "plain_csv":
        from ictus.io.plain_csv import read_plain_csv as reader
    else:
        raise ParameterError(f"unknown format {fmt!r}; expected one of {', '.join(FORMATS)}")
    return reader(path, unit=unit)


def write_take(take: Take, path: str | os.PathLike, *, format: str | None = None) -> Path:
    """Write ``take`` as ``format`` (default from the extension: .c3d, .tsv, .mat, .csv = Motive; .npz is refused).

    ``plain_csv`` must be asked for explicitly, as both it and Motive use ``.csv``. BVH needs a skeleton, which
    a take of marker positions does not have (``ictus.io.bvh.write_bvh`` writes a parsed BVH).
    """
    path = Path(path)
    fmt = format or {".c3d": "c3d", ".tsv": "qualisys", ".csv": "motive", ".mat": "mocap_toolbox"}.get(
        path.suffix.lower()
    )
    if fmt == "mocap_toolbox":
        from ictus.io.mocap_toolbox import write_mocap_toolbox

        return write_mocap_toolbox(take, path)
    if fmt == "motive":
        from ictus.io.motive import write_motive

        return write_motive(take, path)
    if fmt == "qualisys":
        from ictus.io.qualisys import write_qualisys

        return write_qualisys(take, path)
    if fmt == "c3d":
        from ictus.io.c3d import write_c3d

        return write_c3d(take, path)
    if fmt == "plain_csv":
        from ictus.io.plain_csv import write_plain_csv

        return write_plain_csv(take, path)
    raise ParameterError(
        f"cannot write a take as {fmt or path.suffix!r}; use .csv (Motive), .tsv (Qualisys), .c3d, .mat "
        "(MoCap Toolbox) or format='plain_csv'"
    )


def recording_from_take(
    take: Take,
    *,
    hand: str | Sequence[str] | None = None,
    chest: str | Sequence[str] | None = None,
    beats: str | os.PathLike | None = None,
    bpm: float | None = None,
    first_beat: float | None = None,
    meter: int = 4,
    beat_detector: BeatDetector | None = None,
) -> Recording:
    """Build a :class:`Recording` from a take: pick the hand and chest markers, attach the metronome beats.

    See :func:`read_recording` for the parameters.

    Raises
    ------
    ParameterError
        Unknown or ambiguous marker names, missing or conflicting beat options.
    DataError
        Too few chest markers, a hand or chest never seen, fewer than 3 bars of beats in the take.
    """
    from ictus.io.beats_source import resolve_beats
    from ictus.io.select import select_markers

    selection = select_markers(take, hand=hand, chest=chest)
    beat_source = resolve_beats(
        duration=float(take.times[-1]),
        beats=beats,
        bpm=bpm,
        first_beat=first_beat,
        meter=meter,
        source=take.source,
        beat_detector=beat_detector,
    )
    hand_xyz = take.markers(selection.hand)
    chest_xyz = take.markers(selection.chest)
    for role, names, xyz in (("hand", selection.hand, hand_xyz), ("chest", selection.chest, chest_xyz)):
        never = [n for k, n in enumerate(names) if np.isnan(xyz[:, k]).any(axis=-1).all()]
        if never:
            raise DataError(f"{take.source}: {role} marker(s) {', '.join(never)} have no data in any frame")
    # every hand marker has data somewhere (checked above), so these reductions see no all-NaN slice
    extent = float(np.max(np.nanmax(hand_xyz, axis=0) - np.nanmin(hand_xyz, axis=0)))
    if extent < MIN_HAND_EXTENT_M:
        raise DataError(
            f"{take.source}: the hand ({', '.join(selection.hand)}) moves only {extent * 1000:.3g} mm over the "
            f"take; a conducting hand moves tens of centimetres, so the length unit ({take.unit}) is probably "
            "wrong (pass --unit) or the wrong markers were chosen"
        )
    metadata = {
        "source": take.source,
        "format": take.format,
        "unit": take.unit,
        "first_frame": take.first_frame,
        "hand_markers": list(selection.hand),
        "chest_markers": list(selection.chest),
        "beats": beat_source.description,
    }
    # the lab's vertical when the format tells (or its convention implies it): preprocess(up="auto") uses it
    for key in ("lab_up", "lab_up_source"):
        if key in take.metadata:
            metadata[key] = take.metadata[key]
    try:
        return Recording(
            hand=hand_xyz,
            chest=chest_xyz,
            sample_rate=take.sample_rate,
            beat_times=beat_source.times,
            meter=meter,
            metadata=metadata,
        )
    except DataError as exc:
        raise DataError(f"{take.source}: {exc}") from None


def read_recording(
    path: str | os.PathLike,
    *,
    hand: str | Sequence[str] | None = None,
    chest: str | Sequence[str] | None = None,
    beats: str | os.PathLike | None = None,
    bpm: float | None = None,
    first_beat: float | None = None,
    meter: int | None = None,
    unit: str | None = None,
    beat_detector: BeatDetector | None = None,
) -> Recording:
    """Read ``path`` into a :class:`Recording`.

    Parameters
    ----------
    path : path
        The take: ``.npz`` (ictus), Motive ``.csv``, Qualisys ``.tsv``, ``.c3d`` or a plain ``.csv``.
    hand, chest : str or list of str, optional
        Rigid-body, marker-group or marker names of the hand and the chest (a comma-separated string or a
        list); auto-detected when unambiguous. Ignored for ``.npz``, which already separates them.
    beats : path, optional
        Beat-time file, or an audio file of the metronome, overriding the file's own beats.
    bpm, first_beat : float, optional
        A metronome tempo (and first beat time, s) instead of a beat file.
    meter : int, optional
        Beats per bar; default: an ``.npz`` recording's own meter, else 4.
    unit : str, optional
        Override the file's length unit (``mm``, ``cm``, ``m``).
    beat_detector : callable(path, meter) -> array, optional
        Finds the clicks when ``beats`` is an audio file (:func:`ictus.music.metronome.beats_from_audio`).

    Returns
    -------
    Recording
        ``metadata`` says where the markers and beats came from.

    Raises
    ------
    FormatError
        Unreadable file (names the file and the line).
    ParameterError, DataError
        See :func:`recording_from_take`.

    Examples
    --------
    >>> from ictus.io.shared import shared_data_path
    >>> rec = read_recording(shared_data_path("mocap_qualisys_tsv", "Measurement1.tsv"),
    ...                      hand="New 0000", chest="New 0002,New 0003,New 0004", bpm=120)
    >>> rec.n_frames, rec.sample_rate, rec.n_bars
    (2000, 100.0, 9)
    """
    path = as_path(path, "recording")
    if meter is not None:  # before it is compared with the file's own meter
        meter = positive_int(meter, "meter")
    fmt = detect_format(path)
    if fmt == "npz":
        _, arrays = read_npz(path, "ictus.recording")
        try:
            recording = recording_from_arrays(arrays, path)
        except DataError as exc:
            raise DataError(f"{path}: {exc}") from None
        if meter is None:
            meter = recording.meter
        if beats is None and bpm is None and first_beat is None and meter == recording.meter:
            return recording
        if beats is None and bpm is None:
            if first_beat is not None:
                raise ParameterError(
                    "--first-beat needs --bpm (the recording's own beats are used otherwise)"
                )
            raise ParameterError(
                f"{path} is in {recording.meter}/4 but meter {meter} was asked; pass --meter {recording.meter}, "
                "or give new beats with --bpm or --beats"
            )
        from ictus.io.beats_source import resolve_beats

        found = resolve_beats(
            duration=float(recording.times[-1]),
            beats=beats,
            bpm=bpm,
            first_beat=first_beat,
            meter=meter,
            source=str(path),
            beat_detector=beat_detector,
        )
        return Recording(
            hand=recording.hand,
            chest=recording.chest,
            sample_rate=recording.sample_rate,
            beat_times=found.times,
            meter=meter,
            metadata={**recording.metadata, "beats": found.description},
        )
    if meter is None:
        meter = 4
    take = read_take(path, unit=unit, format=fmt)
    logger.info(
        "%s: %s take, %d markers, %d frames at %g Hz",
        path,
        fmt,
        take.n_markers,
        take.n_frames,
        take.sample_rate,
    )
    return recording_from_take(
        take, hand=hand, chest=chest, beats=beats, bpm=bpm, first_beat=first_beat, meter=meter,
        beat_detector=beat_detector,
    )  # fmt: skip
