"""Goal points at the strokes' extrema (beyond the paper): the bar shifted exactly, the extrema on the beats."""

import numpy as np
import pytest

from ictus.conduct.extrema import at_extrema, extremum_leads
from ictus.errors import ParameterError


@pytest.fixture(scope="module")
def gesture():
    from ictus.learn.generaliser import KeypointGeneraliser
    from ictus.preprocess import preprocess
    from ictus.simulate import simulate

    return (
        KeypointGeneraliser(random_state=0).fit(preprocess(simulate(model=1, n_bars=16).recording)).gesture_
    )


def test_people_lead_the_beat_by_about_a_quarter_second(gesture):
    leads = extremum_leads(gesture)
    assert leads.shape == (4,) and np.all((0.15 < leads) & (leads < 0.35))  # the simulator's lag is 0.25 s


def test_at_extrema_is_the_same_bar_delayed(gesture):
    shifted = at_extrema(gesture)
    lead = shifted.metadata["extremum_lead_s"]
    t = np.linspace(0, gesture.period, 333, endpoint=False)
    np.testing.assert_allclose(shifted.evaluate(t), gesture.evaluate(t - lead), atol=1e-9)
    assert np.all(extremum_leads(shifted) < 0.05) and shifted.metadata["goal_points"] == "extrema"


def test_conduct_option_is_checked():
    from ictus.conduct import conduct

    with pytest.raises(ParameterError, match="goal_points must be one of"):
        conduct("song.wav", None, goal_points="peaks")
