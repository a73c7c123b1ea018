"""The chest frame: a plane when the chest can carry one, the shoulder line + vertical when it cannot."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.errors import DataError
from ictus.io.readers import read_take
from ictus.preprocess.frame import chest_frame, project_hand


@pytest.fixture(scope="module")
def dance(shared_data):
    return read_take(shared_data / "mocap_toolbox" / "mcdemo_dance2_walk2.mat", take="dance2")


def _flat_chest(take):
    """Two shoulders + a sternal notch 3 cm below their midpoint and 6 cm in front: a nearly horizontal set."""
    sl, sr, st = (take.markers([n])[:, 0] for n in ("Shoulder_L", "Shoulder_R", "Sternum"))
    mid = (sl + sr) / 2
    forward = st - mid
    forward[:, 2] = 0
    forward /= np.linalg.norm(forward, axis=1, keepdims=True)
    notch = mid + 0.06 * forward - [0, 0, 0.03]
    return np.stack([sl, sr, notch], axis=1)


def test_flat_chest_gets_a_frame_from_the_shoulder_line(dance):
    chest = _flat_chest(dance)
    hand = dance.markers(["Finger_R"])[:, 0]
    meta = {"lab_up": "z", "lab_up_checked": True, "chest_markers": ["Shoulder_L", "Shoulder_R", "Notch"]}
    _, axes, _, frame = chest_frame(chest, hand=hand, up="auto", metadata=meta, names=meta["chest_markers"])
    assert frame["method"] == "shoulder line + vertical" and "span only" in frame["note"]
    assert "Shoulder_L–Shoulder_R" in frame["note"]
    np.testing.assert_allclose(
        axes[:, 1], np.broadcast_to([0, 0, 1], axes[:, 1].shape)
    )  # never a horizontal up
    # x points from the left shoulder to the right one, whatever the marker order
    swapped = chest[:, [1, 0, 2]]
    _, axes2, _, _ = chest_frame(swapped, hand=hand, up="auto", metadata=meta)
    np.testing.assert_allclose(axes2, axes, atol=1e-12)
    assert np.median(np.einsum("ni,ni->n", chest[:, 1] - chest[:, 0], axes[:, 0])) > 0
    # and it agrees with the plane of a chest that spans the torso (shoulders + sternum, 16 cm lower)
    good = np.stack([dance.markers([n])[:, 0] for n in ("Shoulder_L", "Shoulder_R", "Sternum")], axis=1)
    flat = project_hand(dance.markers(["Finger_R"]), chest, sample_rate=60.0, metadata=meta).signal
    plane = project_hand(dance.markers(["Finger_R"]), good, sample_rate=60.0, metadata=meta).signal
    for k in (0, 1):
        assert np.corrcoef(flat[:, k], plane[:, k])[0, 1] > 0.8  # not mirrored; the plane leans 35° back


@pytest.mark.parametrize("names", [["Shoulder_L", "Shoulder_R", "Sternum"], None])
def test_a_tilted_chest_with_hanging_hands_faces_forward(dance, names):
    """Shoulders + sternum make a plane tilted 30° back; the hand hangs below it. x must still point right."""
    order = ["Shoulder_L", "Shoulder_R", "Sternum"]
    chest = np.stack([dance.markers([n])[:, 0] for n in order], axis=1)
    hand = dance.markers(["Finger_R"])[:, 0]
    meta = {"lab_up": "z", "lab_up_checked": True}
    _, axes, _, frame = chest_frame(chest, hand=hand, up="auto", metadata=meta, names=names)
    assert frame["method"] == "chest plane"
    right = np.einsum("ni,ni->n", axes[:, 0], chest[:, 1] - chest[:, 0])
    assert np.median(right) > 0 and np.median(axes[:, 1, 2]) > 0.7  # x to the right, y up (a 35° lean)
    if names is not None:  # with names the marker order does not matter
        swapped_names = [names[1], names[0], names[2]]
        _, swapped, _, _ = chest_frame(
            chest[:, [1, 0, 2]], hand=hand, up="auto", metadata=meta, names=swapped_names
        )
        np.testing.assert_allclose(swapped, axes, atol=1e-9)


def test_flat_chest_without_a_vertical_is_refused(dance):
    chest = _flat_chest(dance)
    collinear = chest.copy()
    collinear[:, 2] = (chest[:, 0] + chest[:, 1]) / 2  # the notch on the shoulder line
    with pytest.raises(
        DataError, match=r"chest markers \(A, B, C\) are nearly collinear .* vertical is unknown; add"
    ):
        chest_frame(collinear, hand=None, up=None, metadata={}, names=["A", "B", "C"])
