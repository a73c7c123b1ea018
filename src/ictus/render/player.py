"""The web player: a self-contained folder (``index.html``, audio, one trajectory per model) that plays the
music and conducts it in any browser, from ``file://`` or ``ictus serve`` (paper Fig. 12; ``docs/player.md``).

The page reads each performance from a ``<script src="trajectory-<model>.js">`` (so it works without
``fetch()`` from ``file://``); the same document is written as plain ``trajectory-<model>.json`` for other tools.
"""

from __future__ import annotations

import html
import json
import logging
import math
import os
import re
import shutil
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ictus._validate import as_float_array, positive_float
from ictus.errors import DataError, FormatError, ParameterError
from ictus.io.atomic import atomic_open, atomic_path, refuse_overwrite_inputs
from ictus.io.jsonfile import json_default, read_json

logger = logging.getLogger(__name__)

SCHEMA = "ictus.performance"
SCHEMA_VERSION = 1
#: audio containers every current browser's ``<audio>`` element plays
AUDIO_SUFFIXES = (".wav", ".mp3", ".ogg", ".oga", ".opus", ".flac", ".m4a", ".webm")
#: static files copied from the package into every player folder
ASSETS = ("player.js", "player.css")
OUTLINE_SAMPLES = 240
LOUDNESS_RATE = 20.0  # Hz: the loudness curve is drawn, not tracked, so 20 points/s are plenty
_DECIMALS = 6  # metres → micrometres, seconds → microseconds
_REQUIRED = (
    "model",
    "rate",
    "t",
    "position",
    "velocity",
    "beats",
    "tempo",
    "loudness",
    "outline",
    "duration",
)


def performance_json(
    trajectory: Any,
    *,
    model: str,
    gesture: Any = None,
    outline: Any = None,
    goal_points: Any = None,
    loudness: tuple[Any, Any] | None = None,
    loudness_unit: str = "gain",
    duration: float | None = None,
    rate: float | None = 100.0,
    metadata: Mapping[str, Any] | None = None,
    patterns: list[Mapping[str, Any]] | None = None,
) -> dict[str, Any]:
    """Build the versioned performance document the page plays (schema ``ictus.performance`` v1).

    Parameters
    ----------
    trajectory : ictus.music.types.Trajectory
        Positions (n, n_spatial) in metres and velocities in m/s at ``trajectory.rate`` Hz, with its beats
        (times, beat-in-bar, tempo curve) and loudness gain. Only the first two spatial axes (x, y) are kept.
    model : str
        Name shown in the model switcher (unique within a player folder).
    gesture : GeneralisedGesture, optional
        Its one-bar position at unit gain is drawn as the pattern's outline, with the goal points.
    outline : array, shape (m, 2), optional
        An outline to draw instead of the gesture's (metres).
    goal_points : array, shape (meter, 2), optional
        Goal-point positions to mark on ``outline`` (metres); with ``gesture`` they default to its own.
    loudness : (times, values), each shape (k,), optional
        Loudness curve to show (s, ``loudness_unit``), thinned to about 20 points/s; by default the
        trajectory's gain.
    loudness_unit : str
        Unit label of ``loudness`` (``"gain"``, ``"dB"`` …).
    duration : float, optional
        Length of the piece in seconds (the audio's); default: the last trajectory time.
    rate : float or None
        Resample the trajectory to this rate (Hz) by linear interpolation to keep the file small
        (100 Hz is smooth at 60 frames/s); ``None`` keeps ``trajectory.rate``.
    metadata : mapping, optional
        Free JSON-serialisable information shown nowhere but kept in the file.
    patterns : list of mapping, optional
        The pattern of each meter section: ``start_s``, ``time_signature``, ``model`` and optionally its own
        ``outline`` (m, 2) and ``goal_points`` (meter, 2); the page shows the one in use and draws its outline.
        Default: ``trajectory.metadata["patterns"]`` (without drawings), else none.

    Returns
    -------
    dict
        JSON-ready document; see ``docs/player.md`` for every field.

    Raises
    ------
    ParameterError
        If ``trajectory`` is not a Trajectory, ``model`` is empty, ``rate`` or ``duration`` is not positive.
    DataError
        If the outline or loudness arrays have the wrong shape or non-finite values.

    Examples
    --------
    >>> doc = performance_json(trajectory, model="model 1", gesture=gesture)  # doctest: +SKIP
    >>> doc["schema"], doc["rate"]  # doctest: +SKIP
    ('ictus.performance', 100.0)
    """
    from ictus.learn.gesture import GeneralisedGesture
    from ictus.music.types import Trajectory

    if not isinstance(trajectory, Trajectory):
        raise ParameterError(
            f"trajectory must be an ictus.music.types.Trajectory, got {type(trajectory).__name__}"
        )
    model = _model_name(model)
    if trajectory.t.size < 2:
        raise DataError(f"trajectory of {model!r} has {trajectory.t.size} sample(s); need at least 2")
    t, pos, vel, gain = trajectory.t, trajectory.position[:, :2], trajectory.velocity[:, :2], trajectory.gain
    if pos.shape[1] < 2:
        raise DataError(f"trajectory of {model!r} has {pos.shape[1]} spatial axis; the player draws x and y")
    out_rate = trajectory.rate
    if rate is not None and not math.isclose(positive_float(rate, "rate"), trajectory.rate, rel_tol=1e-9):
        out_rate = float(rate)
        n = math.floor((t[-1] - t[0]) * out_rate + 1e-9) + 1
        t_new = t[0] + np.arange(max(n, 2)) / out_rate
        t_new = np.minimum(t_new, t[-1])
        pos = np.column_stack([np.interp(t_new, t, pos[:, k]) for k in range(2)])
        vel = np.column_stack([np.interp(t_new, t, vel[:, k]) for k in range(2)])
        t = t_new
    end = float(trajectory.t[-1]) if duration is None else positive_float(duration, "duration")

    beats = trajectory.beats
    if loudness is None:
        step = max(1, round(trajectory.rate / LOUDNESS_RATE))
        loud_t, loud_v = trajectory.t[::step], gain[::step]
    else:
        if not isinstance(loudness, tuple | list) or len(loudness) != 2:
            raise ParameterError("loudness must be a (times, values) pair of arrays")
        loud_t = as_float_array(loudness[0], "loudness times", ndim=1)
        loud_v = as_float_array(loudness[1], "loudness values", shape=(loud_t.size,))
        span = float(loud_t[-1] - loud_t[0])
        if span > 0 and loud_t.size > 1.5 * span * LOUDNESS_RATE:
            step = max(1, math.floor(loud_t.size / (span * LOUDNESS_RATE)))
            loud_t, loud_v = loud_t[::step], loud_v[::step]

    if outline is not None:
        ring = as_float_array(outline, "outline", ndim=2)
        if ring.shape[1] < 2 or ring.shape[0] < 2:
            raise DataError(f"outline must have shape (m >= 2, 2), got {ring.shape}")
        ring = ring[:, :2]
        goals = np.zeros((0, 2))
        if goal_points is not None:
            goals = as_float_array(goal_points, "goal_points", ndim=2)
            if goals.shape[1] < 2:
                raise DataError(f"goal_points must have shape (meter, 2), got {goals.shape}")
            goals = goals[:, :2]
    elif gesture is not None:
        if not isinstance(gesture, GeneralisedGesture):
            raise ParameterError(f"gesture must be a GeneralisedGesture, got {type(gesture).__name__}")
        phase = np.linspace(0.0, gesture.period, OUTLINE_SAMPLES + 1)
        ring = gesture.position(phase)[:, :2]
        goals = gesture.position(gesture.goal_times)[:, :2]
    else:
        ring, goals = np.zeros((0, 2)), np.zeros((0, 2))

    sections = []
    for k, sec in enumerate(patterns if patterns is not None else trajectory.metadata.get("patterns") or []):
        if not isinstance(sec, Mapping) or "start_s" not in sec or "time_signature" not in sec:
            raise ParameterError(
                f"pattern {k + 1} must be a mapping with start_s and time_signature, got {sec!r}"
            )
        entry: dict[str, Any] = {
            "start_s": _r(float(sec["start_s"])),
            "time_signature": str(sec["time_signature"]),
            "model": str(sec.get("model", "")),
        }
        for key, what in (("outline", "outline"), ("goal_points", "goal_points")):
            if sec.get(key) is not None:
                arr = as_float_array(sec[key], f"pattern {k + 1} {what}", ndim=2)
                if arr.shape[1] < 2:
                    raise DataError(f"pattern {k + 1} {what} must have shape (m, 2), got {arr.shape}")
                entry[key] = _r(arr[:, :2])
        sections.append(entry)

    meta = dict(trajectory.metadata)
    meta.update(metadata or {})
    if gesture is not None:
        meta.setdefault("method", gesture.method)
        # where the beats fall on the strokes: after the extremum (the paper, the default) or on it
        meta.setdefault("goal_points", gesture.metadata.get("goal_points", "beats"))
    doc = {
        "schema": SCHEMA,
        "version": SCHEMA_VERSION,
        "model": model,
        "rate": float(out_rate),
        "duration": _r(end),
        "units": {
            "t": "s",
            "position": "m",
            "velocity": "m/s",
            "tempo": "BPM",
            "loudness": str(loudness_unit),
        },
        "t": _r(t),
        "position": _r(pos),
        "velocity": _r(vel),
        "beats": {
            "t": _r(beats.times),
            "beat_in_bar": [int(b) for b in beats.beat_in_bar],
            "meter": int(beats.meter),
            "source": str(beats.source),
            "confidence": float(beats.confidence),
        },
        "tempo": {"t": _r(beats.tempo_times), "bpm": _r(beats.tempo_bpm)},
        "loudness": {"t": _r(loud_t), "value": _r(loud_v), "unit": str(loudness_unit)},
        "outline": _r(ring),
        "goal_points": _r(goals),
        "patterns": sections,
        "metadata": _jsonable(meta, "metadata"),
    }
    return doc


def validate_performance(doc: Any, *, source: str = "performance") -> dict[str, Any]:
    """Check a performance document (from :func:`performance_json` or a ``.json`` file) and return it.

    Raises
    ------
    FormatError
        If it is not schema ``ictus.performance``, is from a newer version, lacks a field, or its arrays have
        inconsistent lengths, non-finite values or decreasing times.
    """
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA:
        got = doc.get("schema") if isinstance(doc, dict) else type(doc).__name__
        raise FormatError(
            f"{source}: not an ictus performance (schema {got!r}); build it with performance_json()"
        )
    version = doc.get("version")
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise FormatError(f"{source}: invalid schema version {version!r}")
    if version > SCHEMA_VERSION:
        raise FormatError(
            f"{source}: schema version {version} is newer than this ictus ({SCHEMA_VERSION}); upgrade"
        )
    missing = [key for key in _REQUIRED if key not in doc]
    if missing:
        raise FormatError(f"{source}: missing field(s) {', '.join(missing)}")
    if not isinstance(doc["model"], str) or not doc["model"].strip():
        raise FormatError(f"{source}: model must be a non-empty string, got {doc['model']!r}")
    try:
        t = _field(doc["t"], f"{source}: t", ndim=1)
        _increasing(t, f"{source}: t")
        n = t.size
        if n < 2:
            raise FormatError(f"{source}: t has {n} sample(s); need at least 2")
        _field(doc["position"], f"{source}: position", shape=(n, 2))
        _field(doc["velocity"], f"{source}: velocity", shape=(n, 2))
        rate = float(doc["rate"])
        duration = float(doc["duration"])
        if not (math.isfinite(rate) and rate > 0 and math.isfinite(duration) and duration > 0):
            raise FormatError(f"{source}: rate and duration must be positive, got {rate!r}, {duration!r}")
        beats = doc["beats"]
        bt = _field(beats["t"], f"{source}: beats.t", ndim=1, allow_empty=True)
        _increasing(bt, f"{source}: beats.t")
        bib = beats["beat_in_bar"]
        if len(bib) != bt.size or not all(
            isinstance(b, int) and not isinstance(b, bool) and b >= 1 for b in bib
        ):
            raise FormatError(f"{source}: beats.beat_in_bar must be {bt.size} integers >= 1")
        tt = _field(doc["tempo"]["t"], f"{source}: tempo.t", ndim=1, allow_empty=True)
        _field(doc["tempo"]["bpm"], f"{source}: tempo.bpm", shape=(tt.size,), allow_empty=True)
        lt = _field(doc["loudness"]["t"], f"{source}: loudness.t", ndim=1, allow_empty=True)
        _field(doc["loudness"]["value"], f"{source}: loudness.value", shape=(lt.size,), allow_empty=True)
        outline = np.asarray(doc["outline"], dtype=float)
        if outline.size and (outline.ndim != 2 or outline.shape[1] != 2 or not np.isfinite(outline).all()):
            raise FormatError(f"{source}: outline must be finite [[x, y], ...], got shape {outline.shape}")
        patterns = doc.get("patterns", [])  # optional (older documents have none)
        if not isinstance(patterns, list):
            raise FormatError(f"{source}: patterns must be a list, got {type(patterns).__name__}")
        for k, sec in enumerate(patterns):
            if not isinstance(sec, dict) or not isinstance(sec.get("time_signature"), str):
                raise FormatError(f"{source}: patterns[{k}] needs a time_signature string")
            if not math.isfinite(float(sec["start_s"])):
                raise FormatError(f"{source}: patterns[{k}].start_s must be a finite time")
            for key in ("outline", "goal_points"):
                arr = np.asarray(sec.get(key, []), dtype=float)
                if arr.size and (arr.ndim != 2 or arr.shape[1] != 2 or not np.isfinite(arr).all()):
                    raise FormatError(f"{source}: patterns[{k}].{key} must be finite [[x, y], ...]")
    except (TypeError, KeyError, ValueError) as exc:
        if isinstance(exc, FormatError):
            raise
        raise FormatError(f"{source}: malformed field ({type(exc).__name__}: {exc})") from None
    return doc


def read_performance(path: str | os.PathLike) -> dict[str, Any]:
    """Read and validate a ``trajectory-<model>.json`` written by :func:`write_player`."""
    doc = read_json(path)
    return validate_performance(doc, source=str(path))


def write_player(
    out_dir: str | os.PathLike,
    performances: Any,
    *,
    audio_path: str | os.PathLike,
    title: str = "ictus — beating time to music",
) -> Path:
    """Write the self-contained web player folder and return the path of its ``index.html``.

    Parameters
    ----------
    out_dir : path
        Folder to write into (created if needed). It receives ``index.html``, ``player.js``, ``player.css``,
        ``audio<ext>`` (a copy of ``audio_path``) and, per model, ``trajectory-<slug>.json`` and ``.js``.
    performances : dict, Trajectory, result object, or a sequence of them
        Documents from :func:`performance_json`; Trajectories (converted with default settings and named
        ``model 1``, ``model 2`` … in order); or objects with a ``trajectory`` attribute and optionally
        ``gesture``, ``model``, ``loudness`` ``(t, values)`` and ``duration`` (what ``ictus.conduct.conduct``
        returns). Several performances give the page a model switcher; all play the same audio.
    audio_path : path
        The music (WAV, MP3, OGG, FLAC, M4A, Opus, WebM).
    title : str
        Page title.

    Returns
    -------
    Path
        ``out_dir / "index.html"``.

    Raises
    ------
    ParameterError
        No performance, duplicate model names, an audio format browsers cannot play, or an output that
        would overwrite the audio input.
    DataError
        If ``audio_path`` does not exist.
    FormatError
        If a performance document is invalid.

    Notes
    -----
    Everything is validated before the first byte is written, and every file is written atomically
    (temporary file + rename), so a failure leaves no partial file.

    Examples
    --------
    >>> write_player("out/song", [performance_json(traj, model="model 1", gesture=g)],
    ...              audio_path="song.wav")  # doctest: +SKIP
    PosixPath('out/song/index.html')
    """
    from ictus.music.types import Trajectory

    out = Path(out_dir)
    audio = Path(audio_path)
    if not audio.is_file():
        raise DataError(f"audio file {audio} does not exist; give the music the trajectory was made for")
    suffix = audio.suffix.lower()
    if suffix not in AUDIO_SUFFIXES:
        raise ParameterError(
            f"audio {audio.name}: browsers cannot play {suffix or 'files without a suffix'}; "
            f"use one of {', '.join(AUDIO_SUFFIXES)}"
        )
    if isinstance(performances, dict | Trajectory) or hasattr(performances, "trajectory"):
        performances = [performances]
    if not isinstance(performances, Sequence) or isinstance(performances, str) or not performances:
        raise ParameterError("performances must be a non-empty list of performance_json() documents")
    docs = [
        validate_performance(_as_document(item, i), source=f"performance {i + 1}")
        for i, item in enumerate(performances)
    ]
    names = [doc["model"] for doc in docs]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise ParameterError(f"model names must be unique in one player, got duplicates {dup}")
    slugs = _slugs(names)
    audio_name = "audio" + suffix
    outputs = ["index.html", *ASSETS]
    for slug in slugs:
        outputs += [f"trajectory-{slug}.json", f"trajectory-{slug}.js"]
    audio_target = out / audio_name
    same_audio = audio_target.exists() and audio_target.samefile(audio)
    for name in outputs:
        refuse_overwrite_inputs(out / name, [audio])
    if out.exists() and not out.is_dir():
        raise ParameterError(f"output {out} exists and is not a folder; choose another --out")

    page = _index_html(
        title=title, audio_name=audio_name, data_files=[f"trajectory-{s}.js" for s in slugs],
        note=goal_point_note([doc.get("metadata", {}).get("goal_points", "beats") for doc in docs]),
    )  # fmt: skip
    out.mkdir(parents=True, exist_ok=True)
    web = resources.files("ictus.render") / "web"
    for name in ASSETS:
        with atomic_open(out / name, "w") as fh:
            fh.write(web.joinpath(name).read_text(encoding="utf-8"))
    for slug, doc in zip(slugs, docs, strict=True):
        text = json.dumps(doc, separators=(",", ":"), allow_nan=False)
        with atomic_open(out / f"trajectory-{slug}.json", "w") as fh:
            fh.write(text + "\n")
        with atomic_open(out / f"trajectory-{slug}.js", "w") as fh:
            fh.write("(window.ICTUS_DATA = window.ICTUS_DATA || []).push(" + _script_safe(text) + ");\n")
    if not same_audio:
        with atomic_path(audio_target) as tmp:
            shutil.copyfile(audio, tmp)
    with atomic_open(out / "index.html", "w") as fh:  # last: the folder is complete once the page exists
        fh.write(page)
    for name in outputs if same_audio else [*outputs, audio_name]:
        (out / name).chmod(0o644)  # temporary files are created 0600; a web folder is meant to be read
    logger.debug("wrote player for %s to %s", names, out)
    return out / "index.html"


# -- helpers --------------------------------------------------------------------------------------------------
def _as_document(item: Any, i: int) -> Any:
    """A performance document from a dict, a Trajectory, or a result object with a ``trajectory`` attribute."""
    from ictus.music.types import Trajectory

    if isinstance(item, dict):
        return item
    if isinstance(item, Trajectory):
        return performance_json(item, model=f"model {i + 1}")
    trajectory = getattr(item, "trajectory", None)
    if isinstance(trajectory, Trajectory):  # e.g. the result of ictus.conduct.conduct()
        gesture = getattr(item, "gesture", None)
        gesture = gesture if _is_gesture(gesture) else None
        name = getattr(item, "model", None) or getattr(item, "name", None)
        if not isinstance(name, str) or not name.strip():
            meta = getattr(gesture, "metadata", None) or {}
            name = f"model {meta['model']}" if "model" in meta else f"model {i + 1}"
        loud, unit = getattr(item, "loudness", None), "gain"
        if hasattr(loud, "t") and hasattr(loud, "db"):  # ictus.music.loudness.Loudness
            loud, unit = (loud.t, loud.db), "dB"
        elif not (isinstance(loud, tuple | list) and len(loud) == 2):
            loud = None
        outline = goals = patterns = None
        if callable(getattr(item, "outline", None)):  # drawn at the performance's own scale and centre
            outline = np.asarray(item.outline(), dtype=np.float64)
            if gesture is not None and gesture.periodic and outline.ndim == 2 and outline.shape[0]:
                outline = np.vstack([outline, outline[:1]])  # close the loop
            if callable(getattr(item, "goal_points", None)):
                goals = item.goal_points()
        if callable(getattr(item, "pattern_outlines", None)):  # one pattern per meter section
            patterns = [
                {**p, "outline": np.vstack([p["outline"], p["outline"][:1]])} for p in item.pattern_outlines()
            ]
        return performance_json(
            trajectory,
            model=name,
            gesture=gesture,
            outline=outline,
            goal_points=goals,
            loudness=loud,
            loudness_unit=unit,
            duration=getattr(item, "duration", None),
            patterns=patterns,
        )
    raise ParameterError(
        f"performance {i + 1} is a {type(item).__name__}; give performance_json() documents or Trajectories"
    )


def _is_gesture(obj: Any) -> bool:
    from ictus.learn.gesture import GeneralisedGesture

    return isinstance(obj, GeneralisedGesture)


#: The page's note on where the beat falls, for goal points at the beats (the paper) and at the extrema.
LEAD_NOTE_HTML = (
    "The beat falls about 0.25 s after each stroke's lowest point, as people conduct (paper §4) — not a delay of "
    "the player. <code>ictus conduct --goal-points extrema</code> puts the beat at the lowest point instead."
)
EXTREMA_NOTE_HTML = (
    "The beat falls on each stroke's lowest point (<code>--goal-points extrema</code>, a departure from the "
    "paper, where people beat about 0.25 s after it)."
)


def goal_point_note(modes: list[str]) -> str:
    """The page's note for performances whose goal points are at the ``"beats"`` (paper) or the ``"extrema"``.

    Examples
    --------
    >>> goal_point_note(["extrema"]) == EXTREMA_NOTE_HTML, goal_point_note(["beats"]) == LEAD_NOTE_HTML
    (True, True)
    """
    kinds = {"extrema" if m == "extrema" else "beats" for m in modes}
    if kinds == {"extrema"}:
        return EXTREMA_NOTE_HTML
    if kinds == {"beats"}:
        return LEAD_NOTE_HTML
    extrema = ", ".join(html.escape(str(i + 1)) for i, m in enumerate(modes) if m == "extrema")
    return f"{LEAD_NOTE_HTML} Model(s) {extrema} of this page were conducted that way."


def _index_html(*, title: str, audio_name: str, data_files: list[str], note: str = LEAD_NOTE_HTML) -> str:
    template = (resources.files("ictus.render") / "web" / "index.html").read_text(encoding="utf-8")
    scripts = "\n".join(f'  <script src="{html.escape(name)}"></script>' for name in data_files)
    return (
        template.replace("{{TITLE}}", html.escape(str(title)))
        .replace("{{AUDIO}}", html.escape(audio_name))
        .replace("{{GOAL_POINT_NOTE}}", note)
        .replace("  <!-- {{DATA_SCRIPTS}} -->", scripts)
    )


def _model_name(model: Any) -> str:
    if not isinstance(model, str) or not model.strip():
        raise ParameterError(f"model must be a non-empty name, got {model!r}")
    return model.strip()


def _slugs(names: list[str]) -> list[str]:
    slugs: list[str] = []
    for name in names:
        base = re.sub(r"[^a-z0-9]+", "-", name.lower()).strip("-") or "model"
        slug, k = base, 2
        while slug in slugs:
            slug, k = f"{base}-{k}", k + 1
        slugs.append(slug)
    return slugs


def _script_safe(text: str) -> str:
    # JSON is valid JavaScript; escape "</" and the two line separators older engines reject
    return text.replace("</", "<\\/").replace("\u2028", "\\u2028").replace("\u2029", "\\u2029")


def _r(value: Any) -> Any:
    arr = np.round(np.asarray(value, dtype=np.float64), _DECIMALS)
    arr = arr + 0.0  # turn -0.0 into 0.0
    return arr.tolist()


def _field(value: Any, name: str, **kwargs: Any) -> np.ndarray:
    try:
        return as_float_array(value, name, **kwargs)
    except DataError as exc:
        raise FormatError(str(exc)) from None


def _increasing(arr: np.ndarray, name: str) -> None:
    if arr.size > 1 and (np.diff(arr) <= 0).any():
        raise FormatError(f"{name} must be strictly increasing")


def _jsonable(meta: dict[str, Any], name: str) -> dict[str, Any]:
    try:
        return json.loads(json.dumps(meta, allow_nan=False, default=json_default))
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{name} must be JSON-serialisable: {exc}") from None
