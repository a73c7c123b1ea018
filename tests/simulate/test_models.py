import numpy as np
import pytest

from ictus.errors import ParameterError
from ictus.simulate import MODELS, get_model
from ictus.simulate.models import ALL_MODELS, model_keys, models_for_meter

PHASE = np.linspace(0, 1, 400, endpoint=False)


@pytest.mark.parametrize("number", sorted(ALL_MODELS))
def test_model_is_periodic_smooth_and_sized(number):
    m = ALL_MODELS[number]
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


def test_3_4_and_2_4_are_the_classical_patterns():
    b = get_model("3/4-1").beat_points  # beats 1..3
    assert get_model(6).meter == 3 and b.shape == (3, 2)
    assert np.argmin(b[:, 1]) == 0  # down to beat 1
    assert np.argmax(b[:, 0]) == 1  # right to beat 2
    assert np.argmax(b[:, 1]) == 2  # up to beat 3
    b = get_model("2/4-1").beat_points
    assert get_model(7).meter == 2 and b.shape == (2, 2)
    assert np.argmin(b[:, 1]) == 0 and np.argmax(b[:, 1]) == 1  # down, up
    assert b[1, 1] - b[0, 1] > 0.3


def test_beat_points_are_extremities_at_k_over_meter():
    for number in (1, 6, 7):
        m = get_model(number)
        for k, axis in enumerate(m.beat_axes):
            if axis != "-":
                c = {"x": 0, "y": 1}[axis]
                near = m.position(k / m.meter + np.linspace(-0.5, 0.5, 101) / (2 * m.meter))[:, c]
                # the beat point is within 3 mm of the extreme value of its coordinate around the beat
                assert min(abs(near[50] - near.max()), abs(near[50] - near.min())) < 0.003, (number, k)


def test_keys_and_meters():
    assert model_keys() == {
        "4/4-1": 1,
        "4/4-2": 2,
        "4/4-3": 3,
        "4/4-4": 4,
        "4/4-5": 5,
        "3/4-1": 6,
        "2/4-1": 7,
        "6/8-1": 8,
    }
    assert models_for_meter(4) == sorted(MODELS) == [1, 2, 3, 4, 5]
    assert models_for_meter(3) == [6] and models_for_meter(2) == [7, 8] and models_for_meter(5) == []
    assert get_model("6/8-1").meter == 2 and get_model(8).label == "6/8"
    assert get_model("4/4-3") is MODELS[3] and get_model(1, meter=4) is MODELS[1]
    with pytest.raises(ParameterError, match=r"model 1 \(4/4-1\) is a 4/4 pattern but meter=3 was asked"):
        get_model(1, meter=3)


def test_models_are_clearly_different():
    curves = {n: m.position(PHASE)[:, :2] for n, m in MODELS.items()}
    for a in curves:
        for b in curves:
            if a < b:
                rms = np.sqrt(np.mean(np.sum((curves[a] - curves[b]) ** 2, axis=1)))
                assert rms > 0.05, (a, b, rms)


@pytest.mark.parametrize("bad", [0, 9, 2.5, "1", "5/4-1", True])
def test_unknown_model_is_a_parameter_error(bad):
    with pytest.raises(ParameterError, match="model must be one of"):
        get_model(bad)
