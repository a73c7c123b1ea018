import numpy as np
import pytest

from ictus.errors import ParameterError
from ictus.robot.arm import Arm
from ictus.robot.models import ROBOTS, get_robot, robot_names


def test_names_and_unknown_robot():
    assert robot_names() == ["panda", "iiwa14", "xarm6"]
    assert get_robot(" Panda ").name == "panda"
    with pytest.raises(ParameterError, match="unknown robot 'nao'; available: panda, iiwa14, xarm6"):
        get_robot("nao")


@pytest.mark.parametrize("name", list(ROBOTS))
def test_model_loads_with_limits_and_a_correct_jacobian(name):
    with Arm(name) as arm:
        assert arm.n == len(arm.spec.rest) == len(arm.joint_names)
        lim = arm.limits
        assert np.all(lim.lower < lim.upper) and np.all(lim.velocity > 0) and np.all(lim.effort > 0)
        q = np.asarray(arm.spec.rest) + 0.05
        assert np.all((q > lim.lower) & (q < lim.upper))
        jac = arm.jacobian(q)
        d = 1e-3
        num = np.column_stack(
            [(arm.hand_position(q + d * e) - arm.hand_position(q - d * e)) / (2 * d) for e in np.eye(arm.n)]
        )
        assert np.abs(jac - num).max() < 1e-4  # FK is single precision inside pybullet


def test_iiwa_uses_data_sheet_limits_not_the_urdf_placeholders():
    with Arm("iiwa14") as arm:
        assert arm.limits.velocity == pytest.approx(np.radians([85, 85, 100, 75, 130, 135, 135]))
        assert arm.limits.effort[0] == 320.0
    with Arm("panda") as arm:  # the Panda's come from its URDF
        assert arm.limits.velocity[3] == pytest.approx(2.175)
        assert arm.limits.upper[3] == pytest.approx(0.0)
