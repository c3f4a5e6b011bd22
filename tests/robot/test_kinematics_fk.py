import numpy as np
import pytest

from armsight.robot.kinematics import camera_pose_pulses, forward_kinematics_pulses
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")


def test_all_centre_pulses_point_straight_up():
    pose = forward_kinematics_pulses([500] * 5, profile=JETARM)
    L = JETARM.links
    assert pose.position == pytest.approx([0.0, 0.0, L.base_height + L.link1 + L.link2 + L.tool_length])
    assert pose.pitch_deg == pytest.approx(-90.0)
    # approach axis (tool x) points up
    assert pose.T_world_tool[:3, 0] == pytest.approx([0.0, 0.0, 1.0], abs=1e-12)


def test_observation_pose_looks_down_at_the_work_area():
    T = camera_pose_pulses(JETARM.poses.observation, profile=JETARM)
    cam_pos, cam_z = T[:3, 3], T[:3, 2]
    assert 0.21 < cam_pos[2] < 0.25  # about 0.23 m above the table
    assert cam_z[2] < -0.98  # looking almost straight down
    # the optical axis meets the table just beyond the work-area centre (x = 0.1655)
    s = -cam_pos[2] / cam_z[2]
    hit = cam_pos + s * cam_z
    assert 0.17 < hit[0] < 0.21 and abs(hit[1]) < 1e-9
    # image down (camera y) points back toward the base: the base is at the bottom of the image
    assert T[0, 1] < -0.9


def test_pulse_angle_maps_invert():
    rng = np.random.default_rng(0)
    p = rng.uniform(0, 1000, size=(50, 5))
    assert np.allclose(JETARM.pulses(JETARM.angles_deg(p)), p)
