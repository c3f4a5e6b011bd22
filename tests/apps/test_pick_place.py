import numpy as np
import pytest

from armsight.apps.base import App, AppContext
from armsight.apps.pick_place import (
    CARRY_CLEAR_Z,
    FRESH_STATE_WAIT_S,
    Manipulator,
    Pose,
    blend_fraction,
    roll_for_finger_yaw,
    servo_seconds,
)
from armsight.graph import Graph, ManualClock
from armsight.graph.messages import Header, ServoState, ServoStateList
from armsight.robot.kinematics import forward_kinematics_pulses, tool_rotation
from armsight.robot.pose_target import set_pose_target
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")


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


def test_servo_seconds_is_the_slowest_servo_at_top_speed():
    # 300 deg/s, 0.24 deg per pulse: 125 pulses take 0.1 s; servos not read back are left out.
    start = {1: 500.0, 2: 500.0, 10: 200.0}
    assert servo_seconds(start, [(1, 625), (2, 450)], JETARM) == pytest.approx(0.1)
    assert servo_seconds(start, [(10, 450)], JETARM) == pytest.approx(0.2)
    assert servo_seconds(start, [(3, 900)], JETARM) == 0.0


def _pulses(p):
    res = set_pose_target(list(p), 90.0, (45.0, 90.0), 1.0, current_pulses=list(JETARM.poses.observation),
                          profile=JETARM)
    assert res.reachable
    return np.array(res.pulses_exact)


def test_the_carry_starts_once_the_lift_is_high_enough_and_stays_so():
    start, lift, transit = _pulses((0.16, 0.0, 0.06)), _pulses((0.16, 0.0, 0.12)), _pulses((0.0, 0.23, 0.12))
    f = blend_fraction(start, lift, transit, JETARM)
    assert 0.0 < f < 1.0
    at = start + f * (lift - start)
    for t in np.linspace(0.0, 1.0, 25):
        assert forward_kinematics_pulses(at + t * (transit - at), JETARM).position[2] >= CARRY_CLEAR_Z - 1e-9
    # Never higher than the lift goes: no blending at all.
    assert blend_fraction(start, lift, transit, JETARM, clear_z=0.2) == 1.0


BEFORE, GRASP = (500, 420, 170, 160, 500), (500, 406, 132, 212, 500)


def _waiting_for_the_grasp(ramp_s: float, first: tuple[float, tuple[int, ...]]):
    """An app whose last ramp (``ramp_s`` long) went to GRASP, the latest state it holds ``first`` (stamp,
    goals), its check's wait (fresh_state) begun at 1.0; returns a way to hand it states."""
    clock = ManualClock(1.0)
    app = App(Graph(clock), AppContext(profile=JETARM), "a")

    def deliver(t: float, goals: tuple[int, ...], positions: tuple[int, ...] | None = None) -> None:
        app._on_servo_state(ServoStateList(Header.at(t), [
            ServoState(id=i, goal=g, position=p)
            for i, g, p in zip(JETARM.arm_servo_ids, goals, positions or goals, strict=True)]))

    deliver(*first)
    (ready,) = Manipulator(app).fresh_state(sent_to=Pose(GRASP, 90.0), ramp_s=ramp_s)

    def state(t: float, goals: tuple[int, ...], positions: tuple[int, ...] | None = None) -> bool:
        """A servo state stamped ``t`` arrives (this side's clock there too); whether the wait is over."""
        deliver(t, goals, positions)
        clock._t = max(clock._t, t)
        return ready()

    return state


def test_the_grasp_check_waits_for_the_ramp_to_end_where_the_controller_is():
    # Over a network the last ramp (0.1 s) reaches the servo controller late: its states still carry the move
    # before as their goals; then the ramp's, first stamped 1.05; the ramp ends there at 1.15.
    state = _waiting_for_the_grasp(0.1, (0.9, BEFORE))
    assert not state(1.00, BEFORE) and not state(1.01, BEFORE)  # two fresh states did once end the wait
    assert not state(1.05, GRASP, BEFORE) and not state(1.10, GRASP, (500, 410, 140, 200, 500))
    assert state(1.15, GRASP)


def test_in_one_process_the_grasp_check_waits_for_the_fresh_states_only():
    # The controller had the ramp at once (its goals since 0.88) and the wait began after the ramp and the
    # settling: two fresh states, as ever.
    state = _waiting_for_the_grasp(0.1, (0.88, GRASP))
    assert not state(1.00, GRASP)
    assert state(1.01, GRASP)


def test_the_grasp_check_gives_up_waiting_for_a_ramp_that_never_shows():
    state = _waiting_for_the_grasp(0.1, (0.9, BEFORE))
    assert not state(1.0, BEFORE) and not state(1.2, BEFORE)
    assert state(1.0 + FRESH_STATE_WAIT_S, BEFORE)
