"""Goal-point adaptation: goal points on beats, velocity = d(position)/dt, gain bounds, user beats honoured."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import splrep

from ictus.conduct.adapt import AdaptedGesture, adapt, goal_errors, goal_times_for, pattern_centre, time_map
from ictus.errors import DataError, ParameterError
from ictus.learn.gesture import GeneralisedGesture
from ictus.music.types import Beats


def make_gesture(
    period: float = 2.0, meter: int = 4, velocity_source: str = "derivative"
) -> GeneralisedGesture:
    """A smooth periodic test bar: a figure with distinct goal points (splrep per=True per channel)."""
    t = np.linspace(0.0, period, 81)
    w = 2 * np.pi / period
    x = 0.3 * np.sin(w * t) + 0.1 * np.sin(2 * w * t)
    y = 0.4 * np.cos(meter * w * t / 2) + 0.05 * np.sin(w * t)
    vx = 0.3 * w * np.cos(w * t) + 0.2 * w * np.cos(2 * w * t)
    vy = -0.4 * meter * w / 2 * np.sin(meter * w * t / 2) + 0.05 * w * np.cos(w * t)
    reps = [splrep(t, ch, per=True, k=3, s=0) for ch in (x, y, vx, vy)]
    knots = reps[0][0]
    n_coef = knots.size - 4
    coefs = np.column_stack([c[:n_coef] for _, c, _ in reps])
    return GeneralisedGesture(
        knots=knots, coefs=coefs, period=period, meter=meter, velocity_source=velocity_source
    )


def tempo_change_beats(meter: int = 4, first: int = 1) -> Beats:
    """Beats at 100 BPM, then 130 BPM, then 70 BPM (sudden changes), starting on beat ``first``."""
    ibi = np.r_[np.full(8, 0.6), np.full(8, 60 / 130), np.full(8, 60 / 70)]
    times = 0.4 + np.r_[0.0, np.cumsum(ibi)]
    bib = (np.arange(times.size) + first - 1) % meter + 1
    return Beats(times=times, beat_in_bar=bib, meter=meter, source="file")


@pytest.mark.parametrize("timing", ["linear", "smooth"])
@pytest.mark.parametrize("first", [1, 3])
def test_goal_points_land_on_beats(timing: str, first: int) -> None:
    g = make_gesture()
    beats = tempo_change_beats(first=first)
    tm = time_map(g, beats, timing=timing)
    tau = tm(beats.times)
    expected_phase = (beats.beat_in_bar - 1) * g.period / g.meter
    assert np.allclose(np.mod(tau, g.period), expected_phase, atol=1e-9)
    # sampled at 1 kHz the trajectory passes closest to each goal point within 1 ms of its beat
    traj = adapt(g, beats, rate=1000.0, timing=timing)
    goals = g.position(expected_phase)
    for bt, goal in zip(beats.times, goals, strict=True):
        near = np.abs(traj.t - bt) < 0.05
        d = np.linalg.norm(traj.position[near] - goal, axis=1)
        assert abs(traj.t[near][np.argmin(d)] - bt) < 1e-3
    err = goal_errors(traj, g)
    assert np.isfinite(err).all() and err.max() < 1e-4  # metres, from the 1 kHz samples


def test_unwrapped_goal_times_follow_labels() -> None:
    g = make_gesture(period=2.0, meter=4)
    beats = Beats(times=[0.0, 0.5, 1.0, 1.5, 2.0], beat_in_bar=np.array([3, 4, 1, 3, 4]), meter=4)
    # 3 -> 4 -> 1 one step each, 1 -> 3 skips beat 2 (two steps), 3 -> 4 one step
    assert np.allclose(goal_times_for(g, beats), [1.0, 1.5, 2.0, 3.0, 3.5])


@pytest.mark.parametrize("timing", ["linear", "smooth"])
def test_velocity_is_derivative_of_position(timing: str) -> None:
    g = make_gesture()
    beats = tempo_change_beats()
    loud = lambda t: 1.0 + 0.4 * np.sin(2 * np.pi * t / 5.0)  # noqa: E731
    traj = adapt(g, beats, rate=1000.0, timing=timing, gain=loud, t_end=beats.times[-1] + 1.0)
    numeric = np.gradient(traj.position, traj.t, axis=0)
    # away from the beats (where linear timing has a velocity jump) they agree to O(dt^2)
    dist = np.min(np.abs(traj.t[:, None] - beats.times[None, :]), axis=1)
    keep = dist > 2e-3
    scale = np.abs(traj.velocity).max()
    assert np.abs(numeric[keep] - traj.velocity[keep]).max() < 2e-3 * scale


def test_linear_velocity_scales_with_inverse_stretch() -> None:
    g = make_gesture(period=2.0)
    # the gesture's own tempo (0.5 s per beat) then an interval twice as long
    beats = Beats(times=[0.0, 0.5, 1.0, 2.0], beat_in_bar=np.array([1, 2, 3, 4]), meter=4)
    traj = adapt(g, beats, rate=1000.0)
    s = np.argmin(np.abs(traj.t - 1.5))  # music 1.5 s = gesture 1.25 s, stretched 2x
    assert np.allclose(traj.position[s], g.position(np.array([1.25]))[0], atol=1e-9)
    assert np.allclose(traj.velocity[s], 0.5 * g.velocity(np.array([1.25]))[0], atol=1e-9)


def test_smooth_timing_has_no_velocity_jump_and_linear_does() -> None:
    g = make_gesture()
    beats = tempo_change_beats()
    i = 8  # tempo changes 100 -> 130 BPM at this beat
    eps = 1e-7
    t = np.array([beats.times[i] - eps, beats.times[i] + eps])
    lin, smo = (time_map(g, beats, timing=m).evaluate(t, nu=1) for m in ("linear", "smooth"))
    assert abs(lin[1] - lin[0]) > 0.1
    assert abs(smo[1] - smo[0]) < 1e-5
    # the smooth map stays monotone
    tt = np.linspace(0, beats.times[-1] + 1, 5000)
    assert (time_map(g, beats, timing="smooth").evaluate(tt, nu=1) > 0).all()


def test_amplitude_within_bounds() -> None:
    g = make_gesture()
    beats = tempo_change_beats()
    wild = lambda t: 3.0 * np.sin(2 * np.pi * t / 3.0)  # noqa: E731  (goes far outside the limits)
    traj = adapt(g, beats, gain=wild, gain_limits=(0.5, 1.5))
    assert traj.gain.min() >= 0.5 and traj.gain.max() <= 1.5
    c = pattern_centre(g)
    t_bar = np.linspace(0, g.period, 400, endpoint=False)
    r_max = np.linalg.norm(g.position(t_bar) - c, axis=1).max()
    r = np.linalg.norm(traj.position - c, axis=1)
    assert r.max() <= 1.5 * r_max + 1e-9
    # the gain array form is the same as the callable form sampled on the grid
    again = adapt(g, beats, gain=np.clip(wild(traj.t), 0.5, 1.5), gain_limits=(0.5, 1.5))
    assert np.allclose(again.position, traj.position)


def test_user_beats_honoured_exactly_and_edges() -> None:
    g = make_gesture()
    times = np.array([1.234567, 1.9, 2.61, 3.3, 4.05, 4.8])
    beats = Beats(times=times, beat_in_bar=np.array([2, 3, 4, 1, 2, 3]), meter=4, source="file")
    traj = adapt(g, beats, rate=100.0, t_end=6.0)
    assert traj.beats is beats and np.array_equal(traj.beats.times, times)
    tm = time_map(g, beats)
    assert np.allclose(tm(times), (np.arange(6) + 1) * 0.5, atol=1e-12)
    # extrapolation before the first beat keeps the first interval's tempo
    assert np.isclose(tm.evaluate(np.array([0.0]), nu=1)[0], 0.5 / (1.9 - 1.234567))
    held = time_map(g, beats, edges="hold")
    assert np.allclose(held(np.array([0.0, 6.0])), [0.5, 3.0])
    assert np.allclose(held.evaluate(np.array([0.0, 6.0]), nu=1), 0.0)
    assert traj.t[-1] == pytest.approx(6.0) and traj.t[0] == 0.0


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"timing": "cubic"}, ParameterError, "timing must be one of"),
        ({"edges": "wrap"}, ParameterError, "edges must be one of"),
        ({"rate": 0}, ParameterError, "rate must be a positive"),
        ({"gain_limits": (2.0, 1.0)}, ParameterError, "gain_limits"),
        ({"gain": np.ones(3)}, DataError, "gain must have length"),
    ],
)
def test_bad_parameters(kwargs: dict, error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        adapt(make_gesture(), tempo_change_beats(), **kwargs)


def test_meter_mismatch_and_too_few_beats() -> None:
    g = make_gesture(meter=4)
    with pytest.raises(ParameterError, match="gesture beats 4 per bar but the music has meter 3"):
        adapt(g, Beats(times=[0.0, 1.0, 2.0], beat_in_bar=np.array([1, 2, 3]), meter=3))
    with pytest.raises(DataError, match="at least 2 beats"):
        adapt(g, Beats(times=[1.0], beat_in_bar=np.array([1]), meter=4))


def test_three_dimensional_gesture() -> None:
    from ictus.data import CHANNELS_3D

    g2 = make_gesture()
    coefs = np.column_stack([g2.coefs[:, :2], 0.5 * g2.coefs[:, 1], g2.coefs[:, 2:], 0.5 * g2.coefs[:, 3]])
    g3 = GeneralisedGesture(knots=g2.knots, coefs=coefs, period=g2.period, channels=CHANNELS_3D)
    traj = adapt(g3, tempo_change_beats(), timing="smooth")
    assert traj.position.shape[1] == 3 and traj.channels == CHANNELS_3D
    assert np.allclose(traj.position[:, 2], 0.5 * traj.position[:, 1])


@pytest.mark.parametrize("timing", ["linear", "smooth"])
def test_streaming_step_matches_sampled(timing: str) -> None:
    g, beats = make_gesture(), tempo_change_beats()
    loud = lambda t: 0.8 + 0.2 * np.cos(t)  # noqa: E731
    traj = adapt(g, beats, rate=100.0, timing=timing, gain=loud)
    live = AdaptedGesture(g, beats, timing=timing, gain=loud)
    for i in (0, 123, 777, traj.t.size - 1):
        x, v = live.step(traj.t[i])
        assert np.allclose(x, traj.position[i], atol=1e-12) and np.allclose(v, traj.velocity[i], atol=1e-9)
    with pytest.raises(ParameterError, match="gain must be a callable"):
        AdaptedGesture(g, beats, gain=np.ones(3))


def test_loudness_gain_adds_no_jerk_spikes():
    """Issue 15 item 8: with the C¹ loudness gain, smooth timing keeps its peak jerk (no velocity kinks)."""
    from ictus.music.loudness import loudness_envelope
    from ictus.music.synth import synthesise_demo
    from ictus.robot.pd import jerk

    demo = synthesise_demo(duration=30.0, sr=8000, random_state=0)
    loud = loudness_envelope(y=demo.y, sr=demo.sr, smooth_s=2.0)
    gesture = make_gesture()
    peaks = []
    for gain in (None, loud.gain_function(min_gain=0.6, max_gain=1.0)):
        traj = adapt(
            gesture, demo.beats, rate=1000.0, timing="smooth", gain=gain, gain_limits=(0.6, 1.0), t_end=29.0
        )
        inside = (traj.t > 1.0) & (traj.t < 28.0)
        peaks.append(float(np.linalg.norm(jerk(traj.t, traj.position)[inside], axis=-1).max()))
    assert peaks[1] < 1.5 * peaks[0]
