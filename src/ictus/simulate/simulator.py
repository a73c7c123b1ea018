"""Simulate a conducting take to a metronome (a :class:`~ictus.data.Recording`) together with its ground truth.

The hand follows one of :data:`~ictus.simulate.models.MODELS` as performed by a seeded subject, with every
realism of issue 2 §3 under a parameter; :func:`simulate` returns both the take and the truth.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ictus._validate import beats_per_bar, check_random_state, finite_float, positive_float, positive_int
from ictus.data import CHANNELS_2D, Recording
from ictus.errors import ParameterError
from ictus.simulate import body, variability
from ictus.simulate.models import ConductingModel, get_model

METER = 4  # the default meter (4/4 models 1–5)

#: Default realism parameters of :func:`simulate` (units in the docstring).
DEFAULTS: dict[str, Any] = {
    "warp": 0.15,
    "beat_jitter": 0.02,
    "scale": 0.05,
    "drift_position": 0.02,
    "drift_size": 0.08,
    "shape": 0.006,
    "style": 1.0,
    "noise": 0.0005,
    "sway": 0.01,
    "chest_rotation": 3.0,
    "heading": None,
    "wrist": 10.0,
    "warm_up": True,
    "cool_down": True,
    "dropout_rate": 0.0,
    "dropout_duration": 0.15,
    "lead_in": 1.0,
}

#: Realism parameters that switch every random variation off (style and body motion stay).
NO_VARIABILITY: dict[str, Any] = {
    "warp": 0.0,
    "beat_jitter": 0.0,
    "scale": 0.0,
    "drift_position": 0.0,
    "drift_size": 0.0,
    "shape": 0.0,
    "noise": 0.0,
    "warm_up": False,
    "cool_down": False,
    "dropout_rate": 0.0,
}


@dataclass(frozen=True, eq=False)
class GroundTruth:
    """What the simulator knows about its own take.

    Attributes
    ----------
    t : array, shape (n_samples,)
        Seconds from the bar line at the recording rate (``n_samples = ceil(bar_duration * sample_rate)``).
    template : array, shape (n_samples, 4)
        Noise-free ``pos_x, pos_y, vel_x, vel_y`` over one bar (metres, m/s) with the cycle mean removed,
        as ``preprocess(normalisation="cycle_mean")`` normalises.
    warps : array, shape (n_bars, n_samples)
        Each bar's true time warp: the template phase (bar = 1, relative to that bar, monotone) that the
        hand is at when the metronome is at bar phase ``t / bar_duration``. Identity = ``t / bar_duration``.
    channels : tuple of str
        ``CHANNELS_2D``.
    template_3d : array, shape (n_samples, 6)
        The same with depth: ``CHANNELS_3D`` order.
    hand_plane : array, shape (n_frames, 3)
        Noise-free hand rigid-body centre in the chest frame (right, up, forward) relative to the chest
        marker centroid, metres, for every frame.
    bar_duration : float
        Seconds.
    lag : float
        Seconds by which the beat points precede the beats.
    extremity_times : array, shape (meter,)
        Times within the bar (s) at which the template passes its beat points: ``k T / meter - lag`` mod ``T``.
    cycle_scale : array, shape (n_bars,)
        Each bar's drawn size factor (per-cycle scale times size drift).
    meter : int
        Beats per bar of the model.
    """

    t: np.ndarray
    template: np.ndarray
    warps: np.ndarray
    channels: tuple[str, ...]
    template_3d: np.ndarray
    hand_plane: np.ndarray
    bar_duration: float
    lag: float
    extremity_times: np.ndarray
    cycle_scale: np.ndarray
    meter: int = METER

    @property
    def goal_times(self) -> np.ndarray:
        """Beat instants within the bar, seconds, shape (meter,)."""
        return np.arange(self.meter) * self.bar_duration / self.meter


@dataclass(frozen=True, eq=False)
class Simulation:
    """A simulated take and its ground truth."""

    recording: Recording
    truth: GroundTruth

    def __repr__(self) -> str:
        return f"Simulation(recording={self.recording!r}, truth: template {self.truth.template.shape})"


def _smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * x * (x * (6 * x - 15) + 10)  # C2 ramp from 0 to 1


def _envelope(bar_pos: np.ndarray, n_bars: int, warm_up: bool, cool_down: bool) -> np.ndarray:
    """Amplitude envelope: 0.15 at rest, growing over bar 0 (warm-up) and shrinking over the last bar."""
    rest = 0.15
    env = np.ones_like(bar_pos)
    if warm_up:
        env = np.minimum(env, rest + (1 - rest) * _smoothstep(bar_pos / 0.85))
    if cool_down:
        env = np.minimum(env, rest + (1 - rest) * _smoothstep((n_bars - bar_pos) / 0.85))
    return env


def _check_params(params: dict[str, Any]) -> dict[str, Any]:
    unknown = sorted(set(params) - set(DEFAULTS))
    if unknown:
        raise ParameterError(f"unknown simulator parameter(s) {unknown}; known: {sorted(DEFAULTS)}")
    out = {**DEFAULTS, **params}
    for key in ("warp", "beat_jitter", "scale", "drift_position", "drift_size", "shape", "style", "noise",
                "sway", "chest_rotation", "wrist", "dropout_rate", "dropout_duration", "lead_in"):  # fmt: skip
        out[key] = finite_float(out[key], f"simulator parameter {key}", minimum=0)
    if out["warp"] >= 0.5:
        raise ParameterError(f"warp must be < 0.5 (fraction of a bar) to stay monotone, got {out['warp']}")
    if out["heading"] is not None:
        out["heading"] = finite_float(out["heading"], "simulator parameter heading")
    out["warm_up"] = bool(out["warm_up"])
    out["cool_down"] = bool(out["cool_down"])
    return out


def _plane_curve(
    model: ConductingModel, style: variability.SubjectStyle, x: np.ndarray, *, velocity: bool = True
) -> tuple[np.ndarray, np.ndarray | None]:
    """Styled model at continuous template position ``x`` (bars): positions (n, 3) and d/dx (n, 3), metres."""
    amp, ph = float(style.timing[0]), float(style.timing[1])
    phi = variability.style_phase(x, style.timing, model.meter)
    frac = np.mod(phi, 1.0)
    c, s = np.cos(style.rotation), np.sin(style.rotation)
    lin = np.array([[c, -s], [s, c]]) @ np.diag([style.size, style.size * style.aspect])
    base = model.position(phi)
    xy = base[:, :2] + variability.fourier_deformation(frac, style.shape)
    pos = np.column_stack([xy @ lin.T, style.size * base[:, 2]])
    if not velocity:
        return pos, None
    dphi = 1.0 + amp * np.cos(2 * np.pi * model.meter * x + ph)
    dbase = model.derivative(phi)
    dxy = dbase[:, :2] + variability.fourier_deformation(frac, style.shape, deriv=1)
    vel = np.column_stack([dxy @ lin.T, style.size * dbase[:, 2]]) * dphi[:, None]
    return pos, vel


#: Limits that keep a simulated take in memory: 10⁷ frames (about 28 h at 100 Hz, 1.4 GB of markers).
MAX_FRAMES = 10_000_000
MAX_BARS = 1_000_000
MAX_SAMPLE_RATE = 10_000.0  # Hz
MIN_BPM, MAX_BPM = 20.0, 400.0


def simulate(
    model: int | str | None = None,
    subject: int = 1,
    n_bars: int = 40,
    tempo_bpm: float = 120.0,
    sample_rate: float = 100.0,
    lag: float = 0.25,
    random_state: int | np.random.Generator | None = 0,
    *,
    meter: int | None = None,
    lab_up: str = "z",
    progress: Callable[[str, int, int], None] | None = None,
    **realism: Any,
) -> Simulation:
    """Simulate ``n_bars`` bars conducted to a metronome (4/4, 3/4 or 2/4), with the ground truth (paper §2).

    The hand's template is model ``model`` styled by ``subject``; each bar of the take is that template
    time-warped, scaled, drifted and perturbed, carried by a swaying chest, with marker noise.

    Parameters
    ----------
    model : int or str, optional
        Conducting model: 1–5 are the 4/4 patterns (:data:`~ictus.simulate.models.MODELS`), 6 the 3/4 and
        7 the 2/4 pattern, 8 the 6/8 pattern (in two); or a key ``"4/4-1"`` … ``"4/4-5"``, ``"3/4-1"``,
        ``"2/4-1"``, ``"6/8-1"``. Default: model 1, or
        the first model of ``meter`` when that is given.
    subject : int
        Seeds the subject's style (size, aspect, tilt, personal shape and timing, position in front of the
        chest); the same subject performs a model the same way whatever ``random_state``.
    n_bars : int
        Number of metronome bars (>= 3).
    tempo_bpm : float
        Metronome tempo, beats per minute.
    sample_rate : float
        Frame rate, Hz.
    lag : float
        Seconds by which the hand's beat points (extremities) precede the beats (paper §5: about 0.25 s).
    random_state : int, Generator or None
        Seeds everything that varies from take to take.
    meter : int, optional
        Beats per bar (4, 3 or 2); must match the model's when both are given.
    lab_up : {"z", "y"}
        The lab's vertical axis: ``"z"`` (Qualisys, Vicon, C3D convention) or ``"y"`` (OptiTrack Motive). The
        take is the same, expressed in that lab: ``(X, Y, Z)_y-up = (X, Z, -Y)_z-up``.
    progress : callable, optional
        ``progress(description, completed, total)``.
    **realism
        Overrides of :data:`DEFAULTS`:
        ``warp`` (sd of the per-bar smooth warp amplitude, fraction of a bar; 0.15),
        ``beat_jitter`` (sd of the hand's timing at each beat, s; 0.02),
        ``scale`` (sd of the per-bar size factor; 0.05),
        ``drift_position`` (amplitude of the slow drift of the pattern centre, m; 0.02),
        ``drift_size`` (size change from start to end, ± fraction; 0.08),
        ``shape`` (sd of per-bar smooth shape perturbation, m; 0.006),
        ``style`` (strength of the subject style, 0 = the plain model; 1),
        ``noise`` (marker noise sd, m; 0.0005),
        ``sway`` (chest translation amplitude, m; 0.01), ``chest_rotation`` (degrees; 3),
        ``heading`` (subject's heading in the lab, degrees; drawn in ±30 when None),
        ``wrist`` (hand rotation amplitude, degrees; 10),
        ``warm_up`` / ``cool_down`` (outlier first / last bar growing from and shrinking to rest; True),
        ``dropout_rate`` (marker drop-outs per second per marker; 0 = off), ``dropout_duration`` (mean, s; 0.15),
        ``lead_in`` (seconds recorded before the first and after the last beat; 1.0).
        :data:`NO_VARIABILITY` switches every random variation off.

    Returns
    -------
    Simulation
        ``recording`` (hand and chest markers (n_frames, 3, 3) in metres, lab frame Z-up (or ``lab_up``); beats from
        ``lead_in``; metadata with model, subject, seed, params) and ``truth`` (:class:`GroundTruth`).

    Raises
    ------
    ParameterError
        Unknown model or realism parameter; tempo outside 20–400 BPM, rate above 10 kHz, more than 10⁷ frames;
        fewer than 3 bars; negative lag.

    Examples
    --------
    >>> sim = simulate(model=1, subject=1, n_bars=4, random_state=0)
    >>> sim.recording.hand.shape[1:], sim.truth.template.shape
    ((3, 3), (200, 4))
    """
    if meter is not None:
        meter = beats_per_bar(meter, "meter")
    if model is None:
        from ictus.simulate.models import models_for_meter

        choices = models_for_meter(METER if meter is None else meter)
        if not choices:
            raise ParameterError(f"no simulator model has {meter} beats per bar; meters: 4, 3, 2")
        model = choices[0]
    mdl = get_model(model, meter=meter)
    if not isinstance(lab_up, str) or lab_up not in ("z", "y"):
        raise ParameterError(f"lab_up must be 'z' or 'y', got {lab_up!r}")
    n_beats = mdl.meter
    subject = positive_int(subject, "subject", minimum=0)
    n_bars = positive_int(n_bars, "n_bars", minimum=3, maximum=MAX_BARS)
    tempo = positive_float(tempo_bpm, "tempo_bpm")
    if not MIN_BPM <= tempo <= MAX_BPM:
        raise ParameterError(f"tempo_bpm must be between {MIN_BPM:g} and {MAX_BPM:g} BPM, got {tempo_bpm!r}")
    fs = positive_float(sample_rate, "sample_rate")
    if fs > MAX_SAMPLE_RATE:
        raise ParameterError(f"sample_rate must be at most {MAX_SAMPLE_RATE:g} Hz, got {sample_rate!r}")
    lag = finite_float(lag, "lag", minimum=0)
    p = _check_params(realism)
    seed = int(random_state) if isinstance(random_state, int | np.integer) else None
    rng = check_random_state(random_state)

    bar_t = n_beats * 60.0 / tempo  # [s/bar] = [beats/bar] * [60 s/min] / [beats/min]
    if lag >= bar_t:
        raise ParameterError(f"lag must be shorter than a bar ({bar_t:g} s), got {lag}")
    style = variability.subject_style(subject, mdl.number, strength=p["style"])
    lead = p["lead_in"]
    n_frames = round((n_bars * bar_t + 2 * lead) * fs) + 1
    if n_frames > MAX_FRAMES:
        raise ParameterError(
            f"n_bars={n_bars} at {tempo:g} BPM and {fs:g} Hz asks for {n_frames:.3g} frames, more than "
            f"{MAX_FRAMES:.0e}; use fewer bars or a lower sample_rate"
        )
    frame_t = np.arange(n_frames) / fs
    beat_times = lead + np.arange(n_bars * n_beats + 1) * bar_t / n_beats

    # --- timing: the hand's gesture clock, with warps and beat jitter
    clock, _ = variability.gesture_clock(
        rng, n_bars=n_bars, bar_duration=bar_t, meter=n_beats, warp=p["warp"], beat_jitter=p["beat_jitter"]
    )
    tau = frame_t - lead  # metronome time from the first downbeat [s]
    g = clock(tau)
    bar_pos = g / bar_t  # continuous bar position of the hand
    x = bar_pos + lag / bar_t  # template position: beat points lag seconds early

    # --- per-bar and slow variations (drawn in a fixed order for reproducibility)
    n_var = n_bars + 2
    cycle_scale = 1.0 + p["scale"] * rng.standard_normal(n_var)
    h = np.arange(1, variability.N_HARMONICS + 1)[None, :, None, None]
    cycle_shape = p["shape"] * rng.standard_normal((n_var, variability.N_HARMONICS, 2, 2)) / h
    drift_period = rng.uniform(0.8, 1.6, size=2) * n_bars
    drift_phase = rng.uniform(0, 2 * np.pi, size=2)
    drift_sign = rng.choice([-1.0, 1.0])
    heading = p["heading"] if p["heading"] is not None else float(rng.uniform(-30, 30))
    if progress is not None:
        progress("simulate", 1, 3)

    var_pos = bar_pos + 1.0  # index into the n_bars + 2 per-bar draws (bar -1 … n_bars)
    s = variability.smooth_per_bar(cycle_scale, var_pos)
    size_drift = 1.0 + drift_sign * p["drift_size"] * (2 * np.clip(bar_pos, 0, n_bars) / n_bars - 1)
    env = _envelope(bar_pos, n_bars, p["warm_up"], p["cool_down"])
    amp = env * s * size_drift
    offset = p["drift_position"] * np.sin(2 * np.pi * bar_pos[:, None] / drift_period + drift_phase)
    rest_drop = np.zeros((n_frames, 3))
    rest_drop[:, 1] = -0.08 * (1 - env)  # the hand rests lower before and after

    curve, _ = _plane_curve(mdl, style, x, velocity=False)
    pert = variability.fourier_deformation(
        np.mod(x, 1.0), variability.smooth_per_bar(cycle_shape, var_pos), deriv=0
    )
    local = style.centre + rest_drop + amp[:, None] * (curve + np.column_stack([pert, np.zeros(n_frames)]))
    local[:, :2] += offset

    # --- bodies: chest sway and rotation, hand rigid body
    origin, axes = body.chest_pose(
        rng, frame_t, sway=p["sway"], rotation_deg=p["chest_rotation"], heading_deg=heading
    )
    chest = body.markers_from_pose(origin, axes, body.CHEST_MARKERS)
    hand_centre = origin + np.einsum("nij,nj->ni", axes, local)
    hand = body.markers_from_pose(
        hand_centre, body.hand_axes(axes, x, wrist_deg=p["wrist"]), body.HAND_MARKERS
    )
    if p["noise"] > 0:
        hand = hand + rng.normal(0.0, p["noise"], size=hand.shape)
        chest = chest + rng.normal(0.0, p["noise"], size=chest.shape)
    if p["dropout_rate"] > 0:
        mask = variability.dropout_mask(
            rng,
            n_frames=n_frames,
            n_markers=hand.shape[1] + chest.shape[1],
            sample_rate=fs,
            rate=p["dropout_rate"],
            duration=p["dropout_duration"],
        )
        hand[mask[:, : hand.shape[1]]] = np.nan
        chest[mask[:, hand.shape[1] :]] = np.nan
    if lab_up == "y":  # the same take in a Y-up lab: (X, Y, Z) -> (X, Z, -Y), a rotation about X
        hand = np.stack([hand[..., 0], hand[..., 2], -hand[..., 1]], axis=-1)
        chest = np.stack([chest[..., 0], chest[..., 2], -chest[..., 1]], axis=-1)
    if progress is not None:
        progress("simulate", 2, 3)

    mid = np.arange(n_bars) + 0.5  # bar centres
    scale_per_bar = variability.smooth_per_bar(cycle_scale, mid + 1.0) * (
        1.0 + drift_sign * p["drift_size"] * (2 * mid / n_bars - 1)
    )
    truth = _truth(mdl, style, clock, bar_t=bar_t, fs=fs, lag=lag, n_bars=n_bars, local=local)
    truth = GroundTruth(**{**truth.__dict__, "cycle_scale": scale_per_bar})
    params = {**p, "heading": heading}
    metadata = {
        "source": "ictus.simulate",
        "model": mdl.number,
        "model_name": mdl.name,
        "model_key": mdl.key,
        "meter": n_beats,
        "subject": subject,
        "seed": seed,
        "n_bars": n_bars,
        "tempo_bpm": tempo,
        "lag": lag,
        "lab_up": lab_up,
        "params": params,
    }
    rec = Recording(
        hand=hand, chest=chest, sample_rate=fs, beat_times=beat_times, meter=n_beats, metadata=metadata
    )
    if progress is not None:
        progress("simulate", 3, 3)
    return Simulation(recording=rec, truth=truth)


def _truth(
    mdl: ConductingModel,
    style: variability.SubjectStyle,
    clock: Callable[[np.ndarray], np.ndarray],
    *,
    bar_t: float,
    fs: float,
    lag: float,
    n_bars: int,
    local: np.ndarray,
) -> GroundTruth:
    n_s = int(np.ceil(bar_t * fs - 1e-9))
    t = np.arange(n_s) / fs
    pos, dpos = _plane_curve(mdl, style, t / bar_t + lag / bar_t)
    vel = dpos / bar_t  # [m/bar] / [s/bar] = [m/s]
    pos = pos - pos.mean(axis=0)
    vel = vel - vel.mean(axis=0)
    template_3d = np.column_stack([pos, vel])
    template = template_3d[:, [0, 1, 3, 4]]
    u = t / bar_t
    bars = np.arange(n_bars)[:, None]
    warps = clock((bars + u[None, :]) * bar_t) / bar_t - bars
    extremity = np.mod(np.arange(mdl.meter) * bar_t / mdl.meter - lag, bar_t)
    for arr in (t, template, template_3d, warps, extremity):
        arr.flags.writeable = False
    return GroundTruth(
        t=t,
        template=template,
        warps=warps,
        channels=CHANNELS_2D,
        template_3d=template_3d,
        hand_plane=local,
        bar_duration=bar_t,
        lag=lag,
        extremity_times=extremity,
        cycle_scale=np.ones(n_bars),
        meter=mdl.meter,
    )


__all__ = ["DEFAULTS", "NO_VARIABILITY", "GroundTruth", "Simulation", "simulate"]
