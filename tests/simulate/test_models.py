import numpy as np
import pytest

from ictus.errors import ParameterError
from ictus.simulate import MODELS, get_model

PHASE = np.linspace(0, 1, 400, endpoint=False)


@pytest.mark.parametrize("number", sorted(MODELS))
def test_model_is_periodic_smooth_and_sized(number):
    m = MODELS[number]
    np.testing.assert_allclose(m.position(np.array([0.0])), m.position(np.array([1.0])), atol=1e-12)
    # analytic derivative matches a central difference
    h = 1e-6
    fd = (m.position(PHASE + h) - m.position(PHASE - h)) / (2 * h)
    np.testing.assert_allclose(m.derivative(PHASE), fd, atol=1e-5)
    p = m.position(PHASE)
    extent = p[:, :2].max(axis=0) - p[:, :2].min(axis=0)
    assert 0.25 <= extent.max() <= 0.5, extent


def test_model_1_is_the_classical_pattern():
    b = get_model(1).beat_points  # beats 1..4
    assert np.argmin(b[:, 1]) == 0  # down to beat 1
    assert np.argmin(b[:, 0]) == 1  # left to beat 2
    assert np.argmax(b[:, 0]) == 2  # right to beat 3
    assert np.argmax(b[:, 1]) == 3  # up to beat 4


def test_models_are_clearly_different():
    curves = {n: m.position(PHASE)[:, :2] for n, m in MODELS.items()}
    for a in curves:
        for b in curves:
            if a < b:
                rms = np.sqrt(np.mean(np.sum((curves[a] - curves[b]) ** 2, axis=1)))
                assert rms > 0.05, (a, b, rms)


@pytest.mark.parametrize("bad", [0, 6, 2.5, "1", True])
def test_unknown_model_is_a_parameter_error(bad):
    with pytest.raises(ParameterError, match="model must be one of"):
        get_model(bad)
