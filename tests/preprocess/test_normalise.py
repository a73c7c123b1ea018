import numpy as np
import pytest

from ictus.errors import ParameterError
from ictus.preprocess.normalise import cycle_mean, detrend_parts, detrend_scale, method_name, normalise


def _drifting(n_cycles=20, n_samples=100):
    """Cycles of a sine whose offset drifts linearly and whose size grows by 50 % over the set."""
    u = np.arange(n_samples) / n_samples
    k = np.arange(n_cycles)[:, None]
    pos_t = (k + u) / n_cycles  # progress through the set, 0..1
    size = 1.0 + 0.5 * pos_t
    x = 0.2 * size * np.sin(2 * np.pi * u) + 0.3 * pos_t
    v = 0.2 * size * 2 * np.pi * np.cos(2 * np.pi * u)
    return np.stack([x, x, v, v], axis=-1)


def test_cycle_mean_makes_every_cycle_zero_mean():
    data = _drifting()
    out = cycle_mean(data)
    np.testing.assert_allclose(out.mean(axis=1), 0, atol=1e-12)
    np.testing.assert_allclose(out - data, -data.mean(axis=1, keepdims=True) * np.ones_like(data))


def test_detrend_scale_removes_drift_and_size_change():
    data = _drifting()
    out = detrend_scale(data)
    inner = out[2:-2]
    np.testing.assert_allclose(inner.mean(axis=1)[:, 0], 0, atol=0.01)  # drift removed
    amp = np.ptp(inner[..., 0], axis=1)
    assert amp.std() / amp.mean() < 0.02  # size equalised (raw: 25 % spread)
    raw_amp = np.ptp(cycle_mean(data)[2:-2, :, 0], axis=1)
    assert raw_amp.std() / raw_amp.mean() > 0.05  # method 2 keeps the size change
    _, gain = detrend_parts(data)
    np.testing.assert_array_equal(gain[..., 0], gain[..., 2])  # same gain for position and its velocity


def test_normalise_dispatch_and_names():
    data = _drifting()
    np.testing.assert_array_equal(normalise(data, "cycle-mean"), cycle_mean(data))
    np.testing.assert_array_equal(normalise(data, "detrend_scale"), detrend_scale(data))
    np.testing.assert_array_equal(normalise(data, "none"), data)
    assert method_name("Detrend-Scale") == "detrend_scale"
    with pytest.raises(ParameterError, match="normalisation must be one of"):
        normalise(data, "zscore")
