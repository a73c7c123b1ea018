"""Conducting with the gesture of each meter: chosen by the detected meter, switched at the bar line smoothly."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.conduct.builtin import builtin_gesture
from ictus.conduct.meters import conduct_sections, gestures_by_meter, pattern_sections
from ictus.music.types import Beats


def _two_meter_beats():
    t = np.concatenate([0.5 + 0.5 * np.arange(16), 8.5 + 0.6 * np.arange(12)])  # 4 bars of 4, 4 bars of 3
    bib = np.concatenate([np.arange(16) % 4 + 1, np.arange(12) % 3 + 1]).astype(np.int64)
    return Beats(times=t, beat_in_bar=bib, meter=4, metadata={"meter_sections": [(0.0, "4/4"), (8.5, "3/4")]})


def test_switch_at_the_bar_line_without_a_jump():
    beats = _two_meter_beats()
    gestures = gestures_by_meter(None)
    traj, sections = conduct_sections(
        gestures, beats, rate=1000.0, timing="smooth", gain=None, gain_limits=(0.6, 1.0), t_end=16.0
    )  # smooth (C¹) timing: linear timing has velocity steps wherever the tempo changes, switch or not
    assert [(s.start, s.time_signature) for s in sections] == [(0, "4/4"), (16, "3/4")]
    # the goal points are met on both sides of the switch
    for i, label in ((15, "4/4"), (16, "3/4"), (20, "3/4")):
        g = gestures[label]
        k = int(np.argmin(np.abs(traj.t - beats.times[i])))
        goal = g.position(np.array([(beats.beat_in_bar[i] - 1) * g.period / g.meter]))[0]
        assert np.linalg.norm(traj.position[k] - goal) < 2e-3
    # no jump in position or velocity: sample-to-sample steps at the switch are like those elsewhere
    dp = np.linalg.norm(np.diff(traj.position, axis=0), axis=1)
    dv = np.linalg.norm(np.diff(traj.velocity, axis=0), axis=1)
    zone = (traj.t[1:] > 7.9) & (traj.t[1:] < 8.6)
    assert dp[zone].max() < 1.5 * dp[~zone].max() and dv[zone].max() < 1.5 * dv[~zone].max()
    # the blend's velocity keeps to the position's derivative as well as the patterns' own (fitted) velocities do
    num = np.gradient(traj.position, traj.t, axis=0)
    err = np.linalg.norm(num - traj.velocity, axis=1)
    blend = (traj.t > 8.0) & (traj.t < 8.5)
    inside = (traj.t > 1.0) & (traj.t < 15.0)
    assert err[blend].max() <= 1.2 * err[inside & ~blend].max()
    assert [p["time_signature"] for p in traj.metadata["patterns"]] == ["4/4", "3/4"]


def test_a_section_starts_on_its_first_downbeat():
    beats = _two_meter_beats()
    late = Beats(times=beats.times, beat_in_bar=beats.beat_in_bar, meter=4,
                 metadata={"meter_sections": [(0.0, "4/4"), (7.5, "3/4")]})  # fmt: skip
    assert [s.start for s in pattern_sections(late)] == [0, 16]


def test_gestures_by_meter_from_a_folder_and_duplicates(tmp_path):
    from ictus.errors import ParameterError

    builtin_gesture("3/4").save(tmp_path / "mine.json")
    got = gestures_by_meter(tmp_path)
    assert got["3/4"].metadata["builtin"] == "3/4" and set(got) == {"2/4", "3/4", "4/4", "6/8"}
    with pytest.raises(ParameterError, match="two gestures for 3/4"):
        gestures_by_meter([tmp_path / "mine.json", tmp_path / "mine.json"])
    with pytest.raises(ParameterError, match="holds no gesture"):
        gestures_by_meter(tmp_path / "empty") if (tmp_path / "empty").mkdir() is None else None


@pytest.mark.slow
@pytest.mark.parametrize(("meter", "style"), [("3/4", "percussive"), ("4/4", "piano")])
def test_conduct_without_a_gesture_picks_the_meters_pattern(meter, style, tmp_path):
    import soundfile as sf

    from ictus.cli.main import main
    from ictus.music.beatfile import read_beats
    from ictus.music.styles import synthesise_style

    music = synthesise_style(style=style, meter=meter, tempo=100.0, duration=20.0, random_state=3)
    wav = tmp_path / "song.wav"
    sf.write(wav, music.y, music.sr)
    assert main(["conduct", str(wav), "--out", str(tmp_path / "out"), "--no-video"]) == 0
    beats = read_beats(tmp_path / "out" / "beats.txt")
    n = int(meter[0])
    assert sorted(set(beats.beat_in_bar.tolist())) == list(range(1, n + 1))
    import json

    patterns = json.loads((tmp_path / "out" / "targets.json").read_text())["metadata"]["patterns"]
    assert patterns == [{"start_s": 0.0, "time_signature": meter, "model": f"built-in {meter}"}]
