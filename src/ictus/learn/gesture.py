"""The product of learning: a smooth (periodic) trajectory of target position and velocity over one bar.

A :class:`GeneralisedGesture` is a cubic B-spline per channel, evaluated at any time (periodic beyond one bar)
and saved as versioned, checksummed JSON (``docs/formats.md``); it never needs pickle.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from scipy.interpolate import BSpline

from ictus._validate import MAX_METER, as_float_array, positive_float, positive_int, strictly_increasing
from ictus.data import CHANNELS_2D, CHANNELS_3D
from ictus.errors import DataError, FormatError, ParameterError
from ictus.io.atomic import atomic_open
from ictus.io.jsonfile import read_json
from ictus.io.kinds import sniff, wrong_kind

SCHEMA = "ictus.gesture"
#: version 2 adds the optional ``spread`` (variance along the gesture); a gesture without it is written as
#: version 1, so older readers still read it; version-1 files read as ``spread=None``
SCHEMA_VERSION = 2
VELOCITY_SOURCES = ("fitted", "derivative")
#: The one default everywhere (gesture, spline wrapper, generaliser, CLI): the fitted velocity channels (paper).
DEFAULT_VELOCITY_SOURCE = "fitted"


@dataclass(frozen=True, eq=False)
class GeneralisedGesture:
    """One bar of target position and velocity, as cubic B-splines (paper §3.5).

    Parameters
    ----------
    knots : array, shape (n_knots,)
        Full B-spline knot vector in seconds (as returned by ``scipy.interpolate.splrep``).
    coefs : array, shape (n_knots - degree - 1, n_dims)
        B-spline coefficients of every channel.
    period : float
        Bar duration in seconds; the trajectory is defined on ``[0, period)`` and repeats if ``periodic``.
    channels : tuple of str
        ``pos_x, pos_y, vel_x, vel_y`` or the 3-D names.
    meter : int
        Beats per bar; the goal points are at ``k * period / meter``.
    keypoint_times : array, shape (n_keypoints,)
        The time vector (state transitions) in seconds within the bar.
    degree : int
        Spline degree (3).
    periodic : bool
        Whether the trajectory joins itself at the bar line (value, slope and curvature).
    velocity_source : {"fitted", "derivative"}
        Which velocity :meth:`velocity` returns (default fitted, everywhere): the separately fitted velocity channels (paper) or the
        time derivative of the position spline (consistent with the position by construction).
    method : str
        Name of the generaliser that produced it (``keypoint``, ``uniform_spline`` …).
    metadata : dict
        Free JSON-serialisable information (training set, hyper-parameters, scores).
    spread : array, shape (n_spread, n_dims), optional
        Standard deviation of the aligned demonstrations around the trajectory, per channel, at
        ``k * period / n_spread`` (periodic) or ``linspace(0, period, n_spread)`` (open); read it with
        :meth:`std`. A robot can use it as a stiffness schedule (``ictus.robot.stiffness``).
    """

    knots: np.ndarray
    coefs: np.ndarray
    period: float
    channels: tuple[str, ...] = CHANNELS_2D
    meter: int = 4
    keypoint_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    degree: int = 3
    periodic: bool = True
    velocity_source: str = DEFAULT_VELOCITY_SOURCE
    method: str = "keypoint"
    metadata: dict[str, Any] = field(default_factory=dict)
    spread: np.ndarray | None = None

    def __post_init__(self) -> None:
        degree = positive_int(self.degree, "degree", maximum=5)
        knots = as_float_array(self.knots, "knots", ndim=1)
        strictly = np.diff(knots)
        if (strictly < 0).any():
            raise DataError("knots must be non-decreasing")
        if knots.size < 2 * degree + 2 or not knots[degree] < knots[-degree - 1]:
            raise DataError(
                f"knots must span a non-empty interval between knots[{degree}] and knots[{-degree - 1}] "
                f"(degree {degree}), got {knots.size} knots from {knots.min():g} to {knots.max():g}"
            )
        coefs = as_float_array(self.coefs, "coefs", ndim=2)
        n_coef = knots.size - degree - 1
        if n_coef < degree + 1 or coefs.shape[0] != n_coef:
            raise DataError(
                f"coefs must have {n_coef} rows for {knots.size} knots of degree {degree}, got {coefs.shape[0]}"
            )
        channels = tuple(str(c) for c in self.channels)
        if channels not in (CHANNELS_2D, CHANNELS_3D) or len(channels) != coefs.shape[1]:
            raise DataError(f"channels {channels} do not match coefs with {coefs.shape[1]} columns")
        period = positive_float(self.period, "period")
        if not isinstance(self.periodic, bool | np.bool_):
            raise ParameterError(f"periodic must be true or false, got {self.periodic!r}")
        if self.periodic:
            start, end = knots[degree], knots[-degree - 1]
            if abs(start) > 1e-6 * period or abs(end - period) > 1e-6 * period:
                raise DataError(
                    f"a periodic gesture's spline must cover one bar, 0 to period = {period:g} s; "
                    f"its knots cover {start:g} to {end:g} s"
                )
        kp = as_float_array(self.keypoint_times, "keypoint_times", ndim=1, allow_empty=True)
        strictly_increasing(kp, "keypoint_times")
        if kp.size and (kp[0] < -1e-9 * period or kp[-1] > period * (1 + 1e-9)):
            raise DataError(
                f"keypoint_times must lie within the bar, 0 to {period:g} s; got {kp[0]:g} to {kp[-1]:g} s"
            )
        if not isinstance(self.velocity_source, str) or self.velocity_source not in VELOCITY_SOURCES:
            raise ParameterError(
                f"velocity_source must be one of {VELOCITY_SOURCES}, got {self.velocity_source!r}"
            )
        if not isinstance(self.metadata, dict):
            raise ParameterError("metadata must be a dict")
        if self.spread is not None:
            spread = as_float_array(self.spread, "spread", ndim=2)
            if spread.shape[1] != coefs.shape[1] or spread.shape[0] < 2 or (spread < 0).any():
                raise DataError(
                    f"spread must be (n >= 2, {coefs.shape[1]}) non-negative standard deviations, got {spread.shape}"
                )
            spread = spread.copy()
            spread.flags.writeable = False
            object.__setattr__(self, "spread", spread)
        for name, arr in (("knots", knots), ("coefs", coefs), ("keypoint_times", kp)):
            arr = arr.copy()
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "degree", degree)
        object.__setattr__(self, "channels", channels)
        object.__setattr__(self, "period", period)
        object.__setattr__(self, "meter", positive_int(self.meter, "meter", maximum=MAX_METER))
        _check_meter({"meter": self.meter, "period": period, "metadata": self.metadata}, "the gesture")
        object.__setattr__(self, "periodic", bool(self.periodic))
        object.__setattr__(self, "metadata", dict(self.metadata))

    # -- evaluation ---------------------------------------------------------------------------------------
    @cached_property
    def _spline(self) -> BSpline:
        return BSpline(
            self.knots, self.coefs, self.degree, extrapolate="periodic" if self.periodic else False
        )

    def __repr__(self) -> str:
        return (
            f"GeneralisedGesture({self.method}, period {self.period:.3f} s in {self.meter}, {self.n_dims} channels, "
            f"{self.coefs.shape[0]} spline coefficients, {self.keypoint_times.size} key points, "
            f"{'periodic' if self.periodic else 'open'}, velocity {self.velocity_source})"
        )

    @property
    def n_dims(self) -> int:
        return len(self.channels)

    @property
    def n_spatial(self) -> int:
        return self.n_dims // 2

    @property
    def goal_times(self) -> np.ndarray:
        """Beat instants in the bar, seconds, shape (meter,) (paper §4 goal points)."""
        return np.arange(self.meter) * self.period / self.meter

    def _times(self, t: Any) -> np.ndarray:
        t = as_float_array(t, "t", allow_empty=True)
        if self.periodic:
            # BSpline's periodic extrapolation wraps on [knots[k], knots[-k-1]], which splrep sets to the data range
            return t
        return np.clip(t, self.knots[self.degree], self.knots[-self.degree - 1])

    def evaluate(self, t: Any, *, nu: int = 0) -> np.ndarray:
        """All channels (or their ``nu``-th time derivative) at times ``t`` (s), shape ``t.shape + (n_dims,)``."""
        return self._spline(self._times(t), nu=nu)

    def position(self, t: Any) -> np.ndarray:
        """Target position (metres, normalised) at times ``t``, shape ``t.shape + (n_spatial,)``."""
        return self.evaluate(t)[..., : self.n_spatial]

    def fitted_velocity(self, t: Any) -> np.ndarray:
        """The velocity channels as fitted (m/s), shape ``t.shape + (n_spatial,)``."""
        return self.evaluate(t)[..., self.n_spatial :]

    def derivative_velocity(self, t: Any) -> np.ndarray:
        """Time derivative of the position spline (m/s), shape ``t.shape + (n_spatial,)``."""
        return self.evaluate(t, nu=1)[..., : self.n_spatial]

    def velocity(self, t: Any) -> np.ndarray:
        """Target velocity for a robot (m/s): fitted or derivative, as ``velocity_source`` says."""
        if self.velocity_source == "fitted":
            return self.fitted_velocity(t)
        return self.derivative_velocity(t)

    def sample(
        self, n_samples: int | None = None, *, rate: float | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Sample one bar: ``(t, values)`` with ``values`` of shape (n, n_dims) (position, then velocity).

        Give either ``n_samples`` or ``rate`` (Hz); the velocity columns follow ``velocity_source``.
        """
        if (n_samples is None) == (rate is None):
            raise ParameterError("give exactly one of n_samples or rate")
        if rate is not None:
            n_samples = round(self.period * positive_float(rate, "rate"))
        n = positive_int(n_samples, "n_samples", minimum=2)
        t = np.arange(n) * self.period / n
        return t, np.concatenate([self.position(t), self.velocity(t)], axis=-1)

    def keypoints(self) -> np.ndarray:
        """Values of every channel at the key-point times, shape (n_keypoints, n_dims)."""
        return self.evaluate(self.keypoint_times)

    def std(self, t: Any) -> np.ndarray:
        """Spread of the demonstrations at times ``t`` (s), shape ``t.shape + (n_dims,)`` (linear interpolation).

        Raises
        ------
        DataError
            The gesture has no spread (written before format version 2, or by a method that has none).
        """
        if self.spread is None:
            raise DataError(
                f"this {self.method} gesture carries no spread; learn it again with ictus >= issue 14"
            )
        tt = np.asarray(t, dtype=np.float64)
        n = self.spread.shape[0]
        if self.periodic:
            grid = np.arange(n + 1) * self.period / n
            values = np.vstack([self.spread, self.spread[:1]])
            tt = np.mod(tt, self.period)
        else:
            grid = np.linspace(0.0, self.period, n)
            values = self.spread
        out = np.stack([np.interp(tt.reshape(-1), grid, values[:, d]) for d in range(self.n_dims)], axis=-1)
        return out.reshape(*tt.shape, self.n_dims)

    # -- persistence --------------------------------------------------------------------------------------
    def _fields(self) -> dict[str, Any]:
        return {
            "knots": self.knots,
            "coefs": self.coefs,
            "period": self.period,
            "channels": self.channels,
            "meter": self.meter,
            "keypoint_times": self.keypoint_times,
            "degree": self.degree,
            "periodic": self.periodic,
            "velocity_source": self.velocity_source,
            "method": self.method,
            "metadata": self.metadata,
            "spread": self.spread,
        }

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict with schema, version and a SHA-256 checksum of the payload."""
        payload = {
            key: (
                value.tolist()
                if isinstance(value, np.ndarray)
                else list(value)
                if isinstance(value, tuple)
                else value
            )
            for key, value in self._fields().items()
            if not (key == "spread" and value is None)
        }
        return {
            "schema": SCHEMA,
            "version": SCHEMA_VERSION if self.spread is not None else 1,
            "checksum": _checksum(payload),
            "gesture": payload,
        }

    @classmethod
    def from_dict(cls, doc: Any, *, source: str = "gesture") -> GeneralisedGesture:
        """Rebuild from :meth:`to_dict` output, refusing other schemas, newer versions and bad checksums."""
        if not isinstance(doc, dict) or doc.get("schema") != SCHEMA:
            raise FormatError(
                f"{source}: not an ictus gesture (schema {doc.get('schema') if isinstance(doc, dict) else None!r})"
            )
        version = doc.get("version")
        if not isinstance(version, int) or version < 1:
            raise FormatError(f"{source}: invalid schema version {version!r}")
        if version > SCHEMA_VERSION:
            raise FormatError(
                f"{source}: schema version {version} is newer than this ictus ({SCHEMA_VERSION}); upgrade ictus"
            )
        payload = doc.get("gesture")
        if not isinstance(payload, dict):
            raise FormatError(f"{source}: missing 'gesture' object")
        if doc.get("checksum") != _checksum(payload):
            raise FormatError(f"{source}: checksum mismatch; the file was modified or corrupted")
        _check_payload(payload, source)
        _check_meter(payload, source)
        try:
            payload = dict(payload)
            payload["channels"] = tuple(payload["channels"])
            return cls(**payload)
        except (TypeError, KeyError) as exc:
            raise FormatError(f"{source}: malformed gesture fields ({exc})") from None
        except (DataError, ParameterError) as exc:
            raise FormatError(f"{source}: invalid gesture ({exc})") from None

    def save(self, path: str | os.PathLike) -> Path:
        """Write the gesture as JSON to ``path``, atomically."""
        with atomic_open(path, "w") as fh:
            json.dump(self.to_dict(), fh, indent=1)
            fh.write("\n")
        return Path(path)

    @classmethod
    def load(cls, path: str | os.PathLike) -> GeneralisedGesture:
        """Read a gesture JSON written by :meth:`save`."""
        try:
            doc = read_json(path)
            return cls.from_dict(doc, source=str(path))
        except FormatError as exc:
            hint = "" if sniff(path) in (None, "json") else wrong_kind(path, "gesture")
            if not hint:
                raise
            raise FormatError(
                f"{path}: not a learned gesture{hint}; make one with `ictus learn` (its --out gesture.json)"
            ) from exc


#: JSON type of every field of a gesture document (a number is an int or a float, never a bool).
_FIELDS = {
    "knots": "numbers",
    "coefs": "rows",
    "period": "number",
    "channels": "strings",
    "meter": "int",
    "keypoint_times": "numbers",
    "degree": "int",
    "periodic": "bool",
    "velocity_source": "string",
    "method": "string",
    "metadata": "object",
    "spread": "optional_rows",
}


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _check_payload(payload: dict[str, Any], source: str) -> None:
    """Refuse a gesture document whose fields have the wrong JSON types, before anything is built from it."""
    unknown = sorted(set(payload) - set(_FIELDS))
    if unknown:
        raise FormatError(f"{source}: unknown gesture field(s) {', '.join(map(repr, unknown))}")
    checks = {
        "numbers": lambda v: isinstance(v, list) and all(_is_number(x) for x in v),
        "rows": lambda v: (
            isinstance(v, list) and all(isinstance(r, list) and all(_is_number(x) for x in r) for r in v)
        ),
        "number": _is_number,
        "strings": lambda v: isinstance(v, list) and all(isinstance(x, str) for x in v),
        "int": lambda v: isinstance(v, int) and not isinstance(v, bool),
        "bool": lambda v: isinstance(v, bool),
        "string": lambda v: isinstance(v, str),
        "object": lambda v: isinstance(v, dict),
        "optional_rows": lambda v: (
            v is None
            or (isinstance(v, list) and all(isinstance(r, list) and all(_is_number(x) for x in r) for r in v))
        ),
    }
    for key, kind in _FIELDS.items():
        if key in payload and not checks[kind](payload[key]):
            want = {"rows": "a list of rows of numbers", "numbers": "a list of numbers", "strings": "a list of names",
                    "int": "an integer", "bool": "true or false", "number": "a number", "string": "text",
                    "object": "an object", "optional_rows": "null or a list of rows of numbers"}[kind]  # fmt: skip
            raise FormatError(f"{source}: gesture field {key!r} must be {want}, got {payload[key]!r:.60}")
    for key in ("knots", "coefs", "period"):
        if key not in payload:
            raise FormatError(f"{source}: gesture field {key!r} is missing")


def _check_meter(payload: dict[str, Any], source: str) -> None:
    """Refuse a gesture whose meter (or key points) disagree with what the rest of its file says.

    The goal points are not stored: they are the meter's beat instants ``k * period / meter``. So a file whose
    meter was edited (a 4/4 gesture, its 10 key points and its strokes, relabelled meter 3) would put its goal
    points off its strokes without a word. What the file itself records about its beats must agree: the
    ``time_signature`` in its metadata (built-in gestures), the simulator model it was learned from
    (``simulator_model``, or ``model`` with that model's ``model_name``), and the goal-point mode of an
    ``extrema`` gesture (its ``extremum_lead_s`` shorter than a beat). Likewise the key points of a gesture
    learned by the key-point method (``n_states`` in its metadata) are 1 to ``n_states - 1`` state transitions,
    never none.
    """
    from ictus.meter import parse_meter
    from ictus.simulate.models import ALL_MODELS, get_model

    meter, meta = payload.get("meter", 4), payload.get("metadata") or {}
    claims = []
    if "time_signature" in meta:
        label = meta["time_signature"]
        try:
            claims.append((parse_meter(label).beats, f"its time signature {label}"))
        except ParameterError:
            raise DataError(
                f"{source}: metadata time_signature {label!r:.30} is not a time signature"
            ) from None
    for key in ("simulator_model", "model"):
        number = meta.get(key)
        if isinstance(number, int) and not isinstance(number, bool) and number in ALL_MODELS:
            model = get_model(number)
            if key == "simulator_model" or meta.get("model_name") == model.name:
                claims.append(
                    (model.meter, f"simulator model {number} ({model.key}), which it was learned from")
                )
    for beats, what in claims:
        if beats != meter:
            raise DataError(
                f"{source}: meter {meter!r:.30} disagrees with {what}: {beats} beats per bar, so its goal points would "
                "miss the strokes; the file was edited, learn the gesture again"
            )
    # a key-point gesture's key points are its HMM's state transitions: at least one, at most n_states - 1
    n_states, kp = meta.get("n_states"), payload.get("keypoint_times")
    method = payload.get("method", "keypoint")
    if (
        isinstance(method, str) and method.startswith("keypoint") and isinstance(n_states, int)
        and not isinstance(n_states, bool) and n_states >= 2 and kp is not None
        and not 1 <= len(kp) <= n_states - 1
    ):  # fmt: skip
        raise DataError(
            f"{source}: {len(kp)} key points, but the gesture was learned with {n_states} HMM states, whose "
            f"transitions are 1 to {n_states - 1} key points; the file was edited, learn the gesture again"
        )
    goal = meta.get("goal_points")
    if goal is not None and goal not in ("beats", "extrema"):
        raise DataError(f"{source}: metadata goal_points must be 'beats' or 'extrema', got {goal!r:.30}")
    if goal == "extrema":
        lead, period = meta.get("extremum_lead_s"), payload.get("period")
        beat = period / meter if _is_number(period) and isinstance(meter, int) and meter > 0 else None
        if not _is_number(lead) or lead < 0 or (beat is not None and lead >= beat):
            raise DataError(
                f"{source}: an extrema gesture's extremum_lead_s must be a time from 0 to one beat "
                f"({beat if beat is not None else '?'} s), got {lead!r:.30}"
            )


def _checksum(payload: dict[str, Any]) -> str:
    canonical = json.dumps(payload, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(canonical.encode("utf-8")).hexdigest()
