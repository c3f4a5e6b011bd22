import numpy as np
import pytest

from armsight.errors import ConfigError, UnreachableError
from armsight.robot.kinematics import fk_position_pitch, forward_kinematics_pulses
from armsight.robot.pose_target import set_pose_target
from armsight.robot.profile_registry import get_profile
from armsight.robot.trajectory import (
    RATE_HZ,
    Segment,
    bus_moves,
    min_jerk,
    min_jerk_velocity,
    plan_cartesian,
    plan_joint,
    play,
)

JETARM = get_profile("jetarm")

OBS = list(JETARM.poses.observation)
HOME = list(JETARM.poses.home)
PICK = [0.1655, 0.009, 0.015]


def test_min_jerk_profile_endpoints_and_velocity():
    tau = np.linspace(0, 1, 2001)
    s, v = min_jerk(tau), min_jerk_velocity(tau)
    assert s[0] == 0 and s[-1] == 1 and (np.diff(s) >= 0).all()
    assert v[0] == 0 and v[-1] == 0 and v.max() == pytest.approx(1.875)
    assert np.allclose(np.gradient(s, tau), v, atol=1e-5)


def test_cartesian_plan_endpoints_are_exact():
    plan = plan_cartesian(OBS, PICK, 80.0, 1.5, profile=JETARM)
    assert plan.pulses[0].tolist() == OBS and np.array_equal(plan.pulses_exact[0], OBS)
    end = forward_kinematics_pulses(plan.pulses_exact[-1], profile=JETARM)
    assert np.linalg.norm(end.position - PICK) < 1e-12 and end.pitch_deg == pytest.approx(80.0)
    assert np.allclose(plan.positions[-1], PICK) and plan.pitches_deg[-1] == 80.0
    # the last segment sends exactly what the pose-target service would answer from the previous waypoint
    direct = set_pose_target(PICK, 80.0, (80.0, 80.0), 1.0, plan.pulses_exact[-2], profile=JETARM)
    assert plan.segments()[-1].pulses == direct.pulses
    assert sum(s.duration_s for s in plan.segments()) == pytest.approx(1.5)
    assert len(plan.segments()) == int(1.5 * RATE_HZ)


def test_cartesian_plan_follows_a_straight_line_with_smooth_velocity():
    plan = plan_cartesian(OBS, PICK, 80.0, 2.0, profile=JETARM)
    pos, _ = fk_position_pitch(JETARM.angles_deg(plan.pulses_exact), profile=JETARM)
    start, goal = pos[0], np.array(PICK)
    # every waypoint lies on the segment from start to goal
    d = (goal - start) / np.linalg.norm(goal - start)
    off = (pos - start) - ((pos - start) @ d)[:, None] * d
    assert np.abs(off).max() < 1e-9
    v = np.linalg.norm(np.diff(pos, axis=0), axis=1) / np.diff(plan.times_s)
    # zero at both ends, continuous in between (no jump bigger than a small part of the peak)
    assert v[0] < 1e-3 * v.max() and v[-1] < 1e-3 * v.max()
    assert np.abs(np.diff(v)).max() < 0.15 * v.max()
    # and the joints too
    w = np.abs(np.diff(JETARM.angles_deg(plan.pulses_exact), axis=0)).max(axis=1) / np.diff(plan.times_s)
    assert w[0] < 1e-2 * w.max() and w[-1] < 1e-2 * w.max()


def test_cartesian_plan_with_pitch_search_matches_the_exact_pitch_one_when_reachable():
    a = plan_cartesian(OBS, PICK, 80.0, 1.0, profile=JETARM)
    b = plan_cartesian(OBS, PICK, 80.0, 1.0, pitch_range=(-90, 90), profile=JETARM)
    assert np.allclose(a.pulses_exact, b.pulses_exact)


def test_unreachable_waypoint_refuses_the_whole_move_before_anything_moves():
    bus = FakeBus()
    with pytest.raises(UnreachableError, match="nothing was moved"):
        plan = plan_cartesian(OBS, [0.6, 0.0, 0.1], 80.0, 1.0, profile=JETARM)
        play(plan.segments(), bus, FakeClock(), profile=JETARM)
    with pytest.raises(UnreachableError, match="below the table"):
        plan_cartesian(OBS, [0.2, 0.0, -0.02], 80.0, 1.0, profile=JETARM)
    assert bus.moves == []


def test_too_fast_a_move_is_refused():
    with pytest.raises(UnreachableError, match="deg/s"):
        plan_cartesian(OBS, [0.0, 0.2, 0.05], 80.0, 0.1, profile=JETARM)
    plan_cartesian(OBS, [0.0, 0.2, 0.05], 80.0, 0.1, max_joint_speed_deg_s=float("inf"), profile=JETARM)


def test_joint_plan_endpoints_and_shapes():
    plan = plan_joint(OBS, HOME, 1.0, gripper=200, profile=JETARM)
    assert plan.pulses[0].tolist() == OBS and plan.pulses[-1].tolist() == HOME
    segs = plan.segments()
    assert len(segs) == 50 and all(len(s.pulses) == 6 and s.pulses[5] == 200 for s in segs)
    assert segs[-1].pulses[:5] == tuple(HOME)
    v = np.abs(np.diff(plan.pulses_exact, axis=0)).max(axis=1)
    assert v[0] < 0.01 * v.max() and v[-1] < 0.01 * v.max()
    linear = plan_joint(OBS, HOME, 1.0, shape="linear", profile=JETARM)
    assert linear.segments() == [Segment(1.0, tuple(HOME))]


def test_joint_plan_refuses_bad_targets():
    with pytest.raises(ConfigError):
        plan_joint(OBS, [500, 500, 500, 500], 1.0, profile=JETARM)
    with pytest.raises(ConfigError):
        plan_joint(OBS, [500, 500, 500, 500, 1200], 1.0, profile=JETARM)
    with pytest.raises(UnreachableError):
        # j2 at pulse 50 is +18 degrees, above its 0 limit
        plan_joint(OBS, [500, 50, 500, 500, 500], 1.0, profile=JETARM)
    with pytest.raises(ConfigError):
        plan_joint(OBS, HOME, 0.0, profile=JETARM)


class FakeBus:
    def __init__(self):
        self.moves = []

    def move(self, duration_s, targets):
        self.moves.append((duration_s, list(targets)))

    def read_positions(self, servo_ids):
        return {}

    def stop(self):
        pass


class FakeClock:
    def __init__(self):
        self.t = 0.0

    def now(self):
        return self.t

    def sleep(self, seconds):
        self.t += seconds


def test_segments_drive_a_servo_bus():
    plan = plan_joint(OBS, HOME, 0.5, gripper=540, profile=JETARM)
    bus, clock = FakeBus(), FakeClock()
    play(plan.segments(), bus, clock, profile=JETARM)
    assert len(bus.moves) == 25 and clock.t == pytest.approx(0.5)
    assert bus.moves[-1] == (pytest.approx(0.02), [(1, 500), (2, 560), (3, 130), (4, 115), (5, 500), (10, 540)])
    assert bus_moves(plan.segments(), profile=JETARM) == bus.moves
