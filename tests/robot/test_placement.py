import numpy as np
import pytest

from ictus.errors import ParameterError
from ictus.robot.placement import Placement, parse_centre


@pytest.mark.parametrize(
    ("text", "expected"), [("0.5,0,0.45", (0.5, 0.0, 0.45)), (" 1 , -0.2 , 3e-1 ", (1.0, -0.2, 0.3))]
)
def test_parse_centre(text, expected):
    assert parse_centre(text) == pytest.approx(expected)


@pytest.mark.parametrize("text", ["0.5,0", "a,b,c", "1,2,3,4", "nan,0,0", ""])
def test_parse_centre_refuses(text):
    with pytest.raises(ParameterError, match="--centre must be three numbers"):
        parse_centre(text)


@pytest.mark.parametrize(
    ("plane", "right", "up"),
    [
        ("frontal", (0, -1, 0), (0, 0, 1)),
        ("horizontal", (0, -1, 0), (1, 0, 0)),
        ("sagittal", (1, 0, 0), (0, 0, 1)),
    ],
)
def test_planes_map_right_and_up(beat_circle, plane, right, up):
    traj = beat_circle(seconds=1.0)
    x, v = Placement(centre=(0.5, 0.1, 0.4), scale=2.0, plane=plane).apply(traj)
    g = traj.position
    expected = np.array([0.5, 0.1, 0.4]) + 2.0 * (g[:, :1] * np.array(right) + g[:, 1:] * np.array(up))
    np.testing.assert_allclose(x, expected, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), 2.0 * np.linalg.norm(traj.velocity, axis=1))


@pytest.mark.parametrize(("kwargs", "match"), [({"plane": "oblique"}, "--plane"), ({"scale": 0}, "--scale"),
                                               ({"scale": float("nan")}, "--scale")])  # fmt: skip
def test_bad_placement(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        Placement(centre=(0.5, 0, 0.4), **kwargs)
