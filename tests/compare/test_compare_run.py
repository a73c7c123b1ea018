"""The simulated benchmark: scoring, aggregation and a tiny end-to-end run."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ictus import metrics
from ictus.compare.run import (
    METHODS,
    aggregate,
    check_methods,
    run_benchmark,
    score_trajectory,
    to_json,
)
from ictus.errors import ParameterError


def test_score_of_the_truth_itself_is_perfect():
    t = np.arange(200) / 100
    truth = np.column_stack([np.sin(np.pi * t), np.cos(2 * np.pi * t)])
    s = score_trajectory(truth, truth, period=2.0, goal_times=np.arange(4) * 0.5, smooth_truth=True)
    assert s["shape_rmse"] == s["tw_rmse"] == s["goal_point_error"] == 0.0
    assert s["area"] == pytest.approx(0.0, abs=1e-12)
    assert s["extrema_amplitude_ratio"] == pytest.approx(1.0)
    assert s["extrema_timing_ms"] == 0.0
    assert set(s) == set(metrics.METRICS) - {"fit_seconds"}


def test_score_without_extrema_or_goals_gives_nan():
    line = np.column_stack([np.linspace(0, 1, 50), np.linspace(0, 2, 50)])
    s = score_trajectory(line, line, period=1.0, goal_times=None, periodic=False, smooth_truth=True)
    assert np.isnan(s["goal_point_error"]) and np.isnan(s["extrema_amplitude_ratio"])
    # a straight line at constant speed has no jerk to compare with
    exact = np.column_stack([np.arange(50.0), 2 * np.arange(50.0)])
    assert np.isnan(
        score_trajectory(exact, exact, period=1.0, goal_times=None, periodic=False, smooth_truth=True)[
            "jerk_rel_error"
        ]
    )


def test_jerk_relative_to_the_truth_only_for_a_noise_free_truth():
    t = np.arange(200) / 100
    truth = np.column_stack([np.sin(np.pi * t), np.cos(2 * np.pi * t)])
    s = score_trajectory(1.5 * truth, truth, period=2.0, goal_times=None, smooth_truth=True)
    assert s["jerk_rel_error"] == pytest.approx(1.25)  # 1.5² − 1: mean squared jerk scales with the square
    assert s["jerk_peak_rel_error"] == pytest.approx(0.5)  # the peak scales linearly
    assert s["jerk_ms"] == pytest.approx(
        2.25 * score_trajectory(truth, truth, period=2.0, goal_times=None, smooth_truth=True)["jerk_ms"]
    )
    real = score_trajectory(1.5 * truth, truth, period=2.0, goal_times=None, smooth_truth=False)
    assert np.isnan(real["jerk_rel_error"]) and real["jerk_ms"] == s["jerk_ms"]
    assert np.isnan(real["jerk_peak_rel_error"]) and real["jerk_peak"] == s["jerk_peak"]


def test_aggregate_mean_std_n_and_nan():
    records = [
        {"model": 1, "method": "mean", "metric": "area", "value": v} for v in (1.0, 2.0, 3.0, float("nan"))
    ]
    (row,) = aggregate(records)
    assert row == {"model": 1, "method": "mean", "metric": "area", "mean": 2.0, "std": 1.0, "n": 3}


def test_check_methods_orders_and_rejects():
    assert check_methods(["mean", "gmr"]) == ["keypoint", "gmr", "mean"]
    with pytest.raises(ParameterError, match="unknown methods"):
        check_methods(["spline"])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"models": [8]}, "models"), ({"seeds": 0}, "seeds"), ({"subjects": []}, "subjects")],
)
def test_bad_benchmark_parameters(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        run_benchmark(**kwargs)


def test_tiny_benchmark_has_every_method_and_metric():
    result = run_benchmark(models=[1], seeds=1, n_bars=10, methods=[*METHODS, "keypoint_retimed"])
    doc = to_json(result)
    json.dumps(doc, allow_nan=False)  # the report is strict JSON
    got = {(r["method"], r["metric"]) for r in doc["results"]}
    assert got == {(m, k) for m in [*METHODS, "keypoint_retimed"] for k in metrics.METRICS}
    assert all(r["n"] == 1 and r["model"] == 1 for r in doc["results"])
    assert {r["metric"] for r in doc["reference"]} == {"jerk_ms", "jerk_peak"}
    assert doc["machine"]["cpu_count"] >= 1
    assert doc["config"]["models"] == [1] and doc["config"]["seeds"] == 1
    assert set(result.examples[1].gestures) == {*METHODS, "keypoint_retimed"}
    # every method learns something close to the truth: a few millimetres after alignment
    tw = {r["method"]: r["mean"] for r in doc["results"] if r["metric"] == "tw_rmse"}
    assert max(tw.values()) < 0.02


def test_thread_limit_rejects_nonsense():
    from ictus.compare.run import thread_limit

    with thread_limit(None), thread_limit(1):
        pass
    with pytest.raises(ParameterError, match="threads"):
        thread_limit(0)
