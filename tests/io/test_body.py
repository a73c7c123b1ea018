"""The body's vertical against declared axes (C3D screen axes, conventions), landmark names, role guesses."""

from __future__ import annotations

import pytest

from ictus.io.body import body_vertical, guess_roles, level_of, side
from ictus.io.c3d import read_c3d, write_c3d
from ictus.io.readers import read_take
from ictus.io.take import Take


@pytest.mark.parametrize(
    ("name", "level", "where"),
    [
        ("Head_FL", "head", None), ("LFHD", "head", "left"), ("Shoulder_R", "shoulders", "right"),
        ("RSHO", "shoulders", "right"), ("CLAV", "shoulders", None), ("Sternum", "chest", None),
        ("T10", "chest", None), ("LASI", "hips", "left"), ("mixamorig:LeftUpLeg", "hips", "left"),
        ("LeftLeg", "knees", "left"), ("RKNE", "knees", "right"), ("BigToe_L", "feet", "left"),
        ("Finger_R", None, "right"), ("RightWrist", None, "right"), ("Elbow_L", None, "left"),
    ],
)  # fmt: skip
def test_landmark_names(name, level, where):
    assert level_of(name) == level
    assert side(name) == where


@pytest.fixture(scope="module")
def dance(shared_data):
    return read_take(shared_data / "mocap_toolbox" / "mcdemo_dance2_walk2.mat", take="dance2")


def _c3d_copy(tmp_path, take, x_screen, y_screen):
    """A C3D of the real dance with edited POINT:X_SCREEN / Y_SCREEN (ezc3d writes them)."""
    import ezc3d

    path = write_c3d(Take(marker_names=take.marker_names, positions=take.positions[:300], sample_rate=60.0),
                     tmp_path / "dance.c3d")  # fmt: skip
    c3d = ezc3d.c3d(str(path))
    c3d.add_parameter("POINT", "X_SCREEN", [x_screen])
    c3d.add_parameter("POINT", "Y_SCREEN", [y_screen])
    c3d.write(str(path))
    return path


@pytest.mark.parametrize(
    ("x_screen", "y_screen", "agrees"), [("+X", "+Z", True), ("+X", "-Z", False), ("+Y", "+X", False)]
)
def test_c3d_screen_axes_are_checked_against_the_body(tmp_path, dance, x_screen, y_screen, agrees):
    take = read_c3d(_c3d_copy(tmp_path, dance, x_screen, y_screen))
    assert take.metadata["lab_up"] == y_screen.lower().lstrip("+")  # the declaration is read as written
    v = body_vertical(take)
    assert v.used == "z" and v.checked and v.agrees is agrees  # the head is above the feet along +z
    if agrees:
        assert "confirmed by the body" in v.note
    else:
        assert v.note.startswith(
            f"lab vertical: declared {y_screen.lower().lstrip('+')} (C3D POINT:Y_SCREEN), but head"
        )
        assert v.note.endswith("using z") and "\n" not in v.note


def test_real_c3d_without_names_or_declaration(shared_data):
    v = body_vertical(read_take(shared_data / "mocap_c3d" / "Optotrak.c3d"))
    assert v.declared is None and not v.checked and "declares none" in v.note


def test_upside_down_lab_is_followed(dance):
    flipped = Take(marker_names=dance.marker_names, positions=dance.positions * [1, -1, -1], sample_rate=60.0,
                   metadata={"lab_up": "z", "lab_up_source": "convention"})  # fmt: skip
    v = body_vertical(flipped)
    assert v.used == "-z" and v.agrees is False and v.metadata()["lab_up"] == "-z"


def test_guess_roles_on_the_dance(dance):
    hands, chest, _ = guess_roles(dance)
    assert hands[0] in ("Finger_R", "Finger_L") and chest == ("Shoulder_L", "Shoulder_R", "Sternum")
