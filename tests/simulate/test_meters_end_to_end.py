"""3/4 and 2/4 through the whole pipeline: simulate → preprocess → learn → conduct to synthesised music."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.mark.parametrize("meter", [3, 2])
def test_other_meter_goal_points_land_on_the_beats(meter, tmp_path):
    sf = pytest.importorskip("soundfile")
    from ictus.conduct import conduct
    from ictus.conduct.adapt import pattern_centre
    from ictus.learn.generaliser import KeypointGeneraliser
    from ictus.music.synth import synthesise_demo
    from ictus.preprocess import preprocess
    from ictus.simulate import simulate

    rec = simulate(meter=meter, n_bars=16, random_state=0).recording
    assert rec.meter == meter
    gestures = preprocess(rec)
    assert gestures.meter == meter and gestures.shape == (14, 200, 4)
    gesture = KeypointGeneraliser().fit(gestures).gesture_
    assert gesture.meter == meter
    np.testing.assert_allclose(gesture.goal_times, np.arange(meter) * gesture.period / meter)
    np.testing.assert_allclose(gesture.period, meter * 0.5)  # 120 BPM

    demo = synthesise_demo(duration=20, meter=meter)
    wav = tmp_path / f"demo{meter}.wav"
    sf.write(wav, demo.y, demo.sr)
    perf = conduct(wav, gesture, meter=meter, rate=1000.0)
    assert perf.beats.meter == meter
    # the tracked beats are the true ones, with the right bar phase
    assert perf.beats.n_beats == demo.beats.n_beats
    np.testing.assert_allclose(perf.beats.times, demo.beats.times, atol=0.01)
    np.testing.assert_array_equal(perf.beats.beat_in_bar, demo.beats.beat_in_bar)
    # at every beat the hand is at its (gain-scaled) goal point: closest approach within 1 ms of the beat
    traj, centre = perf.trajectory, pattern_centre(gesture)
    goals = gesture.position(gesture.goal_times)
    for bt, b in zip(perf.beats.times, perf.beats.beat_in_bar, strict=True):
        near = np.abs(traj.t - bt) < 0.05
        goal = centre + np.interp(bt, traj.t, traj.gain) * (goals[b - 1] - centre)
        d = np.linalg.norm(traj.position[near] - goal, axis=1)
        assert abs(traj.t[near][np.argmin(d)] - bt) < 1e-3
    assert np.nanmax(perf.goal_error) < 1e-4  # metres
