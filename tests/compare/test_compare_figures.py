"""Benchmark figures: Fig. 11 per model and the metric bar chart."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.compare.figures import fig11, metric_bars, write_report, zoom_window
from ictus.compare.run import run_benchmark, to_json


@pytest.fixture(scope="module")
def tiny():
    result = run_benchmark(models=[2], seeds=1, n_bars=8, methods=["mean", "uniform_spline"])
    return result, to_json(result)


def test_zoom_is_on_the_top_left():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    centre, half = zoom_window(square, fraction=0.25)
    np.testing.assert_array_equal(centre, [0.0, 1.0])
    assert half == 0.25


def test_report_files(tiny, tmp_path):
    result, doc = tiny
    paths = write_report(result, doc, tmp_path / "rep")
    names = sorted(p.name for p in paths)
    assert names == ["fig11_model2.png", "metrics.png", "summary.md"]
    for p in paths:
        assert p.stat().st_size > 1000
    assert (tmp_path / "rep" / "fig11_model2.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_single_figures(tiny, tmp_path):
    result, doc = tiny
    assert fig11(result.examples[2], tmp_path / "f.png").is_file()
    assert metric_bars(doc, tmp_path / "m.png", metrics=["shape_rmse", "extrema_amplitude_ratio"]).is_file()
