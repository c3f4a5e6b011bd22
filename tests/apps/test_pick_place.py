import numpy as np
import pytest

from armsight.apps.pick_place import roll_for_finger_yaw
from armsight.robot.kinematics import tool_rotation


@pytest.mark.parametrize("finger_yaw, base_yaw, pitch", [(0, 0, 90), (30, 10, 80), (-20, -35, 80), (80, 25, 70),
                                                        (170, 0, 85), (-95, 40, 80)])
def test_roll_lays_the_tool_y_axis_along_the_wanted_yaw(finger_yaw, base_yaw, pitch):
    roll = roll_for_finger_yaw(finger_yaw, base_yaw, pitch)
    assert -90 <= roll < 90
    R = tool_rotation(np.radians(base_yaw), np.radians(pitch), np.radians(roll))
    y = R[:, 1]
    got = np.degrees(np.arctan2(y[1], y[0]))
    # The fingers are symmetric: a closing axis is a direction modulo 180 degrees.
    assert ((got - finger_yaw + 90) % 180) - 90 == pytest.approx(0, abs=1e-6)
