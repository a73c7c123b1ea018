import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ictus.errors import DataError, ParameterError
from ictus.preprocess import coronal_frame, hand_centre, plane_coordinates, project

CHEST = np.array([[-0.12, 0.06, 0.0], [0.12, 0.06, 0.0], [0.0, -0.12, 0.0]])  # (right, up, forward)


def _scene(n=50, seed=0):
    """Chest and hand in a randomly rotated, moving body frame; returns lab markers and true plane coords."""
    rng = np.random.default_rng(seed)
    body = Rotation.from_euler("zyx", rng.uniform(-40, 40, size=(n, 3)), degrees=True).as_matrix()
    body = body @ np.array([[1.0, 0, 0], [0, 0, 1], [0, 1, 0]]).T  # columns right, up, forward in a Z-up lab
    origin = rng.normal(0, 0.3, size=(n, 3)) + np.array([0, 0, 1.3])
    chest = origin[:, None] + np.einsum("nij,mj->nmi", body, CHEST)
    truth = np.column_stack([rng.uniform(-0.3, 0.3, n), rng.uniform(-0.3, 0.3, n), rng.uniform(0.2, 0.5, n)])
    centre = origin + np.einsum("nij,nj->ni", body, truth)
    offsets = np.array([[0.02, 0, 0], [-0.01, 0.02, 0], [-0.01, -0.02, 0]])
    hand = centre[:, None] + offsets[None]
    return hand, chest, truth


def test_projection_onto_a_known_rotated_plane():
    hand, chest, truth = _scene()
    np.testing.assert_allclose(plane_coordinates(hand, chest), truth, atol=1e-12)


def test_axes_are_orthonormal_and_normal_faces_the_hand():
    hand, chest, _ = _scene(seed=1)
    origin, axes = coronal_frame(chest, hand=hand_centre(hand))
    np.testing.assert_allclose(
        axes @ axes.transpose(0, 2, 1), np.broadcast_to(np.eye(3), axes.shape), atol=1e-12
    )
    assert (project(hand_centre(hand), origin, axes)[:, 2] > 0).all()


def test_more_than_three_chest_markers_and_nan_frames():
    hand, chest, truth = _scene(seed=2)
    extra = (chest[:, :1] + chest[:, 1:2]) / 2  # a fourth marker on the plane
    chest4 = np.concatenate([chest, extra], axis=1)
    got = plane_coordinates(hand, chest4)
    # x, y are measured from the centroid of all chest markers, depth is unchanged
    np.testing.assert_allclose(got[:, 2], truth[:, 2], atol=1e-12)
    chest4[3, 0] = np.nan
    assert np.isnan(plane_coordinates(hand, chest4)[3]).all()


@pytest.mark.parametrize(
    ("chest", "match"),
    [
        (np.zeros((5, 2, 3)), "at least 3 markers"),
        (np.zeros((5, 3, 2)), "length 3 on axis 2"),
        (np.zeros((5, 3, 3)), "collinear or coincident"),
        (np.tile([[0.0, 0, 1], [0.1, 0, 1], [0.3, 0, 1]], (5, 1, 1)), "collinear or coincident at frame 0"),
        (np.tile([[0.0, 0, 1], [0.1, 0, 1], [0.3, 0, 1], [0.2, 0, 1]], (5, 1, 1)), "collinear"),
    ],
)
def test_bad_chest(chest, match):
    with pytest.raises(DataError, match=match):
        coronal_frame(chest)


def test_known_lab_up_makes_the_result_independent_of_marker_order():
    hand, chest, truth = _scene(n=40, seed=3)
    swapped = chest[:, [1, 0, 2]]  # right shoulder first
    flipped = plane_coordinates(hand, swapped)
    np.testing.assert_allclose(
        flipped[:, :2], -truth[:, :2], atol=1e-9
    )  # the half turn the convention predicts
    np.testing.assert_allclose(plane_coordinates(hand, swapped, up="z"), truth, atol=1e-9)
    np.testing.assert_allclose(plane_coordinates(hand, chest, up=np.array([0, 0, 2.0])), truth, atol=1e-9)


@pytest.mark.parametrize("up", ["w", np.zeros(3), np.ones(2)])
def test_bad_up(up):
    hand, chest, _ = _scene(n=5)
    with pytest.raises(ParameterError, match="up must be"):
        plane_coordinates(hand, chest, up=up)
