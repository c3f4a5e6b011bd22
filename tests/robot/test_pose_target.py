import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armsight.errors import ConfigError
from armsight.robot.collision import REASONS, collision_reason
from armsight.robot.ik import ik_batch, solve_ik
from armsight.robot.kinematics import fk_position_pitch, forward_kinematics_pulses
from armsight.robot.pose_target import (
    REASON_BELOW_TABLE,
    REASON_JOINT_LIMIT,
    REASON_OUT_OF_REACH,
    PoseTargetResult,
    SetPoseTargetRequest,
    _rounding,
    handle_set_pose_target,
    integer_pulse_bounds,
    integer_pulses_nearest_fk,
    round_pulses,
    search_pitches,
    set_pose_target,
)
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")

HOME = list(JETARM.poses.home)
LOWER = np.array([j.lower_deg for j in JETARM.joints])
UPPER = np.array([j.upper_deg for j in JETARM.joints])


def test_search_order_is_requested_then_plus_before_minus():
    assert search_pitches(80, (-90, 90), 1)[:7].tolist() == [80, 81, 79, 82, 78, 83, 77]
    assert search_pitches(80, (-90, 90), 1).size == 181


def test_pitch_range_is_absolute_bounds_not_distances():
    # the vendor would read (70, 85) as 80-70 .. 80+85; the bounds are 70 .. 85 here
    order = search_pitches(80, (70, 85), 1).tolist()
    assert order == [80, 81, 79, 82, 78, 83, 77, 84, 76, 85, 75, 74, 73, 72, 71, 70]
    assert search_pitches(80, (-90, 90), 2.5).max() <= 90 and search_pitches(80, (-90, 90), 2.5).min() >= -90


def test_requested_pitch_outside_the_range_starts_from_the_nearest_inside():
    assert search_pitches(100, (-90, 90), 1)[:3].tolist() == [90, 89, 88]


@pytest.mark.parametrize("bad", [dict(resolution=0), dict(resolution=-1), dict(pitch_range=(10, -10)),
                                 dict(pitch_range=(85.2, 85.8))])
def test_bad_search_arguments_raise_config_errors(bad):
    args = dict(position=(0.15, 0, 0.02), pitch=80, pitch_range=(-90, 90), resolution=1, current_pulses=HOME)
    args.update(bad)
    with pytest.raises(ConfigError):
        set_pose_target(**args, profile=JETARM)


def test_first_pitch_with_a_solution_wins():
    target = (0.35, 0.0, 0.02)  # too far for a steep pitch: the search has to walk
    res = set_pose_target(target, 80, (-90, 90), 1, HOME, profile=JETARM)
    assert res.reachable and res.pitch_deg != 80
    order = search_pitches(80, (-90, 90), 1)
    first = next(p for p in order if len(solve_ik(target, p, profile=JETARM)) > 0)
    assert res.pitch_deg == first
    assert res.pitches_tried == list(order).index(first) + 1


def test_the_solution_closest_to_the_current_pulses_is_chosen():
    target, pitch = (0.253, 0.034, 0.288), 12.0
    sols = solve_ik(target, pitch, profile=JETARM)
    assert len(sols) == 2
    for s in sols:
        near = np.rint(JETARM.pulses(s)).astype(int)
        res = set_pose_target(target, pitch, (pitch, pitch), 1, near, profile=JETARM)
        assert res.reachable and res.solutions == 2
        assert np.allclose(res.angles_deg, s)
        assert np.abs(np.array(res.pulses) - near).sum() <= 5


def test_result_hits_the_target_exactly_before_rounding_and_within_rounding_after():
    target = (0.1655, 0.009, 0.015)
    res = set_pose_target(target, 80, (-90, 90), 1, HOME, profile=JETARM)
    assert res.reachable and res.pitch_deg == 80 and res.reason is None
    assert all(isinstance(p, int) for p in res.pulses)
    exact = forward_kinematics_pulses(res.pulses_exact, profile=JETARM)
    assert np.linalg.norm(exact.position - target) < 1e-9 and exact.pitch_deg == pytest.approx(80)
    rounded = forward_kinematics_pulses(res.pulses, profile=JETARM)
    assert np.linalg.norm(rounded.position - target) < 1e-3  # the best floor/ceil choice of the pulses
    plain = set_pose_target(target, 80, (-90, 90), 1, HOME, fk_rounding=False, profile=JETARM)
    assert plain.pulses == tuple(round_pulses(np.array(res.pulses_exact), profile=JETARM).tolist())


def test_named_poses_come_back_unchanged():
    for pose in (JETARM.poses.observation, JETARM.poses.home):
        fk = forward_kinematics_pulses(pose, profile=JETARM)
        res = set_pose_target(fk.position, fk.pitch_deg, (-90, 90), 1, pose, profile=JETARM)
        assert res.pulses == tuple(pose)
        assert res.variation == 0


def test_unreachable_targets_carry_their_reason_and_no_pulses():
    far = set_pose_target((0.6, 0.0, 0.1), 80, (-90, 90), 1, HOME, profile=JETARM)
    assert (far.reachable, far.pulses, far.reason) == (False, None, REASON_OUT_OF_REACH)
    below = set_pose_target((0.15, 0.0, -0.01), 80, (-90, 90), 1, HOME, profile=JETARM)
    assert (below.reachable, below.pulses, below.reason) == (False, None, REASON_BELOW_TABLE)
    # on the base axis above the shoulder: the wrist could get there, the joints cannot
    limit = set_pose_target((0.0, 0.0, 0.2), 80, (-90, 90), 1, HOME, profile=JETARM)
    assert (limit.reachable, limit.pulses, limit.reason) == (False, None, REASON_JOINT_LIMIT)
    assert ik_batch((0.0, 0.0, 0.2), search_pitches(80, (-90, 90), 1), profile=JETARM).reachable.any()


def test_roll_is_its_own_argument():
    res = set_pose_target((0.15, 0.0, 0.03), 80, (-90, 90), 1, HOME, roll=30.0, profile=JETARM)
    assert res.angles_deg[4] == pytest.approx(30.0)
    assert res.pulses[4] == 625  # 500 + 30 / 0.24
    res1 = set_pose_target((0.15, 0.0, 0.03), 80, (-90, 90), 1, HOME, profile=JETARM)
    assert res1.pulses[4] == 500  # not 1 degree: the vendor's resolution-as-roll bug is not copied


@settings(max_examples=150, deadline=None)
@given(st.tuples(*(st.floats(float(lo), float(hi)) for lo, hi in zip(LOWER, UPPER, strict=True))),
       st.lists(st.integers(0, 1000), min_size=5, max_size=5))
def test_round_trip_on_random_reachable_targets(angles, current):
    pos, pitch = fk_position_pitch(np.array(angles), profile=JETARM)
    if pos[2] < 0 or not -90 <= pitch <= 90:
        return
    res = set_pose_target(pos, float(pitch), (-90, 90), 1, current, profile=JETARM)
    if not res.reachable:  # only the fold-over representation can be missing at this exact pitch
        if res.reason in REASONS.values():  # or every pose of the search collides, this one too
            assert collision_reason(angles, JETARM) is not None
        else:
            assert res.reason == REASON_JOINT_LIMIT or res.reason == REASON_OUT_OF_REACH
        return
    fk = forward_kinematics_pulses(res.pulses_exact, profile=JETARM)
    assert np.linalg.norm(fk.position - pos) < 1e-7  # 0.1 micrometre; the requirement is 0.1 mm
    # the integer pulses sent: never further from the target than plain rounding, and within a millimetre
    err_int = np.linalg.norm(forward_kinematics_pulses(res.pulses, profile=JETARM).position - pos)
    nearest = round_pulses(np.array(res.pulses_exact), JETARM)
    err_nearest = np.linalg.norm(forward_kinematics_pulses(nearest, JETARM).position - pos)
    assert err_int <= err_nearest + 1e-12 and err_int < 1e-3
    lo, hi = integer_pulse_bounds(profile=JETARM)
    assert all(lo[i] <= p <= hi[i] for i, p in enumerate(res.pulses))
    assert JETARM.within_limits(JETARM.angles_deg(res.pulses))


def test_rounding_stays_inside_servo_range_and_limits():
    # exact pulses just beyond 0 / 1000 within the 0.2 degree tolerance round to the range's ends
    assert round_pulses(np.array([-0.8, 875.8, 1000.7, 41.2, 500.4]), JETARM).tolist() == [0, 875, 1000, 41, 500]


def test_service_handler_mirrors_the_vendor_fields():
    req = SetPoseTargetRequest(position=[0.1655, 0.009, 0.015], pitch=80, pitch_range=[-90, 90], resolution=1,
                               duration=1.5)
    resp = handle_set_pose_target(req, HOME, profile=JETARM)
    direct = set_pose_target(req.position, 80, (-90, 90), 1, HOME, profile=JETARM)
    assert resp.success and resp.pulse == list(direct.pulses) and resp.current_pulse == HOME
    assert resp.rpy == pytest.approx([0.0, 80.0, direct.yaw_deg])
    assert resp.min_variation == sum(abs(a - b) for a, b in zip(resp.pulse, HOME, strict=True))
    bad = handle_set_pose_target(SetPoseTargetRequest([0.6, 0, 0.1], 80, [-90, 90], 1, 1.0), HOME, profile=JETARM)
    assert not bad.success and bad.pulse == [] and bad.reason == REASON_OUT_OF_REACH


def test_fk_rounding_takes_the_floor_ceil_choice_closest_to_the_target():
    rng = np.random.default_rng(9)
    lo, hi = integer_pulse_bounds(JETARM)
    for _ in range(300):
        exact = rng.uniform(lo - 0.4, hi + 0.4)
        target = rng.uniform([-0.3, -0.3, 0.0], [0.3, 0.3, 0.3])
        got = integer_pulses_nearest_fk(exact, target, JETARM)
        assert got[0] == np.clip(np.rint(exact[0]), lo[0], hi[0]) and got[4] == np.clip(np.rint(exact[4]), lo[4], hi[4])
        choices = [(got[0], a, b, c, got[4]) for a in np.clip(np.floor(exact[1]) + [0, 1], lo[1], hi[1])
                   for b in np.clip(np.floor(exact[2]) + [0, 1], lo[2], hi[2])
                   for c in np.clip(np.floor(exact[3]) + [0, 1], lo[3], hi[3])]
        assert got in choices
        # the distance in the plane the rounded base turns to, from the FK of every choice
        pos, _ = fk_position_pitch(JETARM.angles_deg(np.array(choices, dtype=float)), JETARM)
        yaw = np.radians(JETARM.angles_deg(np.array(got, dtype=float))[0])
        r_t = target[0] * np.cos(yaw) + target[1] * np.sin(yaw)
        d = (pos[:, 0] * np.cos(yaw) + pos[:, 1] * np.sin(yaw) - r_t) ** 2 + (pos[:, 2] - target[2]) ** 2
        assert d[choices.index(got)] <= d.min() + 1e-15


def test_a_reachable_answer_is_an_ordinary_result():
    res = set_pose_target((0.2, 0.05, 0.02), 80, (-90, 90), 1, HOME, profile=JETARM)
    built = PoseTargetResult(True, res.pulses, res.pitch_deg, None, res.angles_deg[4], res.angles_deg[0],
                             res.angles_deg, res.pulses_exact, res.variation, res.pitches_tried, res.solutions)
    assert res == built and repr(res) == repr(built) and hash(res) == hash(built) and vars(res) == vars(built)
    assert dataclasses.replace(res, reason="x").reason == "x"
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.pulses = None


def test_a_search_seen_before_is_still_checked_and_answered_alike():
    a = set_pose_target((0.2, 0.05, 0.02), 80, [-90, 90], 1, HOME, profile=JETARM)
    assert set_pose_target((0.2, 0.05, 0.02), 80.0, (-90.0, 90.0), 1.0, HOME, profile=JETARM) == a
    assert set_pose_target((0.2, 0.05, 0.02), 80, np.array([-90.0, 90.0]), 1, HOME, profile=JETARM) == a
    # bounds given once only (a generator), in a search not seen before
    once = set_pose_target((0.2, 0.05, 0.02), 80, (v for v in (-89.5, 89.5)), 1, HOME, profile=JETARM)
    assert once == set_pose_target((0.2, 0.05, 0.02), 80, (-89.5, 89.5), 1, HOME, profile=JETARM)
    for bad in [(90, -90), (-90,), "ab", None]:
        with pytest.raises(ConfigError):
            set_pose_target((0.2, 0.05, 0.02), 80, bad, 1, HOME, profile=JETARM)


def test_the_written_out_fk_rounding_is_the_loop():
    # the usual case written out, the loop for joints at their limits and equal distances: the same answers
    rounding = _rounding(JETARM)
    lo, hi = integer_pulse_bounds(JETARM)
    rng = np.random.default_rng(12)
    exact = rng.uniform(lo - 1.5, hi + 1.5, size=(20000, 5))
    exact[::3, 1:4] = rng.choice([lo[1:4] - 0.3, lo[1:4] + 0.4, hi[1:4] - 0.6, hi[1:4] + 0.2], size=len(exact[::3]))
    exact[1::7] = np.floor(exact[1::7])  # whole pulses
    targets = rng.uniform([-0.3, -0.3, 0.0], [0.3, 0.3, 0.3], size=(len(exact), 3))
    for e, t in zip(exact.tolist(), targets.tolist(), strict=True):
        p1 = int(np.clip(np.rint(e[0]), lo[0], hi[0]))
        p5 = int(np.clip(np.rint(e[4]), lo[4], hi[4]))
        yaw = np.radians(JETARM.angles_deg(np.array([p1, 500, 500, 500, p5], dtype=float))[0])
        r_t = t[0] * np.cos(yaw) + t[1] * np.sin(yaw)
        assert rounding(*e, *t) == rounding.looped(p1, p5, float(r_t), t[2] - JETARM.links.base_height, *e[1:4])


@pytest.mark.parametrize("name", ["jetarm", "jetarm_rail"])
def test_the_screened_fk_rounding_is_the_written_out_one(name):
    # the rounding computes exactly only the candidates its first-order estimates cannot rule out: the same
    # answers as computing all eight, on exact pulses whose tool point is the target (the search's case), on
    # targets at an integer pose's tool point (one distance 0), on half pulses and on unrelated targets
    profile = get_profile(name)
    rounding = _rounding(profile)
    lo, hi = integer_pulse_bounds(profile)
    rng = np.random.default_rng(21)
    exact = rng.uniform(lo + 0.5, hi - 0.5, size=(20000, 5))
    exact[1::5, 1:4] = np.floor(exact[1::5, 1:4]) + 0.5
    targets, _ = fk_position_pitch(profile.angles_deg(exact), profile)
    targets[2::5] = fk_position_pitch(profile.angles_deg(np.floor(exact[2::5])), profile)[0]
    targets[3::5] = rng.uniform([-0.3, -0.3, 0.0], [0.3, 0.3, 0.3], size=targets[3::5].shape)
    for e, t in zip(exact.tolist(), targets.tolist(), strict=True):
        assert rounding(*e, *t) == rounding.written_out(*e, *t)
    # and the screen does rule candidates out: it takes far fewer cosines than the eight candidates' twelve
    scope, calls = rounding.__globals__, []
    cos = scope["cos"]
    scope["cos"] = lambda a: calls.append(a) or cos(a)
    try:
        for e, t in zip(exact[:2000].tolist(), targets[:2000].tolist(), strict=True):
            rounding(*e, *t)
        screened = len(calls)
        calls.clear()
        for e, t in zip(exact[:2000].tolist(), targets[:2000].tolist(), strict=True):
            rounding.written_out(*e, *t)
    finally:
        scope["cos"] = cos
    assert len(calls) == 12 * 2000 and screened < 5 * 2000
