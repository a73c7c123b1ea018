"""The shared parameter checks: time signatures, numbers, named choices."""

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


@pytest.mark.parametrize("bad", [np.array([1.0, 2.0]), ["linear"], {"a": 1}, 3])
def test_a_named_choice_given_a_non_string_names_the_parameter(bad):
    # `timing in ("linear", "smooth")` with an array raised numpy's "truth value … is ambiguous" (bad-input sweep)
    from ictus.conduct import conduct
    from ictus.simulate import simulate

    with pytest.raises(ParameterError, match="timing must be one of"):
        conduct("song.wav", "gesture.json", timing=bad)
    with pytest.raises(ParameterError, match="goal_points must be one of"):
        conduct("song.wav", "gesture.json", goal_points=bad)
    with pytest.raises(ParameterError, match="lab_up must be 'z' or 'y'"):
        simulate(n_bars=3, lab_up=bad)


def test_finite_float_refuses_non_numbers_and_infinities():
    from ictus._validate import finite_float

    assert finite_float(np.float32(0.5), "x") == 0.5
    for bad, match in (
        (True, "must be a number"),
        ("1", "must be a number"),
        (np.inf, "finite"),
        (-1, ">= 0"),
    ):
        with pytest.raises(ParameterError, match=match):
            finite_float(bad, "x", minimum=0)


@pytest.mark.parametrize("seed", [-1, np.int64(-5)])
def test_a_negative_seed_names_random_state(seed):
    # numpy's own "expected non-negative integer" escaped the error family (bad-input sweep, seed 2)
    from ictus.simulate import simulate

    with pytest.raises(ParameterError, match=r"^random_state must be a seed >= 0"):
        simulate(n_bars=3, random_state=seed)


def test_check_bpm_refuses_what_is_not_a_metronome_tempo():
    from ictus.io.beats_source import check_bpm

    assert check_bpm(np.float32(90)) == 90.0
    for bad in (True, "x", None, np.inf, np.nan, 0, -1, 1e6):
        with pytest.raises(ParameterError, match="bpm"):
            check_bpm(bad)
