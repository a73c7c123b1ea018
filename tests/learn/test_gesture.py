import dataclasses
import json

import numpy as np
import pytest
from scipy.interpolate import splrep

from ictus.errors import DataError, FormatError
from ictus.learn.gesture import GeneralisedGesture


def _gesture(**changes):
    t = np.arange(200) / 100.0
    ys = [
        np.sin(2 * np.pi * t / 2),
        np.cos(4 * np.pi * t / 2),
        np.cos(2 * np.pi * t / 2),
        -np.sin(4 * np.pi * t / 2),
    ]
    knots = np.linspace(0.1, 1.9, 12)
    fits = [splrep(np.r_[t, 2.0], np.r_[y, y[0]], t=knots, k=3, per=True) for y in ys]
    full = fits[0][0]
    coefs = np.column_stack([f[1][: full.size - 4] for f in fits])
    fields = {"knots": full, "coefs": coefs, "period": 2.0, "keypoint_times": knots}
    fields.update(changes)
    return GeneralisedGesture(**fields)


def test_periodic_evaluation_and_goal_times():
    g = _gesture()
    t = np.linspace(0, 2, 17)
    np.testing.assert_allclose(g.evaluate(t + 2.0), g.evaluate(t), atol=1e-12)
    np.testing.assert_allclose(g.evaluate(0.0), g.evaluate(2.0), atol=1e-12)
    np.testing.assert_allclose(g.goal_times, [0, 0.5, 1, 1.5])
    assert g.position(t).shape == (17, 2)
    np.testing.assert_allclose(g.velocity(t), g.evaluate(t)[:, 2:])  # the one default: the fitted channels
    derivative = _gesture(velocity_source="derivative")
    np.testing.assert_allclose(derivative.velocity(t), g.evaluate(t, nu=1)[:, :2])
    ts, values = g.sample(rate=100)
    assert ts.shape == (200,) and values.shape == (200, 4)


def test_json_round_trip(tmp_path):
    g = _gesture(metadata={"model": 1})
    back = GeneralisedGesture.load(g.save(tmp_path / "g.json"))
    t = np.linspace(-3, 5, 101)
    np.testing.assert_array_equal(back.evaluate(t), g.evaluate(t))
    assert back.metadata == {"model": 1}


@pytest.mark.parametrize(
    ("mutate", "match"),
    [
        (lambda d: d["gesture"]["coefs"][0].__setitem__(0, 1.5), "checksum"),
        (lambda d: d.__setitem__("version", 7), "newer"),
        (lambda d: d.__setitem__("schema", "other"), "not an ictus gesture"),
        (lambda d: d.pop("gesture"), "missing 'gesture'"),
    ],
)
def test_json_rejects_tampering(tmp_path, mutate, match):
    path = _gesture().save(tmp_path / "g.json")
    doc = json.loads(path.read_text())
    mutate(doc)
    path.write_text(json.dumps(doc))
    with pytest.raises(FormatError, match=match):
        GeneralisedGesture.load(path)


def test_json_rejects_non_json(tmp_path):
    path = tmp_path / "g.json"
    path.write_text("{ not json")
    with pytest.raises(FormatError, match="not valid JSON"):
        GeneralisedGesture.load(path)


def _tampered(tmp_path, change):
    """A saved gesture edited by ``change(payload)`` with its checksum recomputed, as a determined user would."""
    from ictus.learn.gesture import _checksum

    doc = _gesture().to_dict()
    change(doc["gesture"])
    doc["checksum"] = _checksum(doc["gesture"])
    path = tmp_path / "g.json"
    path.write_text(json.dumps(doc))
    return path


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda p: p.update(keypoint_times=[0.5, 3.0]), "keypoint_times must lie within the bar"),
        (lambda p: p.update(keypoint_times=[-1.0, 0.5]), "keypoint_times must lie within the bar"),
        (lambda p: p.update(periodic=None), "'periodic' must be true or false"),
        (lambda p: p.update(knots=[0.0] * len(p["knots"])), "knots must span a non-empty interval"),
        (lambda p: p.update(meter=2**62), "meter must be at most 16"),
        (lambda p: p.update(meter=True), "'meter' must be an integer"),
        (lambda p: p.update(period="2"), "'period' must be a number"),
        (lambda p: p.update(coefs=[[1, "a"]]), "'coefs' must be a list of rows"),
        (lambda p: p.update(period=3.0), "spline must cover one bar"),
        (lambda p: p.update(degree=40), "degree must be at most 5"),
        (lambda p: p.update(extra=1), "unknown gesture field"),
        (lambda p: p.pop("knots"), "'knots' is missing"),
    ],
)
def test_content_is_validated_on_load_not_only_the_checksum(tmp_path, change, match):
    with pytest.raises(FormatError, match=match):
        GeneralisedGesture.load(_tampered(tmp_path, change))


def test_a_meter_that_disagrees_with_the_file_is_refused_on_load(tmp_path):
    # "meter 3 with 10 key points": a learned 4/4 gesture relabelled meter 3 put its goal points k·T/3 off its
    # strokes; the file's own record of its beats (simulator model, time signature) must agree with the meter
    from ictus.conduct.builtin import builtin_gesture
    from ictus.learn.gesture import _checksum

    four = builtin_gesture("4/4")
    assert four.keypoint_times.size == 10
    cases = [
        ({"meter": 3}, r"meter 3 disagrees with its time signature 4/4: 4 beats per bar"),
        ({"meter": 3, "metadata": {"model": 1, "model_name": "classical"}}, r"simulator model 1 \(4/4-1\)"),
        ({"metadata": {"time_signature": "3/4"}}, r"meter 4 disagrees with its time signature 3/4"),
        ({"metadata": {"time_signature": "5/4"}}, "is not a time signature"),
        ({"metadata": {"goal_points": "nowhere"}}, "goal_points must be 'beats' or 'extrema'"),
        (
            {"metadata": {"goal_points": "extrema", "extremum_lead_s": 0.9}},
            "extremum_lead_s must be a time from 0",
        ),
        # the issue's `keypoint_times: []` on a learned gesture (11 states: 10 key points)
        (
            {"keypoint_times": [], "metadata": {"n_states": 11}},
            "0 key points, but the gesture was learned with 11",
        ),
        ({"metadata": {"n_states": 4}}, "10 key points, but the gesture was learned with 4 HMM states"),
    ]
    for change, match in cases:
        doc = four.to_dict()
        meta = change.pop("metadata", None)
        if meta is not None:
            doc["gesture"]["metadata"] = {"method": "x", **meta}
        doc["gesture"].update(change)
        doc["checksum"] = _checksum(doc["gesture"])
        path = tmp_path / "edited.json"
        path.write_text(json.dumps(doc))
        with pytest.raises(DataError, match=f"^{path}: .*{match}"):
            GeneralisedGesture.load(path)
    # the model alone (no model_name of that simulator model) is no claim: a user's own metadata stays free
    doc = four.to_dict()
    doc["gesture"].update(meter=3, metadata={"model": 1})
    doc["checksum"] = _checksum(doc["gesture"])
    path.write_text(json.dumps(doc))
    assert GeneralisedGesture.load(path).meter == 3
    with pytest.raises(DataError, match="the gesture: meter 3 disagrees with its time signature 4/4"):
        dataclasses.replace(four, meter=3)  # the constructor checks too, so ictus never writes such a file


@pytest.mark.parametrize("text", ['{"a": NaN}', '{"a": Infinity}', '{"a": -Infinity}', '{"a": 1e400}'])
def test_non_finite_json_numbers_are_refused_before_the_checksum(tmp_path, text):
    path = tmp_path / "g.json"
    path.write_text(text)
    with pytest.raises(FormatError, match="not valid JSON"):
        GeneralisedGesture.load(path)
