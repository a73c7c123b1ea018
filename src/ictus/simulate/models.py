"""The conducting models: smooth periodic curves in the coronal plane through one beat point per beat.

Five 4/4 patterns (:data:`MODELS`, numbers 1–5, keys ``"4/4-1"`` … ``"4/4-5"``), a 3/4 pattern (number 6,
``"3/4-1"``), a 2/4 pattern (number 7, ``"2/4-1"``) and a 6/8 pattern beaten in two (number 8, ``"6/8-1"``);
:data:`ALL_MODELS` holds them all.
A model maps the *template phase* ``phi`` (one bar = 1) to a hand position relative to the pattern centre,
in metres; its beat points (the pattern's extremities) sit at ``phi = k / meter``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.interpolate import CubicHermiteSpline, CubicSpline

from ictus.errors import ParameterError

# Axis whose derivative is zero at a beat point (the coordinate that is extreme there).
_AXIS = {"x": 0, "y": 1, "-": None}


_N_FFT = 512  # samples of the knot curve used to compute its Fourier series
_N_HARMONICS = 24  # harmonics kept (the taper makes the rest negligible)


@dataclass(frozen=True)
class ConductingModel:
    """A conducting pattern (one bar of ``meter`` beats) as a smooth periodic curve.

    The knots are joined by a periodic cubic Hermite spline (zero slope of the extreme coordinate at the
    beat points, slopes scaled by ``bounce`` there); the result is then low-passed by a Gaussian taper
    ``exp(-(h / smoothness)² / 2)`` on its Fourier harmonics ``h``, so the curve is band-limited
    (infinitely smooth, about 3 Hz at 120 BPM for ``smoothness = 6``) like a human movement, and the
    paper's 0.1 s derivative filter reproduces its velocity to within 3 %.

    Parameters
    ----------
    number : int
        Model number (1–5 for 4/4, 6 for 3/4, 7 for 2/4).
    name : str
        Short name.
    description : str
        One line saying how the hand moves.
    knots : tuple of (phase, x, y)
        Knots over one bar: phase in [0, 1), x lateral (subject's right +) and y vertical (up +), metres.
        The beat points are the knots at phases ``k / meter`` (0, 0.25, 0.5, 0.75 in 4/4).
    beat_axes : str
        ``meter`` letters (``x``, ``y`` or ``-``), one per beat: the coordinate that is extreme at that beat
        (its derivative is set to zero there, so the beat point is a true extremity of that coordinate).
    bounce : float
        Factor in (0, 1] on the curve's velocity at the beat points: small values give a marcato/staccato
        ictus (the hand nearly stops), 1 a legato pass.
    depth : float
        Amplitude (metres) of the forward movement of the hand at each ictus (for 3-D output).
    smoothness : float
        Width of the harmonic taper, harmonics of the bar.
    meter : int
        Beats per bar (4, 3 or 2; 2 for 6/8).
    time_signature : str
        ``"6/8"`` for the compound pattern; default ``"<meter>/4"``.
    """

    number: int
    name: str
    description: str
    knots: tuple[tuple[float, float, float], ...]
    beat_axes: str
    bounce: float
    depth: float = 0.02
    smoothness: float = 6.0
    meter: int = 4
    time_signature: str = ""

    def __post_init__(self) -> None:
        if len(self.beat_axes) != self.meter:
            raise ParameterError(
                f"model {self.number}: beat_axes {self.beat_axes!r} needs one letter per beat ({self.meter})"
            )

    @property
    def label(self) -> str:
        """The time signature: ``time_signature`` or ``"<meter>/4"``."""
        return self.time_signature or f"{self.meter}/4"

    @property
    def key(self) -> str:
        """``"<time signature>-<k>"``: the k-th model of its time signature (``"4/4-1"`` = model 1,
        ``"3/4-1"`` = model 6, ``"6/8-1"`` = model 8)."""
        same = sorted(n for n, m in ALL_MODELS.items() if m.label == self.label)
        k = same.index(self.number) + 1 if self.number in same else 1
        return f"{self.label}-{k}"

    @cached_property
    def _spline(self) -> CubicHermiteSpline:
        k = np.asarray(self.knots, dtype=np.float64)
        phase, xy = k[:, 0], k[:, 1:]
        # close the curve: repeat the first knot one period later
        phase_c = np.append(phase, 1.0)
        xy_c = np.vstack([xy, xy[:1]])
        slopes = CubicSpline(phase_c, xy_c, bc_type="periodic", axis=0)(phase_c, 1)
        for beat, axis_name in enumerate(self.beat_axes):
            idx = np.flatnonzero(np.isclose(phase_c, beat / self.meter))
            axis = _AXIS[axis_name]
            slopes[idx] *= self.bounce
            if axis is not None:
                slopes[idx, axis] = 0.0
        return CubicHermiteSpline(phase_c, xy_c, slopes, axis=0)

    @cached_property
    def _coefs(self) -> np.ndarray:
        """Complex Fourier coefficients, shape (_N_HARMONICS + 1, 2): ``xy(φ) = Re Σ_h c_h exp(2πihφ)``."""
        phi = np.arange(_N_FFT) / _N_FFT
        spectrum = np.fft.rfft(self._spline(phi), axis=0)[: _N_HARMONICS + 1] / _N_FFT
        h = np.arange(_N_HARMONICS + 1)
        spectrum[1:] *= 2.0
        return spectrum * np.exp(-0.5 * (h / self.smoothness) ** 2)[:, None]

    def _series(self, phase: np.ndarray, deriv: int) -> np.ndarray:
        h = np.arange(_N_HARMONICS + 1)
        coefs = self._coefs * (2j * np.pi * h[:, None]) ** deriv
        arg = (2 * np.pi * phase)[..., None] * h  # (..., H + 1)
        # Re(c e^{iθ}) = Re(c) cos θ − Im(c) sin θ, in real arithmetic
        return np.cos(arg) @ coefs.real - np.sin(arg) @ coefs.imag

    @property
    def beat_points(self) -> np.ndarray:
        """The beat points (x, y) in metres, shape (meter, 2)."""
        return self.position(np.arange(self.meter) / self.meter)[:, :2]

    def position(self, phase: np.ndarray) -> np.ndarray:
        """Position at template phase ``phase`` (any shape, periodic with period 1).

        Returns
        -------
        array, shape (*phase.shape, 3)
            x lateral, y vertical, z depth (forward), metres, relative to the pattern centre.
        """
        phase = np.mod(np.asarray(phase, dtype=np.float64), 1.0)
        xy = self._series(phase, 0)
        z = self.depth * np.cos(2 * np.pi * self.meter * phase)[..., None]
        return np.concatenate([xy, z], axis=-1)

    def derivative(self, phase: np.ndarray) -> np.ndarray:
        """Derivative of :meth:`position` with respect to phase, metres per bar, shape (*phase.shape, 3)."""
        phase = np.mod(np.asarray(phase, dtype=np.float64), 1.0)
        dxy = self._series(phase, 1)
        w = 2 * np.pi * self.meter
        dz = (-w * self.depth * np.sin(w * phase))[..., None]
        return np.concatenate([dxy, dz], axis=-1)


def _lemniscate(n: int = 16) -> tuple[tuple[float, float, float], ...]:
    # x = A sin(2π(φ + 1/8)), y = -B cos(4πφ): y minimum at beats 1 and 3, maximum at beats 2 and 4
    phi = np.arange(n) / n
    x = 0.22 * np.sin(2 * np.pi * (phi + 1 / 8))
    y = -0.12 * np.cos(4 * np.pi * phi)
    return tuple((float(p), float(a), float(b)) for p, a, b in zip(phi, x, y, strict=True))


def _circle(n: int = 16) -> tuple[tuple[float, float, float], ...]:
    # clockwise from the conductor's view: bottom (1) → left (2) → top (3) → right (4)
    phi = np.arange(n) / n
    x = -0.19 * np.sin(2 * np.pi * phi)
    y = -0.16 * np.cos(2 * np.pi * phi) + 0.03 * np.cos(4 * np.pi * phi)
    return tuple((float(p), float(a), float(b)) for p, a, b in zip(phi, x, y, strict=True))


MODELS: dict[int, ConductingModel] = {
    1: ConductingModel(
        number=1,
        name="classical",
        description="classical 4/4: down to beat 1, left to beat 2, right to beat 3, up to beat 4; marcato bounce",
        knots=(
            (0.000, 0.00, -0.20),
            (0.125, -0.04, -0.08),
            (0.250, -0.19, -0.12),
            (0.375, -0.02, -0.09),
            (0.500, 0.21, -0.11),
            (0.625, 0.13, 0.02),
            (0.750, 0.03, 0.20),
            (0.875, 0.01, 0.02),
        ),
        beat_axes="yxxy",
        bounce=0.35,
    ),
    2: ConductingModel(
        number=2,
        name="figure-eight",
        description="legato wide horizontal figure-eight: beats at the bottom-right, top-right, bottom-left, top-left",
        knots=_lemniscate(),
        beat_axes="yyyy",
        bounce=1.0,
    ),
    3: ConductingModel(
        number=3,
        name="box",
        description="staccato box: the hand stops at the four corners, bottom-left, bottom-right, top-right, top-left",
        knots=(
            (0.000, -0.16, -0.16),
            (0.125, 0.00, -0.18),
            (0.250, 0.16, -0.16),
            (0.375, 0.18, 0.00),
            (0.500, 0.16, 0.16),
            (0.625, 0.00, 0.18),
            (0.750, -0.16, 0.16),
            (0.875, -0.18, 0.00),
        ),
        beat_axes="----",
        bounce=0.05,
        depth=0.03,
    ),
    4: ConductingModel(
        number=4,
        name="circle",
        description="legato circle, clockwise from the conductor's view: bottom, left, top, right",
        knots=_circle(),
        beat_axes="yxyx",
        bounce=1.0,
        depth=0.015,
    ),
    5: ConductingModel(
        number=5,
        name="wave",
        description="W-wave: three bounces at the bottom travelling left to right, then a high arch back for beat 4",
        knots=(
            (0.000, -0.18, -0.15),
            (0.125, -0.10, 0.01),
            (0.250, 0.00, -0.15),
            (0.375, 0.10, 0.01),
            (0.500, 0.19, -0.15),
            (0.625, 0.15, 0.10),
            (0.750, 0.00, 0.22),
            (0.875, -0.16, 0.08),
        ),
        beat_axes="yyyy",
        bounce=0.25,
        depth=0.025,
    ),
}


#: Patterns for the other meters (numbered after the 4/4 ones so that ``model=1..5`` stays 4/4).
OTHER_METER_MODELS: dict[int, ConductingModel] = {
    6: ConductingModel(
        number=6,
        name="classical 3/4",
        description="classical 3/4 triangle: down to beat 1, right to beat 2, up to beat 3; marcato bounce",
        knots=(
            (0 / 6, 0.00, -0.20),
            (1 / 6, 0.06, -0.08),
            (2 / 6, 0.21, -0.11),
            (3 / 6, 0.13, 0.03),
            (4 / 6, 0.03, 0.20),
            (5 / 6, 0.00, 0.02),
        ),
        beat_axes="yxy",
        bounce=0.35,
        smoothness=4.5,  # the same band in Hz as the 4/4 models at the same tempo (a bar is 3/4 as long)
        meter=3,
    ),
    7: ConductingModel(
        number=7,
        name="classical 2/4",
        description="classical 2/4: down to beat 1 with a rebound out to the right, up to beat 2, back down",
        knots=(
            (0.00, 0.00, -0.20),
            (0.25, 0.12, -0.06),
            (0.50, 0.04, 0.18),
            (0.75, -0.05, 0.00),
        ),
        beat_axes="yy",
        bounce=0.35,
        smoothness=3.0,
        meter=2,
    ),
    8: ConductingModel(
        number=8,
        name="6/8 in two",
        description="compound duple (6/8 beaten in 2): down to beat 1, a loop out to the right that marks the "
        "two eighths after it, up to beat 2 and a smaller loop back down",
        knots=(
            (0 / 6, 0.00, -0.20),
            (1 / 6, 0.12, -0.10),
            (2 / 6, 0.16, 0.02),
            (3 / 6, 0.03, 0.17),
            (4 / 6, -0.07, 0.09),
            (5 / 6, -0.05, -0.04),
        ),
        beat_axes="yy",
        bounce=0.45,
        smoothness=3.5,
        meter=2,
        time_signature="6/8",
    ),
}

#: Every model by number: the 4/4 :data:`MODELS` and :data:`OTHER_METER_MODELS`.
ALL_MODELS: dict[int, ConductingModel] = {**MODELS, **OTHER_METER_MODELS}


def model_keys() -> dict[str, int]:
    """``{"4/4-1": 1, …, "4/4-5": 5, "3/4-1": 6, "2/4-1": 7, "6/8-1": 8}``."""
    return {m.key: n for n, m in ALL_MODELS.items()}


def models_for_meter(meter: int) -> list[int]:
    """Numbers of the models of ``meter`` beats per bar, in order (``[6]`` for 3)."""
    return sorted(n for n, m in ALL_MODELS.items() if m.meter == meter)


def get_model(model: int | str, *, meter: int | None = None) -> ConductingModel:
    """Return a model by number (1–7) or key (``"4/4-1"`` … ``"3/4-1"``, ``"2/4-1"``).

    Parameters
    ----------
    model : int or str
        Model number or key.
    meter : int, optional
        When given, the model must be a pattern of that many beats.

    Raises
    ------
    ParameterError
        Unknown model, or a model of another meter.
    """
    keys = model_keys()
    if isinstance(model, str) and model.strip() in keys:
        number = keys[model.strip()]
    elif isinstance(model, bool) or not isinstance(model, int | np.integer) or int(model) not in ALL_MODELS:
        raise ParameterError(f"model must be one of {sorted(ALL_MODELS)} or {', '.join(keys)}, got {model!r}")
    else:
        number = int(model)
    found = ALL_MODELS[number]
    if meter is not None and found.meter != meter:
        choices = ", ".join(f"{n} ({ALL_MODELS[n].key})" for n in models_for_meter(meter)) or "none"
        raise ParameterError(
            f"model {number} ({found.key}) is a {found.meter}/4 pattern but meter={meter} was asked; "
            f"models for {meter}/4: {choices}"
        )
    return found
