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
    assert np.isfinite(
        project_hand(dance.markers(["Finger_R"]), chest, sample_rate=60.0, metadata=meta).signal
    ).all()
    assert np.median(np.einsum("ni,ni->n", chest[:, 1] - chest[:, 0], axes[:, 0])) > 0


def test_flat_chest_without_a_vertical_is_refused(dance):
    chest = _flat_chest(dance)
    collinear = chest.copy()
    collinear[:, 2] = (chest[:, 0] + chest[:, 1]) / 2  # the notch on the shoulder line
    with pytest.raises(
        DataError, match=r"chest markers \(A, B, C\) are nearly collinear .* vertical is unknown; add"
    ):
        chest_frame(collinear, hand=None, up=None, metadata={}, names=["A", "B", "C"])
