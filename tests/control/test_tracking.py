import math

import numpy as np
import pytest

from armsight.control.pid import KCF_TRACKING_GAINS, TAG_TRACKING_GAINS
from armsight.control.tracking import ArmTracker, TrackerSettings
from armsight.robot.ik import solve_ik
from armsight.robot.kinematics import forward_kinematics_pulses
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")

HOME = JETARM.poses.home
SIZE = (640, 480)


def ik_solver(position, pitch, pitch_range, resolution, current):
    """The pitch search in its simplest form, for these tests (the app uses /kinematics/set_pose_target)."""
    for d in np.arange(0.0, max(pitch_range[1] - pitch, pitch - pitch_range[0]) + 1e-9, resolution):
        for p in (pitch + d, pitch - d) if d else (pitch,):
            if pitch_range[0] <= p <= pitch_range[1]:
                sols = solve_ik(position, p, profile=JETARM)
                if len(sols):
                    pulses = JETARM.pulses(sols)
                    best = pulses[np.argmin(np.abs(pulses - np.asarray(current)).sum(axis=1))]
                    return [int(round(v)) for v in best]
    return None


def never(*_args):
    return None


def test_centred_target_holds_still():
    t = ArmTracker(HOME, ik_solver, profile=JETARM)
    cmd = t.step((320, 240), SIZE, now=0.0)
    assert cmd.pulses[0] == 500
    assert np.abs(np.array(cmd.pulses) - np.array(HOME)).max() <= 1


def test_target_right_turns_the_base_right_by_the_course_gain():
    t = ArmTracker(HOME, ik_solver, TrackerSettings(gains=TAG_TRACKING_GAINS), profile=JETARM)
    cmd = t.step((320 + 100, 240), SIZE, now=0.0)
    # output = P (SetPoint - feedback) = 0.092 * -100 pulses, added to the base
    assert t.base == pytest.approx(500 - 9.2)
    assert cmd.pulses[0] == 491
    assert cmd.error_px == (100.0, 0.0)


def test_target_below_pulls_the_reach_in():
    t = ArmTracker(HOME, ik_solver, TrackerSettings(gains=KCF_TRACKING_GAINS), profile=JETARM)
    r0 = t.reach
    cmd = t.step((320, 240 + 100), SIZE, now=0.0)
    assert t.reach == pytest.approx(r0 - 0.006)
    pose = forward_kinematics_pulses(cmd.pulses, profile=JETARM)
    assert math.hypot(*pose.position[:2]) == pytest.approx(r0 - 0.006, abs=0.002)
    assert pose.position[2] == pytest.approx(t.height, abs=0.002)  # the tool height is kept


def test_unreachable_moves_the_base_only():
    t = ArmTracker(HOME, never, profile=JETARM)
    cmd = t.step((0, 0), SIZE, now=0.0)
    assert not cmd.reached
    assert cmd.pulses[1:] == tuple(HOME[1:])
    assert cmd.pulses[0] > 500


def test_base_and_reach_stay_inside_their_ranges():
    s = TrackerSettings()
    t = ArmTracker(HOME, ik_solver, s, profile=JETARM)
    for k in range(2000):
        t.step((640, 0), SIZE, now=k / 30)
    assert t.base == s.base_pulse_range[0]
    assert t.reach == pytest.approx(s.reach_range_m[1])


def test_closed_loop_on_a_still_target_converges():
    # a crude camera: the target's pixel offset shrinks as the base and reach move toward it
    t = ArmTracker(HOME, ik_solver, profile=JETARM)
    target_base, target_reach = 540.0, t.reach + 0.02
    px_per_pulse, px_per_m = 1.8, 2000.0
    for k in range(200):
        x = 320 - (target_base - t.base) * px_per_pulse
        y = 240 - (target_reach - t.reach) * px_per_m
        t.step((x, y), SIZE, now=k / 30)
    assert t.base == pytest.approx(target_base, abs=0.5)
    assert t.reach == pytest.approx(target_reach, abs=5e-4)


def test_height_mode_moves_the_tool_up_and_down_inside_the_courses_range():
    start = [500, 676, 204, 154, 500]  # tool near (0.13, 0, 0.25), looking forward and a little down
    t = ArmTracker(start, ik_solver, TrackerSettings(y_axis="height"), profile=JETARM)
    z0, r0 = t.height, t.reach
    cmd = t.step((320, 240 - 100), SIZE, now=0.0)  # target above centre: raise the tool
    assert t.height == pytest.approx(z0 + 0.008)
    pose = forward_kinematics_pulses(cmd.pulses, profile=JETARM)
    assert pose.position[2] == pytest.approx(z0 + 0.008, abs=0.002)
    assert math.hypot(*pose.position[:2]) == pytest.approx(r0, abs=0.002)
    for k in range(1, 500):
        t.step((320, 0), SIZE, now=k / 30)
    assert t.height == pytest.approx(0.30)
    for k in range(500, 1000):
        t.step((320, 480), SIZE, now=k / 30)
    assert t.height == pytest.approx(0.23)
