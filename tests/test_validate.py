"""The shared parameter checks: time signatures."""

import numpy as np
import pytest

from ictus._validate import beats_per_bar as parse_meter
from ictus.errors import ParameterError


@pytest.mark.parametrize(
    ("value", "beats"),
    [("2/4", 2), ("3/4", 3), ("4/4", 4), ("6/8", 2), (" 3 / 4 ", 3), ("4", 4), (3, 3), (np.int64(2), 2)],
)
def test_meters_ictus_conducts(value, beats):
    assert parse_meter(value) == beats


@pytest.mark.parametrize(
    "value", ["5/4", "7/8", "3/0", "4/4/4", "1", 1, 5, "0/4", "", "four", None, True, 4.0, "-4"]
)
def test_other_meters_are_refused_by_name(value):
    with pytest.raises(ParameterError, match=r"^--meter must be 2/4, 3/4, 4/4 or 6/8"):
        parse_meter(value, "--meter")
