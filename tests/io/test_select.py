"""Hand and chest selection by rigid-body, marker-group or marker names, with auto-detection."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.errors import DataError, ParameterError
from ictus.io.select import available_names, marker_groups, select_markers
from ictus.io.take import Take


def _take(names, bodies=None):
    return Take(
        marker_names=tuple(names),
        positions=np.zeros((3, len(names), 3)),
        sample_rate=100.0,
        rigid_bodies=bodies or {},
        source="take.csv",
    )


MOTIVE = _take(
    ["Hand:Marker1", "Hand:Marker2", "Chest:Marker1", "Chest:Marker2", "Chest:Marker3", "Unlabeled 1000"],
    {"Hand": ("Hand:Marker1", "Hand:Marker2"), "Chest": ("Chest:Marker1", "Chest:Marker2", "Chest:Marker3")},
)
PLAIN = _take(["RHand1", "RHand2", "Sternum_1", "Sternum_2", "Sternum_3", "Head"])
REAL = _take([f"Marker_{i}" for i in range(1, 8)])


def test_groups_by_rigid_body_then_name_prefix():
    assert marker_groups(MOTIVE) == {
        "Hand": ("Hand:Marker1", "Hand:Marker2"),
        "Chest": ("Chest:Marker1", "Chest:Marker2", "Chest:Marker3"),
        "Unlabeled": ("Unlabeled 1000",),
    }
    assert marker_groups(PLAIN)["Sternum"] == ("Sternum_1", "Sternum_2", "Sternum_3")
    assert list(marker_groups(REAL)) == ["Marker"]


@pytest.mark.parametrize(
    ("take", "hand", "chest", "want_hand", "want_chest"),
    [
        (
            MOTIVE,
            None,
            None,
            ("Hand:Marker1", "Hand:Marker2"),
            ("Chest:Marker1", "Chest:Marker2", "Chest:Marker3"),
        ),
        (
            MOTIVE,
            "Hand:Marker2",
            "Chest",
            ("Hand:Marker2",),
            ("Chest:Marker1", "Chest:Marker2", "Chest:Marker3"),
        ),
        (
            MOTIVE,
            "hand",
            "chest",
            ("Hand:Marker1", "Hand:Marker2"),
            ("Chest:Marker1", "Chest:Marker2", "Chest:Marker3"),
        ),
        (PLAIN, None, None, ("RHand1", "RHand2"), ("Sternum_1", "Sternum_2", "Sternum_3")),
        (
            REAL,
            "Marker_1",
            "Marker_2,Marker_3, Marker_4",
            ("Marker_1",),
            ("Marker_2", "Marker_3", "Marker_4"),
        ),
        (
            REAL,
            ["Marker_1", "Marker_7"],
            ["Marker_2", "Marker_3,Marker_4"],
            ("Marker_1", "Marker_7"),
            ("Marker_2", "Marker_3", "Marker_4"),
        ),
    ],
)
def test_selection(take, hand, chest, want_hand, want_chest):
    selection = select_markers(take, hand=hand, chest=chest)
    assert selection.hand == want_hand and selection.chest == want_chest


def test_unknown_name_lists_available():
    with pytest.raises(
        ParameterError,
        match=r"hand marker 'RHand' not found in take.csv; available: rigid bodies: "
        r"Hand, Chest; markers: Hand:Marker1",
    ):
        select_markers(MOTIVE, hand="RHand")


def test_auto_detection_refuses_to_guess():
    with pytest.raises(
        ParameterError,
        match=r"cannot tell which markers are the hand in take.csv: no rigid body .* "
        r"pass --hand NAME \(available marker groups: Marker; markers: Marker_1",
    ):
        select_markers(REAL)
    two = _take(["LeftHand", "RightHand", "Chest1", "Chest2", "Chest3"])
    with pytest.raises(ParameterError, match=r"several names look like the hand: LeftHand, RightHand"):
        select_markers(two)


def test_chest_needs_three_markers_and_no_overlap():
    with pytest.raises(DataError, match=r"the chest \(Marker_2, Marker_3\) has 2 marker\(s\) .* at least 3"):
        select_markers(REAL, hand="Marker_1", chest="Marker_2,Marker_3")
    with pytest.raises(ParameterError, match=r"Marker_2 are chosen for both"):
        select_markers(REAL, hand="Marker_2", chest="Marker_2,Marker_3,Marker_4")
    with pytest.raises(ParameterError, match="names are empty"):
        select_markers(REAL, hand=" , ", chest="Marker_2,Marker_3,Marker_4")


@pytest.mark.parametrize("bad", [0, 1.5, True, None, b"Marker_1", [1, 2], {"Marker_1"}])
def test_hand_and_chest_must_be_names(bad):
    # read_recording(hand=0) raised a bare TypeError (found by the bad-input sweep)
    if bad is not None:
        with pytest.raises(ParameterError, match="hand must be a marker or rigid-body name"):
            select_markers(REAL, hand=bad, chest="Marker_2,Marker_3,Marker_4")
    with pytest.raises(ParameterError, match="chest must be a marker or rigid-body name"):
        select_markers(REAL, hand="Marker_1", chest=bad if bad is not None else 7)


def test_available_names_truncates_long_lists():
    many = _take([f"M{i}" for i in range(40)])
    assert available_names(many, limit=5) == "marker groups: M; markers: M0, M1, M2, M3, M4 … (40 in all)"
