"""The README table generated from a benchmark JSON."""

from __future__ import annotations

import json

import pytest

from ictus.compare.summary import load_json, markdown_table, per_group_table, render_summary
from ictus.errors import FormatError


def doc():
    rows = []
    for model, offset in ((1, 0.0), (2, 0.002)):
        for method, rmse, ratio in (("keypoint", 0.004, 0.99), ("mean", 0.006, 0.90)):
            rows.append(
                {
                    "model": model,
                    "method": method,
                    "metric": "shape_rmse",
                    "mean": rmse + offset,
                    "std": 0.001,
                    "n": 3,
                }
            )
            rows.append(
                {
                    "model": model,
                    "method": method,
                    "metric": "extrema_amplitude_ratio",
                    "mean": ratio,
                    "std": 0.01,
                    "n": 3,
                }
            )
    return {"results": rows, "machine": {"cpu_count": 2}, "config": {"models": [1, 2], "seeds": 3}}


def test_markdown_table_values_units_and_bold():
    table = markdown_table(doc())
    lines = table.splitlines()
    assert lines[0] == "| method | shape RMSE [mm] | extrema amplitude ratio [1 = exact] |"
    assert lines[2] == "| keypoint | **5.00 ± 1.00** | **0.990 ± 0.010** |"
    assert lines[3] == "| mean | 7.00 ± 1.00 | 0.900 ± 0.010 |"


def test_ratio_best_is_closest_to_one():
    d = doc()
    for r in d["results"]:
        if r["metric"] == "extrema_amplitude_ratio" and r["method"] == "keypoint":
            r["mean"] = 1.2
    assert "**0.900" in markdown_table(d)


def test_per_group_table_and_summary():
    table = per_group_table(doc(), "shape_rmse")
    assert table.splitlines()[2] == "| keypoint | **4.00** | **6.00** |"
    text = render_summary(doc())
    assert "models [1, 2]" in text and "Extrema amplitude ratio per model" in text


def test_load_json_errors(tmp_path):
    bad = tmp_path / "b.json"
    bad.write_text("{nope")
    with pytest.raises(FormatError, match="not valid JSON"):
        load_json(bad)
    empty = tmp_path / "e.json"
    empty.write_text(json.dumps({"results": []}))
    with pytest.raises(FormatError, match="no 'results'"):
        markdown_table(load_json(empty))


def test_win_table_marks_best_within_one_sd_and_the_gap():
    from ictus.compare.summary import win_table

    rows = [
        {"model": 1, "method": "keypoint", "metric": "shape_rmse", "mean": 0.004, "std": 0.001, "n": 3},
        {"model": 1, "method": "mean", "metric": "shape_rmse", "mean": 0.0045, "std": 0.001, "n": 3},
        {"model": 2, "method": "keypoint", "metric": "shape_rmse", "mean": 0.0050, "std": 0.0005, "n": 3},
        {"model": 2, "method": "mean", "metric": "shape_rmse", "mean": 0.0046, "std": 0.001, "n": 3},
        {"model": 3, "method": "keypoint", "metric": "shape_rmse", "mean": 0.0060, "std": 0.0005, "n": 3},
        {"model": 3, "method": "mean", "metric": "shape_rmse", "mean": 0.0040, "std": 0.001, "n": 3},
    ]
    text = win_table({"results": rows, "config": {"default_method": "keypoint"}})
    assert text.splitlines()[2] == "| shape RMSE [mm] | best | ≤1 sd | +2.00 (mean) |"


def _jerk_doc():
    """Two models: the truth's jerk, an estimate close to it, and a flattened one with far less jerk."""
    rows, ref = [], []
    for model, (truth_ms, truth_peak) in ((1, (2000.0, 80.0)), (2, (500.0, 40.0))):
        ref += [
            {"model": model, "method": "truth", "metric": "jerk_ms", "mean": truth_ms, "std": 0.0, "n": 3},
            {
                "model": model,
                "method": "truth",
                "metric": "jerk_peak",
                "mean": truth_peak,
                "std": 0.0,
                "n": 3,
            },
        ]
        for method, factor in (("keypoint", 0.95), ("flat", 0.2)):
            values = {
                "jerk_ms": truth_ms * factor**2,
                "jerk_peak": truth_peak * factor,
                "jerk_rel_error": abs(factor**2 - 1),
                "jerk_peak_rel_error": abs(factor - 1),
            }
            rows += [
                {"model": model, "method": method, "metric": k, "mean": v, "std": 0.01 * v, "n": 3}
                for k, v in values.items()
            ]
    return {"results": rows, "reference": ref, "config": {"default_method": "keypoint", "models": [1, 2]}}


def test_a_flattened_trajectory_does_not_win_jerk():
    from ictus.compare.summary import win_table

    d = _jerk_doc()
    wins = win_table(d).splitlines()
    # jerk is judged by the distance to the truth's: the estimate near it wins, the flat one's low jerk does not
    assert wins[2] == "| mean squared jerk vs truth [% off] | best | best |"
    assert wins[3] == "| peak jerk vs truth [% off] | best | best |"
    assert not any(line.startswith(("| mean squared jerk [", "| peak jerk [")) for line in wins)
    table = markdown_table(d)
    flat = next(line for line in table.splitlines() if line.startswith("| flat |"))
    keypoint = next(line for line in table.splitlines() if line.startswith("| keypoint |"))
    # the raw jerk stays reported, bold for no one: the flat row's low value is not "best"
    assert flat.count("**") == 0 and "0.1 ± 0.0" in flat and "12 ± 0" in flat
    assert keypoint.count("**") == 4  # the two "vs truth" cells only
    text = render_summary({**d, "machine": {}})
    assert "Raw jerk per model" in text
    assert "| *truth* | 2.0 | 0.5 |" in text and "| *truth* | 80 | 40 |" in text
