import numpy as np
import pytest

from armsight.robot.collision import (
    HITS_BASE,
    HITS_ITSELF,
    HITS_TABLE,
    NONE,
    REASON_HITS_BASE,
    REASON_HITS_ITSELF,
    REASON_HITS_TABLE,
    arm_parts,
    collision_codes,
    collision_reason,
    plane_check,
)
from armsight.robot.ik import ik_batch, solve_ik
from armsight.robot.kinematics import fk_position_pitch
from armsight.robot.pose_target import set_pose_target
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")
HOME = list(JETARM.poses.home)


@pytest.mark.parametrize("pose", ["observation", "home"])
def test_the_arms_own_poses_are_clear(pose):
    assert collision_reason(JETARM.angles_deg(getattr(JETARM.poses, pose)), JETARM) is None


def test_picks_over_the_work_area_are_clear():
    for x, y in [(0.16, 0.0), (0.12, 0.1), (0.25, -0.08), (0.2, 0.12)]:
        res = set_pose_target((x, y, 0.015), 80, (-90, 90), 1, HOME, profile=JETARM)
        assert res.reachable and res.pitch_deg == 80
        assert collision_reason(res.angles_deg, JETARM) is None


def test_ik_refuses_a_target_inside_the_base():
    # IK alone solves it (the arm's geometry allows the tool point there) ...
    assert ik_batch((0.0, 0.0, 0.0), np.arange(-90.0, 91.0), profile=JETARM).any_valid.any()
    # ... but every pitch puts the gripper into the base
    res = set_pose_target((0.0, 0.0, 0.0), 80, (-90, 90), 1, HOME, profile=JETARM)
    assert (res.reachable, res.pulses, res.reason) == (False, None, REASON_HITS_BASE)


def test_ik_refuses_a_pose_whose_fingers_go_through_the_table():
    # Horizontal approach with the tool point 5 mm above the table: the fingers are 22 mm wide.
    assert len(solve_ik((0.3, 0.0, 0.005), 0.0, profile=JETARM)) > 0
    res = set_pose_target((0.3, 0.0, 0.005), 0, (0, 0), 1, HOME, profile=JETARM)
    assert (res.reachable, res.reason) == (False, REASON_HITS_TABLE)
    # higher up the same approach is fine
    assert set_pose_target((0.3, 0.0, 0.02), 0, (0, 0), 1, HOME, profile=JETARM).reachable


def test_ik_refuses_the_wrist_folded_back_onto_the_forearm():
    angles = np.array([0.0, -46.4, 113.3, -198.6, 0.0])
    pos, pitch = fk_position_pitch(angles, JETARM)
    assert collision_reason(angles, JETARM) == REASON_HITS_ITSELF
    p = float(pitch)
    res = set_pose_target(pos, p, (p, p), 1, HOME, profile=JETARM)
    assert (res.reachable, res.reason) == (False, REASON_HITS_ITSELF)
    # the same wrist unfolded is clear
    assert collision_reason([0.0, -46.4, 113.3, -150.0, 0.0], JETARM) is None


def test_a_colliding_pitch_is_skipped_like_an_unreachable_one():
    # At the requested pitch the target is inside the base's reach only with the gripper through the plate; the
    # search moves on to a pitch that clears it, and says which it used.
    target = (0.1, 0.0, 0.03)
    pitches = np.arange(90.0, -91.0, -1.0)
    first_ik = next(p for p in pitches if len(solve_ik(target, p, profile=JETARM)))
    res = set_pose_target(target, 90, (-90, 90), 1, HOME, profile=JETARM)
    assert res.reachable and collision_reason(res.angles_deg, JETARM) is None
    if collision_reason(solve_ik(target, first_ik, profile=JETARM)[0], JETARM) is not None:
        assert res.pitch_deg != first_ik


def test_codes_broadcast_and_agree_with_the_reasons():
    rng = np.random.default_rng(0)
    lo = np.array([j.lower_deg for j in JETARM.joints])
    hi = np.array([j.upper_deg for j in JETARM.joints])
    a = rng.uniform(lo, hi, size=(4, 50, 5))
    codes = collision_codes(a, JETARM)
    assert codes.shape == (4, 50)
    assert set(np.unique(codes)) <= {NONE, HITS_BASE, HITS_TABLE, HITS_ITSELF}
    assert len(set(np.unique(codes))) >= 3  # random poses hit things
    for k in range(10):
        i, j = divmod(k * 17, 50)
        reason = collision_reason(a[i, j], JETARM)
        assert reason == {NONE: None, HITS_BASE: REASON_HITS_BASE, HITS_TABLE: REASON_HITS_TABLE,
                          HITS_ITSELF: REASON_HITS_ITSELF}[int(codes[i, j])]


def test_the_gripper_box_ends_at_the_tool_point():
    # Pointing straight down, the lowest point of the arm is the finger tips, at the tool point.
    res = set_pose_target((0.18, 0.0, 0.02), 90, (90, 90), 1, HOME, profile=JETARM)
    parts = arm_parts(res.angles_deg, JETARM)
    assert float(parts["gripper"].lowest_z()[0]) == pytest.approx(0.02, abs=1e-9)
    assert min(float(p.lowest_z()[0]) for p in parts.values()) == pytest.approx(0.02, abs=1e-9)


@pytest.mark.parametrize("table_z", [0.0, 0.02])
def test_the_plane_check_of_two_elbows_is_both_poses_clear(table_z):
    # the pose-target search asks about both elbow branches at one pitch and roll at once
    rng = np.random.default_rng(4)
    check = plane_check(JETARM)
    L = JETARM.links
    agree = 0
    for _ in range(3000):
        pitch, roll = rng.uniform(-np.pi, np.pi, 2)
        arms = tuple((float(a), float(b)) for a, b in rng.uniform(-0.2, np.pi + 0.2, (2, 2)))
        # the tool point where the first branch puts it; the second branch then ends elsewhere, which the
        # check does not assume away (it tests each branch's links against the same tool)
        a2, a3 = arms[0]
        r = L.link1 * np.cos(a2) + L.link2 * np.cos(a3) + L.tool_length * np.cos(pitch)
        z = L.base_height + L.link1 * np.sin(a2) + L.link2 * np.sin(a3) - L.tool_length * np.sin(pitch)
        cp, sp = float(np.cos(pitch)), float(np.sin(pitch))
        both = check(float(r), float(z), cp, sp, float(roll), arms, table_z)
        each = [check(float(r), float(z), cp, sp, float(roll), (arm,), table_z) for arm in arms]
        assert both == all(each)
        agree += both
        if each[0]:  # a clear verdict on a real pose is one collision_codes agrees with
            d1 = -np.degrees(a2)
            d2 = -np.degrees(a3) - d1
            d3 = np.degrees(pitch) - 90.0 - d1 - d2
            angles = np.array([0.0, d1, d2, d3, np.degrees(roll)])
            assert collision_codes(angles[None, :], JETARM, table_z)[0] == NONE
    assert agree > 100  # and the two-branch verdict is not just "no"
