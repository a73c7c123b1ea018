"""The LASA handwriting reader and the leave-one-out benchmark."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.io import savemat

from ictus.compare.lasa import lasa_gestures, lasa_names, load_lasa, read_lasa
from ictus.compare.real import real_json, run_real
from ictus.errors import DataError, FormatError


def fake_lasa(path, n_demos=4, n=60, durations=None, noise=0.0):
    rng = np.random.default_rng(0)
    durations = durations or [1.0 + 0.1 * i for i in range(n_demos)]
    demos = np.empty((1, n_demos), dtype=object)
    for i, dur in enumerate(durations):
        t = np.linspace(0, dur, n)
        pos = np.vstack([10 * np.cos(np.pi * t / dur), 10 * np.sin(np.pi * t / dur)])
        pos += noise * rng.standard_normal(pos.shape)
        vel = np.gradient(pos, t, axis=1)
        demos[0, i] = {"pos": pos, "vel": vel, "t": t[None], "dt": t[1]}
    savemat(path, {"demos": demos, "dt": 0.01})
    return path


def test_reads_the_shared_set(shared_data):
    names = lasa_names(shared_data / "lasa_handwriting")
    assert len(names) == 30 and "Angle" in names
    shape = load_lasa("Angle", shared_data / "lasa_handwriting")
    assert shape.n_demos == 7
    assert shape.pos[0].shape == (1000, 2)
    np.testing.assert_allclose(shape.pos[0][-1], [0.0, 0.0], atol=1e-9)  # every demo ends at the origin
    assert np.abs(np.concatenate(shape.pos)).max() < 0.06  # within ±50 "mm"


def test_gestures_are_time_normalised(tmp_path):
    shape = read_lasa(fake_lasa(tmp_path / "Fake.mat"))
    g = lasa_gestures(shape, n_samples=50, demos=[0, 1, 2])
    assert g.shape == (3, 50, 4)
    assert g.t[-1] == pytest.approx(shape.durations[:3].mean())
    assert g.normalisation == "none"
    # velocity on the common axis is the derivative of the common-axis position
    v = np.gradient(g.data[1, :, 0], g.t)
    np.testing.assert_allclose(g.data[1, 5:-5, 2], v[5:-5], rtol=0.02, atol=2e-4)
    np.testing.assert_allclose(g.data[:, 0, :2], 0.010 * np.array([[1.0, 0.0]] * 3), atol=1e-12)  # mm -> m


def test_reader_errors(tmp_path):
    bad = tmp_path / "bad.mat"
    bad.write_bytes(b"not a mat file at all" * 20)
    with pytest.raises(FormatError, match="MATLAB"):
        read_lasa(bad)
    other = tmp_path / "other.mat"
    savemat(other, {"x": np.zeros(3)})
    with pytest.raises(FormatError, match="no 'demos'"):
        read_lasa(other)
    with pytest.raises(FormatError, match="no such file"):
        read_lasa(tmp_path / "missing.mat")
    with pytest.raises(DataError, match="not found"):
        load_lasa("Nope", tmp_path)
    with pytest.raises(DataError, match="at least 3"):
        lasa_gestures(read_lasa(fake_lasa(tmp_path / "F.mat")), demos=[0, 1])


def test_leave_one_out_on_a_fake_shape(tmp_path):
    fake_lasa(tmp_path / "Arc.mat", n_demos=4, n=80, noise=0.05)
    result = run_real(folder=tmp_path, holdout=[0, 3], n_samples=80, methods=["mean", "uniform_spline"])
    doc = real_json(result)
    pooled = {(r["method"], r["metric"]): r for r in doc["results"] if r["shape"] == "all"}
    assert pooled[("keypoint", "tw_rmse")]["n"] == 2
    # a half circle of radius 10 mm, learned from time-scaled copies of itself: sub-millimetre errors
    assert max(pooled[(m, "tw_rmse")]["mean"] for m in ("keypoint", "mean", "uniform_spline")) < 1e-3
    assert doc["config"]["periodic"] is False
