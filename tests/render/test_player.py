"""The web player's files: the performance JSON schema, the folder written, and what is refused (no browser)."""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path

import numpy as np
import pytest
from _player_data import DURATION, accelerating_beats, conduct, four_beat_gesture, write_wav

from ictus.cli.main import main
from ictus.errors import DataError, FormatError, ParameterError
from ictus.render.player import (
    SCHEMA,
    SCHEMA_VERSION,
    performance_json,
    read_performance,
    validate_performance,
    write_player,
)


@pytest.fixture(scope="module")
def gesture():
    return four_beat_gesture()


@pytest.fixture(scope="module")
def trajectory(gesture):
    return conduct(gesture, accelerating_beats())


@pytest.fixture(scope="module")
def doc(trajectory, gesture):
    return performance_json(trajectory, model="model 1", gesture=gesture)


@pytest.fixture
def wav(tmp_path):
    return write_wav(tmp_path / "song.wav", accelerating_beats(), duration=1.0)


def _js_payload(text: str) -> dict:
    m = re.fullmatch(r"\(window\.ICTUS_DATA = window\.ICTUS_DATA \|\| \[\]\)\.push\((.*)\);\n", text, re.S)
    assert m, text[:80]
    return json.loads(m.group(1))


# -- the document ---------------------------------------------------------------------------------------------
def test_performance_json_schema(doc, trajectory):
    assert doc["schema"] == SCHEMA and doc["version"] == SCHEMA_VERSION == 1
    assert doc["model"] == "model 1" and doc["rate"] == 100.0
    n = len(doc["t"])
    assert n == trajectory.t.size
    assert np.array(doc["position"]).shape == (n, 2) == np.array(doc["velocity"]).shape
    np.testing.assert_allclose(doc["position"], trajectory.position, atol=1e-6)
    np.testing.assert_allclose(doc["beats"]["t"], trajectory.beats.times, atol=1e-6)
    assert doc["beats"]["beat_in_bar"] == trajectory.beats.beat_in_bar.tolist()
    assert doc["beats"]["meter"] == 4
    assert len(doc["tempo"]["t"]) == len(doc["tempo"]["bpm"]) == trajectory.beats.n_beats - 1
    assert doc["duration"] == pytest.approx(trajectory.t[-1])
    assert doc["units"]["position"] == "m" and doc["loudness"]["unit"] == "gain"
    json.dumps(doc, allow_nan=False)  # strictly JSON
    assert validate_performance(doc) is doc


def test_loudness_defaults_to_the_gain_at_20_hz(doc, trajectory):
    lt, lv = np.array(doc["loudness"]["t"]), np.array(doc["loudness"]["value"])
    np.testing.assert_allclose(np.diff(lt), 0.05, atol=1e-6)
    np.testing.assert_allclose(lv, np.interp(lt, trajectory.t, trajectory.gain), atol=1e-6)


def test_outline_is_one_closed_bar_with_the_goal_points(doc, gesture):
    outline = np.array(doc["outline"])
    np.testing.assert_allclose(outline[0], outline[-1], atol=1e-6)  # periodic: closed loop
    np.testing.assert_allclose(doc["goal_points"], gesture.position(gesture.goal_times), atol=1e-6)
    assert len(doc["goal_points"]) == gesture.meter


def test_resampling_a_robot_rate_trajectory_to_100_hz(gesture):
    fast = conduct(gesture, accelerating_beats(), rate=1000.0)
    doc = performance_json(fast, model="fast", gesture=gesture, rate=100.0)
    t = np.array(doc["t"])
    np.testing.assert_allclose(np.diff(t), 0.01, atol=1e-6)
    assert t.size == pytest.approx(DURATION * 100, abs=1)
    np.testing.assert_allclose(
        np.array(doc["position"])[:, 0], np.interp(t, fast.t, fast.position[:, 0]), atol=2e-6
    )
    kept = performance_json(fast, model="fast", rate=None)
    assert kept["rate"] == 1000.0 and len(kept["t"]) == fast.t.size


def test_explicit_outline_and_loudness(trajectory):
    doc = performance_json(
        trajectory,
        model="m",
        outline=[[0, 0], [1, 0], [1, 1]],
        loudness=([0.0, 1.0, 2.0], [-20.0, -10.0, -15.0]),
        loudness_unit="dB",
        duration=8.0,
        metadata={"n": np.int64(3)},
    )
    assert doc["outline"] == [[0, 0], [1, 0], [1, 1]] and doc["goal_points"] == []
    assert doc["loudness"] == {"t": [0.0, 1.0, 2.0], "value": [-20.0, -10.0, -15.0], "unit": "dB"}
    assert doc["duration"] == 8.0 and doc["metadata"] == {"n": 3}


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"trajectory": "not a trajectory"}, ParameterError, "must be an ictus.music.types.Trajectory"),
        ({"model": "  "}, ParameterError, "model must be a non-empty name"),
        ({"rate": 0}, ParameterError, "rate must be a positive"),
        ({"duration": -1.0}, ParameterError, "duration must be a positive"),
        ({"outline": [[0.0, 0.0]]}, DataError, r"outline must have shape"),
        ({"outline": [[0.0, np.nan], [1, 1]]}, DataError, "outline contains 1 NaN"),
        ({"gesture": "g.json"}, ParameterError, "gesture must be a GeneralisedGesture"),
        ({"loudness": [1, 2, 3]}, ParameterError, r"loudness must be a \(times, values\) pair"),
        ({"loudness": ([0, 1], [1.0])}, DataError, "loudness values must have length 2"),
        ({"metadata": {"f": object()}}, ParameterError, "metadata must be JSON-serialisable"),
    ],
)
def test_performance_json_refuses_bad_input(trajectory, kwargs, error, match):
    args = {"trajectory": trajectory, "model": "m", **kwargs}
    with pytest.raises(error, match=match):
        performance_json(args.pop("trajectory"), **args)


def _mutate(doc, path, value):
    out = copy.deepcopy(doc)
    target = out
    for key in path[:-1]:
        target = target[key]
    if value is _DELETE:
        del target[path[-1]]
    else:
        target[path[-1]] = value
    return out


_DELETE = object()


@pytest.mark.parametrize(
    ("path", "value", "match"),
    [
        (("schema",), "ictus.gesture", "not an ictus performance"),
        (("version",), 2, "newer than this ictus"),
        (("version",), "1", "invalid schema version"),
        (("outline",), _DELETE, "missing field"),
        (("model",), "", "model must be a non-empty string"),
        (("t",), [0.0], r"position must have length 1|need at least 2"),
        (("position",), [[0.0, 0.0]], "position must have length"),
        (("velocity",), [[0.0, float("nan")]] * 700, "velocity contains"),
        (("rate",), 0, "rate and duration must be positive"),
        (("beats", "t"), [1.0, 0.5], "beats.t must be strictly increasing"),
        (("beats", "beat_in_bar"), [1], "beats.beat_in_bar must be"),
        (("tempo", "bpm"), [1.0], "tempo.bpm must have length"),
        (("loudness", "t"), "x", "loudness.t must be numeric"),
        (("beats",), [], "malformed field"),
        (("patterns",), {}, "patterns must be a list"),
        (("patterns",), [{"start_s": 0.0}], "needs a time_signature"),
        (
            ("patterns",),
            [{"start_s": 0.0, "time_signature": "3/4", "outline": [[0.0]]}],
            "outline must be finite",
        ),
    ],
)
def test_validate_refuses_bad_documents(doc, path, value, match):
    with pytest.raises(FormatError, match=match):
        validate_performance(_mutate(doc, path, value))


def test_patterns_per_meter_section(trajectory):
    square = np.array([[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1], [-0.1, -0.1]])
    sections = [
        {
            "start_s": 0.0,
            "time_signature": "4/4",
            "model": "built-in 4/4",
            "outline": square,
            "goal_points": square[:4],
        },
        {"start_s": 3.0, "time_signature": "3/4", "model": "built-in 3/4"},
    ]
    doc = validate_performance(performance_json(trajectory, model="m", patterns=sections))
    assert [p["time_signature"] for p in doc["patterns"]] == ["4/4", "3/4"]
    assert np.array(doc["patterns"][0]["goal_points"]).shape == (4, 2) and "outline" not in doc["patterns"][1]
    assert performance_json(trajectory, model="m")["patterns"] == []  # none known: none listed
    with pytest.raises(ParameterError, match="pattern 1 must be a mapping"):
        performance_json(trajectory, model="m", patterns=[{"time_signature": "3/4"}])
    with pytest.raises(DataError, match="pattern 1 outline must have shape"):
        performance_json(trajectory, model="m", patterns=[{**sections[0], "outline": [[1.0], [2.0]]}])


# -- the folder ------------------------------------------------------------------------------------------------
def test_write_player_writes_a_complete_folder(tmp_path, doc, wav, trajectory, gesture):
    second = performance_json(trajectory, model="Model 2 (mirror)", gesture=four_beat_gesture(mirror=True))
    out = tmp_path / "player"
    index = write_player(out, [doc, second], audio_path=wav, title="Song <b>&</b>")
    assert index == out / "index.html"
    names = sorted(p.name for p in out.iterdir())
    assert names == [
        "audio.wav",
        "index.html",
        "player.css",
        "player.js",
        "trajectory-model-1.js",
        "trajectory-model-1.json",
        "trajectory-model-2-mirror.js",
        "trajectory-model-2-mirror.json",
    ]  # and no temporary files left behind
    page = index.read_text(encoding="utf-8")
    assert "<title>Song &lt;b&gt;&amp;&lt;/b&gt;</title>" in page
    assert page.index('src="trajectory-model-1.js"') < page.index('src="trajectory-model-2-mirror.js"')
    assert page.index('src="trajectory-model-2-mirror.js"') < page.index('src="player.js"')
    assert 'src="audio.wav"' in page and "{{" not in page
    assert not re.search(r"(src|href)=\"(https?:)?//", page)  # nothing from the network
    assert (out / "audio.wav").read_bytes() == wav.read_bytes()
    assert read_performance(out / "trajectory-model-1.json") == json.loads(json.dumps(doc))
    assert _js_payload((out / "trajectory-model-2-mirror.js").read_text(encoding="utf-8"))["model"] == (
        "Model 2 (mirror)"
    )
    assert all((p.stat().st_mode & 0o777) == 0o644 for p in out.iterdir())


def test_trajectories_and_result_objects_are_accepted(tmp_path, trajectory, gesture, wav):
    class Result:  # the shape of what ictus.conduct.conduct() returns
        def __init__(self, trajectory, gesture):
            self.trajectory, self.gesture = trajectory, gesture

    write_player(tmp_path, [trajectory, Result(trajectory, gesture)], audio_path=wav)
    first = read_performance(tmp_path / "trajectory-model-1.json")
    second = read_performance(tmp_path / "trajectory-model-2.json")
    assert first["outline"] == [] and len(second["outline"]) > 100


def test_a_conduct_performance_brings_its_outline_and_loudness_in_db(tmp_path, trajectory, gesture, wav):
    class Loudness:
        t = np.arange(0, 7, 0.01)  # 100 Hz, thinned to 20 Hz in the document
        db = -10 + 5 * np.sin(t)

    class Performance:  # the attributes of ictus.conduct.Performance the player uses
        model, duration, loudness = "model 3", 7.5, Loudness()

        def __init__(self):
            self.trajectory, self.gesture = trajectory, gesture

        def outline(self):
            return 0.9 * gesture.position(np.arange(240) * gesture.period / 240)

        def goal_points(self):
            return 0.9 * gesture.position(gesture.goal_times)

    write_player(tmp_path, Performance(), audio_path=wav)
    doc = read_performance(tmp_path / "trajectory-model-3.json")
    assert doc["model"] == "model 3" and doc["duration"] == 7.5
    outline = np.array(doc["outline"])
    assert outline.shape == (241, 2)
    np.testing.assert_allclose(outline[-1], outline[0])  # the loop was closed
    np.testing.assert_allclose(doc["goal_points"], 0.9 * gesture.position(gesture.goal_times), atol=1e-6)
    assert doc["loudness"]["unit"] == "dB"
    np.testing.assert_allclose(np.diff(doc["loudness"]["t"]), 0.05, atol=1e-6)
    np.testing.assert_allclose(doc["loudness"]["value"], -10 + 5 * np.sin(doc["loudness"]["t"]), atol=1e-6)


def test_script_data_cannot_close_the_script_element(tmp_path, trajectory, wav):
    write_player(tmp_path, performance_json(trajectory, model="</script><script>alert(1)"), audio_path=wav)
    (js,) = tmp_path.glob("trajectory-*.js")
    text = js.read_text(encoding="utf-8")
    assert "</script>" not in text
    assert _js_payload(text)["model"] == "</script><script>alert(1)"


def test_audio_already_in_the_folder_is_used_in_place(tmp_path, doc):
    wav = write_wav(tmp_path / "audio.wav", accelerating_beats(), duration=1.0)
    before = wav.read_bytes()
    write_player(tmp_path, [doc], audio_path=wav)
    assert wav.read_bytes() == before
    assert 'src="audio.wav"' in (tmp_path / "index.html").read_text(encoding="utf-8")


@pytest.mark.parametrize(
    ("case", "error", "match"),
    [
        ("missing audio", DataError, "does not exist"),
        ("text audio", ParameterError, r"browsers cannot play \.txt"),
        ("no performance", ParameterError, "non-empty list"),
        ("duplicate", ParameterError, r"duplicates \['model 1'\]"),
        ("bad document", FormatError, "performance 2: not an ictus performance"),
        ("bad object", ParameterError, "performance 1 is a int"),
    ],
)
def test_write_player_refuses_and_writes_nothing(tmp_path, doc, wav, case, error, match):
    audio, perfs = wav, [doc]
    if case == "missing audio":
        audio = tmp_path / "nope.wav"
    elif case == "text audio":
        audio = tmp_path / "notes.txt"
        audio.write_text("la la", encoding="utf-8")
    elif case == "no performance":
        perfs = []
    elif case == "duplicate":
        perfs = [doc, doc]
    elif case == "bad document":
        perfs = [doc, {"schema": "other"}]
    elif case == "bad object":
        perfs = [3]
    out = tmp_path / "player"
    with pytest.raises(error, match=match):
        write_player(out, perfs, audio_path=audio)
    assert not out.exists()


def test_a_failure_mid_write_leaves_no_page_and_no_temporary_file(tmp_path, doc, wav, monkeypatch):
    import ictus.render.player as player

    def broken_copy(src, dst):
        Path(dst).write_bytes(b"partial")
        raise OSError("disk full")

    monkeypatch.setattr(player.shutil, "copyfile", broken_copy)
    out = tmp_path / "player"
    with pytest.raises(OSError, match="disk full"):
        write_player(out, [doc], audio_path=wav)
    names = {p.name for p in out.iterdir()}
    assert "index.html" not in names and "audio.wav" not in names
    assert not [n for n in names if n.startswith(".")]


def test_read_performance_refuses_non_json(tmp_path):
    bad = tmp_path / "t.json"
    bad.write_text("{nope", encoding="utf-8")
    with pytest.raises(FormatError, match="not valid JSON"):
        read_performance(bad)
    with pytest.raises(FormatError, match="no such file"):
        read_performance(tmp_path / "missing.json")


# -- ictus serve (argument errors; the server itself is in test_serve.py) ------------------------------------------
@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["serve", "{tmp}/missing"], "is not a folder"),
        (["serve", "{tmp}", "--port", "70000"], "port must be an integer in 0..65535"),
    ],
)
def test_serve_command_refuses_bad_arguments(tmp_path, capsys, argv, match):
    code = main([a.format(tmp=tmp_path) for a in argv])
    assert code == 2
    assert re.search(match, capsys.readouterr().err)
