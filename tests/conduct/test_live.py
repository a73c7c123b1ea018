"""Live conducting: the anticipating stepper (monotone, C¹, goal points on the aimed beats, rest), the causal
loudness gain, and the whole causal chain on clicks (beats found, nothing looked ahead)."""

from __future__ import annotations

import numpy as np
import pytest
from test_adapt import make_gesture

from click_audio import SR, click_track, clicks
from ictus.conduct.live import LiveConductor, LiveGesture, monotone_piece
from ictus.conduct.live_report import live_scores
from ictus.errors import ParameterError
from ictus.music.loudness_stream import CausalGain


@pytest.mark.parametrize("seed", range(20))
def test_monotone_piece_never_runs_backwards_and_keeps_the_start(seed):
    rng = np.random.default_rng(seed)
    t0, tau0 = rng.uniform(0, 5), rng.uniform(-1, 1)
    r0, r1 = rng.uniform(0, 4, size=2)
    t1, tau1 = t0 + rng.uniform(0.05, 1.0), tau0 + rng.uniform(0.01, 1.0)
    piece = monotone_piece(t0, tau0, r0, t1, tau1, r1)
    t = np.linspace(t0, max(t1, piece.t1) + 0.5, 2001)
    tau, rate = piece.at(t)
    assert (np.diff(tau) >= -1e-12).all() and (rate >= -1e-9).all()
    assert tau[0] == pytest.approx(tau0) and rate[0] == pytest.approx(r0)
    assert piece.at(piece.t1)[0] == pytest.approx(tau1)  # it reaches the goal (early only if it must)
    assert piece.t1 <= t1 + 1e-12


def test_goal_points_land_on_the_aimed_beats_and_velocity_has_no_steps():
    g = make_gesture()  # 2 s bar, 4 beats: 0.5 s of gesture per beat
    hand = LiveGesture(g)
    beats = 0.4 + 0.6 * np.arange(12)
    t = np.arange(1, 8000) / 1000.0
    pos, vel = [], []
    k = 0
    for i, ti in enumerate(t):
        while k < beats.size and (
            k == 0 or ti > beats[k - 1]
        ):  # aim at the next beat once the last one passed
            predicted = beats[k] + (0.03 if k % 3 == 1 else 0.0)  # a prediction that is first late …
            hand.aim(
                ti - 1e-3 if i else 0.0,
                beat_index=k,
                beat_time=predicted,
                beat_in_bar=k % 4 + 1,
                period_s=0.6,
            )
            k += 1
        if k and abs(ti - (beats[k - 1] - 0.25)) < 5e-4:  # … and corrected a quarter beat before
            hand.aim(
                ti - 1e-3, beat_index=k - 1, beat_time=beats[k - 1], beat_in_bar=(k - 1) % 4 + 1, period_s=0.6
            )
        x, v = hand.step(ti)
        pos.append(x)
        vel.append(v)
    crossings = dict(hand.crossings)
    for j, b in enumerate(beats[:11]):
        assert crossings[j] == pytest.approx(b, abs=1.5e-3)
    vel = np.array(vel)
    dv = np.linalg.norm(np.diff(vel, axis=0), axis=1)
    assert dv.max() < 25 * np.median(dv) + 1e-3  # no velocity step at any re-aim (C¹ time map)
    with pytest.raises(ParameterError, match="must not decrease"):
        hand.step(1.0)


def test_rest_finishes_the_bar_and_stops_smoothly():
    g = make_gesture()
    hand = LiveGesture(g)
    hand.aim(0.0, beat_index=0, beat_time=0.5, beat_in_bar=1, period_s=0.5)
    for t in np.arange(0.001, 1.2, 0.001):
        hand.step(t)
    hand.rest(1.2)
    taus, speeds = [], []
    for t in np.arange(1.201, 5.0, 0.001):
        _, v = hand.step(t)
        tau, _ = hand.tau(t)
        taus.append(float(tau))
        speeds.append(float(np.linalg.norm(v)))
    assert (np.diff(taus) >= -1e-12).all()
    assert taus[-1] == pytest.approx(round(taus[-1] / g.period) * g.period)  # at rest on a bar line
    assert speeds[-1] == pytest.approx(0.0, abs=1e-9) and hand.settled(5.0)
    assert max(np.abs(np.diff(speeds))) < 0.05  # no jerk into rest


def test_causal_gain_is_c1_and_follows_the_level():
    gain = CausalGain()
    t = np.arange(0, 8, 0.0116)
    power = np.where(t < 4, 1e-4, 1e-1)  # quiet, then 30 dB louder
    values, slopes = [], []
    for i, ti in enumerate(t):
        gain.update(ti, power=power[i])
        ts = ti + np.arange(0, 0.0116, 0.001)
        g, dg = gain.at(ts)
        values.append(g)
        slopes.append(dg)
    values, slopes = np.concatenate(values), np.concatenate(slopes)
    assert values.min() >= 0.6 - 1e-12 and values.max() <= 1.0 + 1e-12
    np.testing.assert_allclose(np.gradient(values, 0.001)[5:-5], slopes[5:-5], atol=0.02)
    assert np.abs(np.diff(slopes)).max() < 0.02  # the slope never steps: C¹


def test_tracks_clicks_and_looks_no_further_than_the_current_block():
    y, times = clicks(100.0, 12.0)
    c = LiveConductor(make_gesture(), sr=SR, rate=100.0)
    for i in range(0, y.size, 512):
        c.process(y[i : i + 512])
    scores = live_scores(times, c.beat_times(), c.goal_times())
    assert scores["f_measure"] > 0.95 and scores["lock_start"] is not None and scores["lock_start"] <= 4
    assert scores["goal_error_ms_median"] < 25.0
    # causality: replacing everything after 8 s by other audio changes nothing declared before 8 s
    y2 = y.copy()
    y2[8 * SR :] = np.random.default_rng(0).standard_normal(y2.size - 8 * SR).astype(np.float32) * 0.1
    c2 = LiveConductor(make_gesture(), sr=SR, rate=100.0)
    for i in range(0, y2.size, 512):
        c2.process(y2[i : i + 512])
    a, b = c.beat_times(), c2.beat_times()
    np.testing.assert_array_equal(a[a < 7.9], b[b < 7.9])


def test_music_stopping_brings_the_hand_to_rest():
    y, _ = clicks(120.0, 10.0)
    y[6 * SR :] = 0.0
    c = LiveConductor(make_gesture(), sr=SR, rate=100.0, record=True)
    for i in range(0, y.size, 512):
        c.process(y[i : i + 512])
    c.finish()
    ticks = np.vstack(c.ticks)
    end = c.hand.time
    assert c.hand.settled(end) and c.hand.tau(end)[1] == 0.0  # the gesture stands still on a bar line …
    tau = c.hand.tau(end)[0]
    assert tau == pytest.approx(round(tau / 2.0) * 2.0)
    speed = np.linalg.norm(ticks[:, 3:5], axis=1)
    assert speed[-10:].max() < 0.1 * speed.max()  # … only the amplitude may still fade with the level
    assert end < 6.0 + 2 * 2.0 + 1.0  # within about a bar after the music stopped (a 2 s bar at 120 BPM)
    assert c.tracker.state.stopped and not c.tracker.state.active
    assert c.stats.jerk_peak < 2000


def _subito_clicks(a: float, b: float, seconds: float = 24.0) -> tuple[np.ndarray, np.ndarray]:
    """Clicks at ``a`` BPM for the first half, then suddenly at ``b`` BPM (accent every fourth)."""
    half = seconds / 2
    first = np.arange(0.5, half, 60.0 / a)
    second = first[-1] + 60.0 / b * np.arange(1, int((seconds - 0.3 - first[-1]) * b / 60.0))
    times = np.concatenate([first, second])
    return click_track(times, seconds), times


@pytest.mark.parametrize(("a", "b"), [(80.0, 125.0), (125.0, 80.0)])
def test_a_sudden_tempo_change_is_followed_by_a_switch(a, b):
    from ictus.music.live_beats import LiveBeatTracker
    from ictus.music.onset_stream import OnsetStream

    y, times = _subito_clicks(a, b)
    stream = OnsetStream(sr=SR)
    tracker = LiveBeatTracker(fps=stream.fps, method="score")
    for i in range(0, y.size, 512):
        tracker.process(stream.process(y[i : i + 512]))
    est = np.array([e.time for e in tracker.state.beats])
    scores = live_scores(times, est, est)
    assert tracker.n_switches >= 1  # the competing tempo took over …
    assert tracker.state.bpm == pytest.approx(b, rel=0.03)
    # … soon enough for the beats after the change to be found again (the pre-switch tracker took 13+ beats)
    assert scores["lock_changes"] and scores["lock_changes"][0] is not None and scores["lock_changes"][0] <= 6
    # no switch while the tempo holds
    y2, _ = clicks(a, 20.0)
    stream = OnsetStream(sr=SR)
    steady = LiveBeatTracker(fps=stream.fps, method="score")
    for i in range(0, y2.size, 512):
        steady.process(stream.process(y2[i : i + 512]))
    assert steady.n_switches == 0


def _glide_clicks(a: float, b: float, seconds: float = 24.0) -> tuple[np.ndarray, np.ndarray]:
    """Clicks whose tempo glides from ``a`` to ``b`` BPM between 4 s and ``seconds - 4`` s (accent every fourth)."""
    t = np.arange(0.0, seconds, 0.001)
    bpm = np.interp(t, [0.0, 4.0, seconds - 4.0, seconds], [a, a, b, b])
    phase = np.cumsum(bpm / 60.0 * 0.001)  # beats elapsed
    times = np.interp(np.arange(1, phase[-1] - 0.3), phase, t)
    return click_track(times, seconds), times


def _track(y: np.ndarray, method: str = "score"):
    from ictus.music.live_beats import LiveBeatTracker
    from ictus.music.onset_stream import OnsetStream

    stream = OnsetStream(sr=SR)
    tracker = LiveBeatTracker(fps=stream.fps, method=method)
    worst = 0.0  # largest timing correction seen, in periods
    pending = 0  # most beats ever waiting for their timing feedback
    for i in range(0, y.size, 512):
        tracker.process(stream.process(y[i : i + 512]))
        pending = max(pending, len(tracker._beat_exact))
        if np.isfinite(tracker._period):
            worst = max(worst, abs(tracker._phase_corr) / tracker._period)
    return tracker, np.array([e.time for e in tracker.state.beats]), worst, pending


def _offsets_ms(est: np.ndarray, ref: np.ndarray, after: float = 6.0) -> np.ndarray:
    ref = ref[ref > after]
    return 1000.0 * np.array([est[np.argmin(np.abs(est - r))] - r for r in ref])


@pytest.mark.parametrize(("a", "b"), [(140.0, 90.0), (90.0, 140.0)])
def test_timing_feedback_follows_a_glide_that_the_tempo_estimate_lags(a, b, monkeypatch):
    import ictus.music.live_beats as live_beats

    y, times = _glide_clicks(a, b)
    _, est, worst, _ = _track(y)
    with_feedback = np.median(np.abs(_offsets_ms(est, times)))
    assert with_feedback < 20.0
    assert 0.0 < worst <= live_beats.PHASE_MAX  # bounded, and it did act
    monkeypatch.setattr(live_beats, "PHASE_GAIN", 0.0)
    _, est0, worst0, _ = _track(y)
    without = _offsets_ms(est0, times)
    assert worst0 == 0.0
    # without it every prediction is early while the tempo falls and late while it rises (the lag of the
    # recent-weighted tempo window: 38-46 ms when measured)
    assert np.median(np.abs(without)) > 2 * with_feedback
    assert np.sign(np.median(without)) == (1 if b > a else -1)


def test_timing_feedback_stays_near_zero_on_steady_clicks():
    y, times = clicks(100.0, 16.0)
    _, est, worst, _ = _track(y)
    assert worst < 0.05  # under 5 % of a period: steady music needs no correction
    assert np.median(np.abs(_offsets_ms(est, times))) < 15.0


@pytest.mark.parametrize(("method", "most"), [("score", 2), ("pll", 0)])
def test_beats_waiting_for_timing_feedback_stay_bounded(method, most):
    # the score tracker keeps a beat until its onsets are in (an eighth of a period later); the PLL has no
    # timing feedback and keeps none (it kept every beat of the run)
    y, _ = clicks(100.0, 16.0)
    tracker, est, _, pending = _track(y, method)
    assert est.size >= 15 and pending <= most and len(tracker._beat_exact) <= most


def _pointer_beats(y: np.ndarray) -> tuple[np.ndarray, object]:
    from ictus.music.live_beats import LiveBeatTracker
    from ictus.music.onset_stream import OnsetStream

    stream = OnsetStream(sr=SR)
    tracker = LiveBeatTracker(fps=stream.fps, method="pointer")
    for i in range(0, y.size, 512):
        tracker.process(stream.process(y[i : i + 512]))
    return np.array([e.time for e in tracker.state.beats]), tracker


@pytest.mark.parametrize("bpm", [70.0, 100.0, 150.0])
def test_the_beat_pointer_tracks_clicks_and_looks_no_further_than_the_current_block(bpm):
    y, times = clicks(bpm, 14.0)
    c = LiveConductor(make_gesture(), sr=SR, rate=100.0, method="pointer")
    for i in range(0, y.size, 512):
        c.process(y[i : i + 512])
    scores = live_scores(times, c.beat_times(), c.goal_times())
    assert scores["f_measure"] > 0.9 and scores["lock_start"] is not None and scores["lock_start"] <= 6
    assert scores["goal_error_ms_median"] < 25.0  # the hand is aimed at fixed predictions, not the raw filter
    assert abs(c.tracker.state.bpm / bpm - 1) < 0.03
    y2 = y.copy()
    y2[8 * SR :] = np.random.default_rng(0).standard_normal(y2.size - 8 * SR).astype(np.float32) * 0.1
    a, b = c.beat_times(), _pointer_beats(y2)[0]
    np.testing.assert_array_equal(a[a < 7.9], b[b < 7.9])


@pytest.mark.parametrize(("a", "b"), [(80.0, 125.0), (125.0, 80.0)])
def test_the_beat_pointer_follows_a_sudden_tempo_change(a, b):
    y, times = _subito_clicks(a, b)
    est, tracker = _pointer_beats(y)
    scores = live_scores(times, est, est)
    assert tracker.state.bpm == pytest.approx(b, rel=0.03)
    assert scores["lock_changes"] and scores["lock_changes"][0] is not None and scores["lock_changes"][0] <= 6


@pytest.mark.parametrize("seed", [11, 13])
def test_the_beat_pointer_relocks_at_the_beat_level_after_a_sudden_slowing_down(seed):
    # music with eighth notes slowing 100 → 70 BPM: the pointer follows the eighths (140 BPM) after the change;
    # the off-line octave check on its recent beats (every other one weak) declares every second one again
    from ictus.music.live_beats import LiveBeatTracker
    from ictus.music.onset_stream import OnsetStream
    from ictus.music.synth import synthesise_demo

    tempo = ((0, 100.0), (0.5, 100.0), (0.5001, 70.0), (1, 70.0))
    m = synthesise_demo(duration=40, sr=22050, tempo=tempo, tempo_span=40, random_state=seed)
    stream = OnsetStream(sr=m.sr)
    tracker = LiveBeatTracker(fps=stream.fps, method="pointer")
    for i in range(0, m.y.size, 512):
        tracker.process(stream.process(m.y[i : i + 512]))
    est = np.array([e.time for e in tracker.state.beats])
    scores = live_scores(m.beats.times, est, est)
    assert tracker.state.bpm == pytest.approx(70.0, rel=0.03)
    assert 60.0 / np.median(np.diff(est[est > 30.0])) == pytest.approx(70.0, rel=0.03)
    assert scores["lock_changes"] and scores["lock_changes"][0] is not None


@pytest.mark.parametrize("method", ["score", "pointer"])
@pytest.mark.parametrize(("a", "b"), [(60.0, 100.0), (100.0, 70.0)])
def test_the_streamed_hand_is_not_much_jerkier_than_the_gesture_at_its_fastest_tempo(method, a, b):
    # a prediction corrected late and far (the pointer fixing a beat much earlier than its first guess, the
    # bar phase's skipped goal point) used to make single strokes of 70 000 (score, 100→70) and 480 000 m/s³
    # (pointer, 60→100) here: the time map's corrections are now bounded, so the hand's jerk stays within a
    # multiple of what the gesture itself has when played at the fastest tempo of the piece (jerk scales with
    # the cube of the time stretch)
    g = make_gesture()
    phase = np.arange(0.0, g.period, 1e-3)
    own = np.linalg.norm(np.diff(g.position(phase), 3, axis=0), axis=1).max() / 1e-9
    stretch = (g.period / g.meter) / (60.0 / max(a, b))  # gesture time per music time at the fastest tempo
    y, _ = _subito_clicks(a, b)
    c = LiveConductor(g, sr=SR, rate=100.0, method=method)
    for i in range(0, y.size, 512):
        c.process(y[i : i + 512])
    c.finish()
    assert c.stats.jerk_peak < 150 * own * stretch**3
