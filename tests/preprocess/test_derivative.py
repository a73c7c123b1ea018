import numpy as np
import pytest

from ictus.errors import DataError, ParameterError
from ictus.preprocess.derivative import derivative, frequency_response, response_error, window_length

FS = 100.0
T = np.arange(1000) / FS

# the stated tolerance (docs/preprocessing.md): |gain / (2πf) - 1| at 100 Hz, 0.1 s window
TOLERANCE = [(1.0, 0.012), (2.0, 0.047), (3.0, 0.102), (4.0, 0.176), (6.0, 0.364)]


def test_window_is_eleven_samples_at_100_hz():
    assert window_length(0.100, 100.0) == 11
    assert window_length(0.100, 120.0) == 13


@pytest.mark.parametrize("f", [0.5, 1.0, 2.0, 3.0, 6.0])
def test_against_analytic_derivative_of_sinusoids(f):
    x = np.column_stack([np.sin(2 * np.pi * f * T), 0.3 * np.cos(2 * np.pi * f * T + 1.0)])
    truth = (
        2 * np.pi * f * np.column_stack([np.cos(2 * np.pi * f * T), -0.3 * np.sin(2 * np.pi * f * T + 1.0)])
    )
    got = derivative(x, sample_rate=FS)
    inner = slice(20, -20)
    gain = float(frequency_response(np.array([f]), sample_rate=FS)[0])
    # exactly the predicted response: in phase, amplitude scaled by the gain
    np.testing.assert_allclose(got[inner], gain * truth[inner], atol=1e-9 * 2 * np.pi * f)
    tol = next(tol for f_max, tol in TOLERANCE if f <= f_max)
    assert abs(gain - 1) <= tol


def test_frequency_response_stays_within_stated_tolerance():
    for f_max, tol in TOLERANCE:
        assert response_error(sample_rate=FS, f_max=f_max) <= tol
    freqs = np.linspace(0.05, 6, 200)
    ratio = frequency_response(freqs, sample_rate=FS)
    assert np.all(np.diff(ratio) < 0)  # falls monotonically: no ripple in the band
    # proportional to frequency: amplitude (ratio * 2πf) strictly increasing over 0–6 Hz
    assert np.all(np.diff(ratio * freqs) > 0)
    # ... and it peaks just above the band (6.07 Hz at 100 Hz, 0.1 s), then falls
    wide = np.linspace(0.05, 20, 4000)
    peak = wide[np.argmax(frequency_response(wide, sample_rate=FS) * wide)]
    assert 6.0 < peak < 6.2
    # a shorter window is closer to ideal
    assert response_error(sample_rate=FS, window=0.05) < response_error(sample_rate=FS)


def test_linear_signal_is_exact_even_at_the_ends():
    np.testing.assert_allclose(derivative(2.5 * T - 1, sample_rate=FS), 2.5, atol=1e-9)


@pytest.mark.parametrize(
    ("x", "kwargs", "error", "match"),
    [
        (np.array([0.0, np.nan] * 20), {}, DataError, "NaN"),
        (np.zeros(5), {}, DataError, "fewer than the derivative window"),
        (np.zeros(50), {"window": 0.01}, ParameterError, "shorter than 3 samples"),
        (np.zeros(50), {"sample_rate": 0.0}, ParameterError, "sample_rate must be a positive"),
    ],
)
def test_bad_input(x, kwargs, error, match):
    with pytest.raises(error, match=match):
        derivative(x, **{"sample_rate": FS, **kwargs})
