import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from armsight.robot.ik import ELBOW_DOWN, ELBOW_UP, ik_batch, solve_ik
from armsight.robot.kinematics import fk_position_pitch, forward_kinematics_pulses
from armsight.robot.profile import LIMIT_TOLERANCE_DEG
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")

LOWER = np.array([j.lower_deg for j in JETARM.joints])
UPPER = np.array([j.upper_deg for j in JETARM.joints])

joint_angles = st.tuples(*(st.floats(float(lo), float(hi)) for lo, hi in zip(LOWER, UPPER, strict=True)))


def _same_angles(a, b, tol=1e-6):
    d = (np.asarray(a) - np.asarray(b) + 180.0) % 360.0 - 180.0
    return np.abs(d).max() < tol


def test_straight_up_is_all_centre_pulses():
    top, _ = fk_position_pitch(JETARM.angles_deg([500] * 5), profile=JETARM)
    sols = solve_ik(top, -90.0, profile=JETARM)
    assert len(sols) >= 1
    for s in sols:
        assert JETARM.pulses(s) == pytest.approx([500.0] * 5, abs=1e-6)


@pytest.mark.parametrize("pose", [JETARM.poses.observation, JETARM.poses.home])
def test_named_poses_are_among_the_solutions(pose):
    angles = JETARM.angles_deg(pose)
    pos, pitch = fk_position_pitch(angles, profile=JETARM)
    sols = solve_ik(pos, float(pitch), profile=JETARM)
    assert any(_same_angles(s, angles) for s in sols)


def test_two_elbow_branches_both_hit_the_target():
    p, pitch = [0.253, 0.034, 0.288], 12.0
    b = ik_batch(p, pitch, profile=JETARM)
    assert b.valid.tolist() == [True, True]
    a = b.angles_deg
    assert a[ELBOW_UP, 2] > 0 > a[ELBOW_DOWN, 2]
    pos, pit = fk_position_pitch(a, profile=JETARM)
    assert np.allclose(pos, p, atol=1e-12)
    assert np.allclose(pit, pitch)


def test_base_folds_over_the_top_behind_the_arm():
    # straight behind the base: atan2 says 180 degrees, beyond the +-120 limit, so t1 = 0 and r < 0
    target = [-0.12, 0.0, 0.30]
    b = ik_batch(target, 0.0, profile=JETARM)
    assert bool(b.folded)
    for s in b.solutions():
        assert s[0] == pytest.approx(0.0)
        pos, _ = fk_position_pitch(s, profile=JETARM)
        assert np.allclose(pos, target, atol=1e-12)


def test_batch_broadcasts_positions_against_pitches():
    positions = np.array([[0.15, 0.0, 0.02], [0.2, 0.05, 0.1], [0.1, -0.1, 0.05]])
    pitches = np.array([80.0, 30.0, 60.0, 0.0])
    b = ik_batch(positions[:, None, :], pitches[None, :], profile=JETARM)
    assert b.angles_deg.shape == (3, 4, 2, 5) and b.valid.shape == (3, 4, 2)
    for i in range(3):
        for j in range(4):
            one = solve_ik(positions[i], pitches[j], profile=JETARM)
            assert np.allclose(one, b.solutions((i, j)))


@settings(max_examples=300, deadline=None)
@given(joint_angles)
def test_every_generating_pose_is_found_and_every_solution_round_trips(angles):
    angles = np.array(angles)
    pos, pitch = fk_position_pitch(angles, profile=JETARM)
    r_signed = np.cos(np.radians(angles[0])) * pos[0] + np.sin(np.radians(angles[0])) * pos[1]
    b = ik_batch(pos, pitch, angles[4], profile=JETARM)
    sols = b.solutions()
    for s in sols:
        p2, pitch2 = fk_position_pitch(s, profile=JETARM)
        assert np.linalg.norm(p2 - pos) < 1e-9
        assert (pitch2 - pitch + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=1e-9)
        assert JETARM.within_limits(s)
    # The base folds only when the plain yaw is outside the limit (the vendor's rule); a pose that reaches
    # backwards (r < 0) with |t1| >= 60 - 0.2 (the plain yaw t1 -+ 180 then lies inside the +-120.2 limit)
    # is represented by the other plane, not by itself.
    assume(not (r_signed < -1e-9 and abs(angles[0]) >= 60.0 - LIMIT_TOLERANCE_DEG - 1e-9)
           and np.hypot(pos[0], pos[1]) > 1e-6)
    # (acos is ill-conditioned at full stretch: 1e-16 in the cosine is ~1e-6 degrees of elbow)
    assert any(_same_angles(s, angles, tol=1e-5) for s in sols)


@settings(max_examples=200, deadline=None)
@given(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5), st.floats(-0.2, 0.6), st.floats(-180, 180), st.floats(-150, 150))
def test_joint_limits_are_never_violated(x, y, z, pitch, roll):
    b = ik_batch([x, y, z], pitch, roll, profile=JETARM)
    inside = JETARM.within_limits(b.angles_deg)
    assert not (b.valid & ~inside).any()
    # and nothing in limits that reaches is thrown away
    assert not (~b.valid & inside & b.reachable[..., None]).any()


def test_fk_of_pulses_matches_fk_of_angles():
    pulses = [480, 600, 200, 100, 700]
    assert np.allclose(forward_kinematics_pulses(pulses, profile=JETARM).position,
                       fk_position_pitch(JETARM.angles_deg(pulses), profile=JETARM)[0])
