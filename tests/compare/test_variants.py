"""The key-point variants tried in the benchmark are configured KeypointGeneralisers (one implementation, in learn)."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.compare.run import ALL_METHODS, METHODS, fit_all
from ictus.compare.variants import VARIANTS, make_variant
from ictus.errors import ParameterError
from ictus.learn.generaliser import KeypointGeneraliser


@pytest.fixture(scope="module")
def gestures():
    from ictus.preprocess import preprocess
    from ictus.simulate import simulate

    return preprocess(simulate(model=1, subject=1, n_bars=12, random_state=0).recording)


def test_variants_are_the_learners_options():
    est = make_variant("keypoint_retimed", periodic=False, random_state=3)
    assert isinstance(est, KeypointGeneraliser)
    expect = KeypointGeneraliser(method="paper", retime=True, periodic=False, random_state=3)
    assert est.get_params() == expect.get_params()
    assert make_variant("paper").get_params() == KeypointGeneraliser(method="paper").get_params()
    assert set(ALL_METHODS) >= set(VARIANTS) | set(METHODS)


def test_benchmark_variant_equals_a_direct_fit(gestures):
    fitted, seconds = fit_all(gestures, methods=["keypoint", "paper", "keypoint_retimed"], random_state=0)
    direct = KeypointGeneraliser(method="paper", retime=True, random_state=0).fit(gestures)
    t = np.linspace(0, gestures.bar_duration, 50, endpoint=False)
    np.testing.assert_array_equal(fitted["keypoint_retimed"].position(t), direct.gesture_.position(t))
    assert fitted["keypoint_retimed"].method == "keypoint_paper,retime=True"
    assert fitted["keypoint"].method == "keypoint" and fitted["paper"].method == "keypoint_paper"
    # the retimed knots are the key-point knots moved to the mean timing: different, but close
    kp, rt = fitted["paper"].keypoint_times, fitted["keypoint_retimed"].keypoint_times
    assert kp.shape == rt.shape and not np.allclose(kp, rt) and np.abs(kp - rt).max() < 0.1
    # the default adds knots at the extrema and goal points to the (retimed) state knots
    assert fitted["keypoint"].knots.size > fitted["keypoint_retimed"].knots.size
    assert seconds["keypoint_retimed"] > 0


def test_unknown_variant_is_a_parameter_error():
    with pytest.raises(ParameterError, match="unknown key-point variant 'nope'"):
        make_variant("nope")
