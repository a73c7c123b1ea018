import numpy as np

from ictus.simulate.variability import dropout_mask, gesture_clock, smooth_per_bar, style_phase, subject_style


def test_gesture_clock_is_monotone_and_jitters_by_tens_of_ms():
    clock, _ = gesture_clock(
        np.random.default_rng(0), n_bars=40, bar_duration=2.0, meter=4, warp=0.15, beat_jitter=0.02
    )
    tau = np.linspace(-1, 81, 20000)
    g = clock(tau)
    assert np.all(np.diff(g) > 0)
    beats = np.arange(161) * 0.5
    offset = clock(beats) - beats
    assert 0.01 < offset.std() < 0.06


def test_gesture_clock_without_variation_is_identity():
    clock, _ = gesture_clock(
        np.random.default_rng(0), n_bars=5, bar_duration=2.0, meter=4, warp=0, beat_jitter=0
    )
    tau = np.linspace(0, 10, 101)
    np.testing.assert_allclose(clock(tau), tau, atol=1e-12)


def test_style_depends_on_subject_only_and_is_monotone():
    a, b, c = subject_style(1, 1), subject_style(1, 1), subject_style(2, 1)
    np.testing.assert_array_equal(a.shape, b.shape)
    assert not np.allclose(a.shape, c.shape)
    x = np.linspace(0, 1, 1000)
    assert np.all(np.diff(style_phase(x, a.timing)) > 0)
    plain = subject_style(3, 2, strength=0.0)
    assert plain.size == 1.0 and plain.rotation == 0.0 and not plain.shape.any()


def test_smooth_per_bar_passes_through_bar_centres():
    values = np.array([1.0, 3.0, 2.0, 5.0])
    np.testing.assert_allclose(smooth_per_bar(values, np.arange(4) + 0.5), values)


def test_dropout_mask_rate_and_off_switch():
    rng = np.random.default_rng(1)
    mask = dropout_mask(rng, n_frames=10000, n_markers=6, sample_rate=100.0, rate=0.2, duration=0.1)
    frac = mask.mean()
    assert 0.005 < frac < 0.05  # about rate * duration = 2 %
    assert not dropout_mask(rng, n_frames=100, n_markers=6, sample_rate=100.0, rate=0.0, duration=0.1).any()
