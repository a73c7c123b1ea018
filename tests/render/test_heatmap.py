"""The gesture heat-map: local features (speed, jerk, deviation) and the figure."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.data import CHANNELS_2D, Gestures
from ictus.errors import DataError, ParameterError
from ictus.render.heatmap import local_feature, plot_heatmap


def _circle(n_cycles=6, n=200, radius=0.2, period=2.0, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / n * period
    w = 2 * np.pi / period  # [rad/s]
    pos = radius * np.stack([np.cos(w * t), np.sin(w * t)], axis=-1)
    vel = radius * w * np.stack([-np.sin(w * t), np.cos(w * t)], axis=-1)
    data = np.repeat(np.concatenate([pos, vel], axis=-1)[None], n_cycles, axis=0)
    data = data + 1e-6 * rng.standard_normal(data.shape)
    return Gestures(
        data=data, t=t, channels=CHANNELS_2D, bars=np.arange(1, n_cycles + 1), bar_duration=period
    )


def _gesture(gestures):
    from scipy.interpolate import splrep

    from ictus.learn.gesture import GeneralisedGesture

    period = gestures.bar_duration
    x = np.r_[gestures.t, period]
    mean = gestures.data.mean(axis=0)
    tcks = [
        splrep(x, np.r_[mean[:, k], mean[0, k]], t=np.linspace(0, period, 12)[1:-1], k=3, per=True)
        for k in range(4)
    ]
    knots = tcks[0][0]
    return GeneralisedGesture(
        knots=knots, coefs=np.stack([c[1][: knots.size - 4] for c in tcks], axis=1), period=period
    )


def test_features_of_a_uniform_circle():
    g = _circle()
    w = np.pi  # [rad/s] for a 2-s period
    np.testing.assert_allclose(local_feature(g, feature="speed"), 0.2 * w, rtol=1e-4)
    jerk = local_feature(g, feature="jerk")
    np.testing.assert_allclose(jerk[:, 2:-2], 0.2 * w**3, rtol=1e-2)  # |d³p/dt³| = r w³ (noise / dt² ~ 0.01)
    deviation = local_feature(g, feature="deviation", gesture=_gesture(g))
    assert deviation.shape == (6, 200) and deviation.max() < 1e-4


def test_deviation_grows_where_a_cycle_departs():
    g = _circle()
    data = np.array(g.data)
    data[2, 50:60, :2] += 0.03
    g2 = g.replace(data=data)
    dev = local_feature(g2, feature="deviation", gesture=_gesture(g))
    assert dev[2, 50:60].min() > 0.029 and np.delete(dev, 2, axis=0).max() < 1e-4


def test_errors():
    g = _circle()
    with pytest.raises(ParameterError, match="feature must be one of speed, jerk, deviation"):
        local_feature(g, feature="colour")
    with pytest.raises(ParameterError, match="needs the generalised gesture"):
        local_feature(g, feature="deviation")
    from ictus.data import CHANNELS_3D

    g3 = Gestures(
        data=np.zeros((3, 10, 6)),
        t=np.arange(10) / 5,
        channels=CHANNELS_3D,
        bars=np.arange(3),
        bar_duration=2.0,
    )
    with pytest.raises(DataError, match="the gesture is 2-D but the cycles are 3-D"):
        local_feature(g3, feature="deviation", gesture=_gesture(g))
    with pytest.raises(DataError, match="the gesture is in 4/4 but the cycles are in 3/4"):
        local_feature(g.replace(meter=3), feature="deviation", gesture=_gesture(g))


@pytest.mark.parametrize("feature", ["speed", "jerk", "deviation"])
def test_figure(tmp_path, feature):
    g = _circle()
    out = tmp_path / f"heat_{feature}.png"
    fig = plot_heatmap(g, feature=feature, gesture=_gesture(g), outlier_bars=[3], out=out)
    assert out.stat().st_size > 10_000 and not list(tmp_path.glob(".heat_*"))
    ax_path, ax_img = fig.axes[:2]
    assert (
        ax_path.get_xlabel() == "lateral position x [m]" and ax_path.get_ylabel() == "vertical position y [m]"
    )
    assert len(ax_path.collections) >= 6  # one coloured line per cycle (+ goal points)
    assert ax_img.images[0].get_array().shape == (6, 200)
    assert (
        fig.axes[-1].get_ylabel().endswith({"speed": "[m/s]", "jerk": "[m/s³]", "deviation": "[m]"}[feature])
    )
    assert fig.get_suptitle().startswith("Gesture heat-map")
