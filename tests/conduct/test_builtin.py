"""Built-in gestures: shipped for 2/4, 3/4, 4/4, 6/8, regenerated from the simulator exactly as documented."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.conduct.builtin import BUILTIN_MODELS, builtin_gesture, make_builtin
from ictus.errors import ParameterError


@pytest.mark.parametrize("label", sorted(BUILTIN_MODELS))
def test_shipped_gesture_is_what_the_recipe_makes(label):
    shipped = builtin_gesture(label)
    assert shipped.metadata["time_signature"] == label and shipped.metadata["builtin"] == label
    assert shipped.meter == (2 if label == "6/8" else int(label[0]))
    remade = make_builtin(label)
    np.testing.assert_allclose(remade.knots, shipped.knots, atol=1e-9)
    np.testing.assert_allclose(remade.coefs, shipped.coefs, atol=1e-7)  # metres
    assert remade.period == pytest.approx(shipped.period)


def test_unknown_meter():
    with pytest.raises(ParameterError, match="meter must be 2/4, 3/4, 4/4 or 6/8.*got .5/4."):
        builtin_gesture("5/4")
    assert builtin_gesture(3).meter == 3  # an int N is N/4
