"""Timed pulse segments for the servo bus: Cartesian (minimum-jerk, IK at 50 Hz) and joint-space moves.

A plan is a list of waypoints, the first being where the arm is; each later waypoint becomes one
:class:`Segment`, a bus move of ``duration_s`` to integer ``pulses`` (servos 1..5, optionally the gripper
as a sixth). The bus servos ramp linearly inside a segment, so a 50 Hz chain of segments follows the
planned profile closely.

The Cartesian move is the vendor's smooth variant: the tool point (and pitch and roll) follow a quintic
minimum-jerk profile ``s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5`` from the current pose to the target, with
IK at every waypoint. Every waypoint is solved before the plan is returned; one unreachable waypoint
refuses the whole move with :class:`UnreachableError`, so nothing ever starts moving toward a pose it
cannot finish. The same happens when a waypoint would need a joint to turn faster than the servos can
(an elbow flipping between branches, the base swinging round near the base axis).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from armsight.errors import ConfigError, UnreachableError
from armsight.robot.ik import arm_constants, ik_batch
from armsight.robot.kinematics import fk_position_pitch
from armsight.robot.pose_target import (
    REASON_BELOW_TABLE,
    REASON_JOINT_LIMIT,
    REASON_OUT_OF_REACH,
    TABLE_Z,
    integer_pulses_nearest_fk,
    set_pose_target,
)
from armsight.robot.profile import RobotProfile
from armsight.robot.servo_bus import ServoBus

RATE_HZ = 50.0


@dataclass(frozen=True)
class Segment:
    """One bus move: every listed servo ramps to its pulse over ``duration_s``. ``pulses`` are for servos
    1..5 and, when there are six, the gripper (servo 10)."""

    duration_s: float
    pulses: tuple[int, ...]

    def servo_ids(self, profile: RobotProfile) -> tuple[int, ...]:
        ids = profile.arm_servo_ids
        if len(self.pulses) == len(ids) + 1:
            return (*ids, profile.gripper.servo_id)
        if len(self.pulses) != len(ids):
            raise ConfigError("a segment holds 5 arm pulses and optionally the gripper's", key="pulses",
                              value=list(self.pulses))
        return ids

    def targets(self, profile: RobotProfile) -> list[tuple[int, int]]:
        """``[(servo_id, pulse), ...]`` as ``ServoBus.move`` takes them."""
        return list(zip(self.servo_ids(profile), self.pulses, strict=True))


def min_jerk(tau: np.ndarray | float) -> np.ndarray:
    """Quintic minimum-jerk progress s(tau) on [0, 1]: s(0) = 0, s(1) = 1, zero velocity and acceleration
    at both ends."""
    t = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
    return t * t * t * (10.0 + t * (-15.0 + 6.0 * t))


def min_jerk_velocity(tau: np.ndarray | float) -> np.ndarray:
    """ds/dtau of :func:`min_jerk`: 30 tau^2 (1 - tau)^2."""
    t = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
    return 30.0 * t * t * (1.0 - t) ** 2


@dataclass(frozen=True)
class Plan:
    """Waypoints of a move. Row 0 is the start (the current pulses); the last row is the target.

    ``pulses_exact`` (n+1, 5) unrounded, ``pulses`` (n+1, 5) the integers sent; for a Cartesian plan also the
    planned tool ``positions`` (n+1, 3) and ``pitches_deg`` (n+1,).
    """

    times_s: np.ndarray
    pulses_exact: np.ndarray
    pulses: np.ndarray
    positions: np.ndarray | None = None
    pitches_deg: np.ndarray | None = None
    gripper: int | None = None

    @property
    def duration_s(self) -> float:
        return float(self.times_s[-1])

    def segments(self) -> list[Segment]:
        """One segment per waypoint after the start, each lasting the time since the previous one."""
        dts = np.diff(self.times_s)
        extra = () if self.gripper is None else (int(self.gripper),)
        return [Segment(float(dt), tuple(int(v) for v in row) + extra)
                for dt, row in zip(dts, self.pulses[1:], strict=True)]


def _steps(duration_s: float, rate_hz: float) -> int:
    if not (math.isfinite(duration_s) and duration_s > 0.0):
        raise ConfigError("a move needs a positive duration in seconds", key="duration", value=duration_s)
    if not (math.isfinite(rate_hz) and rate_hz > 0.0):
        raise ConfigError("the waypoint rate must be positive", key="rate_hz", value=rate_hz)
    # Never shorter steps than 1 / rate: the board would stretch a move shorter than 20 ms anyway.
    return max(1, int(math.floor(duration_s * rate_hz + 1e-9)))


def _arm_pulses(pulses, profile: RobotProfile, key: str) -> np.ndarray:
    p = np.asarray(pulses, dtype=float).reshape(-1)
    if p.shape != (len(profile.joints),) or not np.isfinite(p).all():
        raise ConfigError(f"expected {len(profile.joints)} pulses for servos {list(profile.arm_servo_ids)}",
                          key=key, value=np.asarray(pulses).tolist())
    for j, v in zip(profile.joints, p, strict=True):
        if not j.pulse_in_range(v):
            raise ConfigError(f"pulses must lie in {j.pulse_min}..{j.pulse_max}", key=key, value=p.tolist())
    return p


def _check_gripper(gripper: int | None, profile: RobotProfile) -> int | None:
    if gripper is None:
        return None
    g = profile.gripper
    if not g.pulse_in_range(int(gripper)):
        raise ConfigError(f"gripper pulse must lie in {g.pulse_min}..{g.pulse_max}", key="gripper", value=gripper)
    return int(gripper)


def _check_speed(times_s: np.ndarray, pulses_exact: np.ndarray, max_deg_s: float | None,
                 profile: RobotProfile) -> None:
    if max_deg_s is None or len(times_s) < 2:
        return
    angles = profile.angles_deg(pulses_exact)
    speed = np.abs(np.diff(angles, axis=0)) / np.diff(times_s)[:, None]
    k, j = np.unravel_index(int(np.argmax(speed)), speed.shape)
    if speed[k, j] > max_deg_s:
        raise UnreachableError(
            f"joint j{j + 1} would turn at {speed[k, j]:.0f} deg/s between waypoints {k} and {k + 1} (the "
            f"servos manage {max_deg_s:.0f}); give the move more time or another path; nothing was moved")


def plan_joint(current_pulses, target_pulses, duration_s: float, *, rate_hz: float = RATE_HZ,
               shape: str = "min_jerk", gripper: int | None = None, profile: RobotProfile) -> Plan:
    """Joint-space move from the current to the target pulses of servos 1..5.

    ``shape="min_jerk"``: waypoints at ``rate_hz`` along the quintic profile (smooth start and stop);
    ``shape="linear"``: a single segment (the servos ramp linearly on their own).
    """
    start = _arm_pulses(current_pulses, profile, "current_pulses")
    goal = _arm_pulses(target_pulses, profile, "target_pulses")
    if not bool(profile.within_limits(profile.angles_deg(goal))):
        raise UnreachableError(f"target pulses {goal.tolist()} are outside the joint limits "
                               f"({REASON_JOINT_LIMIT}); nothing was moved")
    gripper = _check_gripper(gripper, profile)
    if shape not in ("min_jerk", "linear"):
        raise ConfigError("shape must be 'min_jerk' or 'linear'", key="shape", value=shape)
    n = _steps(duration_s, rate_hz) if shape == "min_jerk" else (_steps(duration_s, 1.0) and 1)
    tau = np.arange(n + 1) / n
    exact = start + min_jerk(tau)[:, None] * (goal - start)
    exact[0], exact[-1] = start, goal
    ints = np.rint(exact).astype(int)
    return Plan(times_s=tau * duration_s, pulses_exact=exact, pulses=ints, gripper=gripper)


def plan_cartesian(current_pulses, target_position, target_pitch_deg: float, duration_s: float, *,
                   roll_deg: float | None = None, rate_hz: float = RATE_HZ,
                   pitch_range: tuple[float, float] | None = None, resolution: float = 1.0,
                   gripper: int | None = None, max_joint_speed_deg_s: float | None = None,
                   table_z: float = TABLE_Z, profile: RobotProfile) -> Plan:
    """Straight-line, minimum-jerk move of the tool point from where the arm is to ``target_position``.

    Pitch (and roll, which defaults to the current one) follow the same profile. With ``pitch_range`` None
    each waypoint is solved at exactly its interpolated pitch; with a range, each waypoint runs the pose-target
    search from its pitch (as the vendor's smooth service does). At every waypoint the solution closest to
    the previous waypoint is taken. Raises :class:`UnreachableError` before anything moves if a waypoint is
    unreachable or a joint would have to turn faster than ``max_joint_speed_deg_s`` (default: the
    profile's servo speed).
    """
    start = _arm_pulses(current_pulses, profile, "current_pulses")
    target = np.asarray(target_position, dtype=float).reshape(-1)
    if target.shape != (3,) or not np.isfinite(target).all():
        raise ConfigError("target position must be three finite numbers x, y, z in metres", key="position",
                          value=np.asarray(target_position).tolist())
    gripper = _check_gripper(gripper, profile)
    n = _steps(duration_s, rate_hz)
    a0 = profile.angles_deg(start)
    p0, pitch0 = fk_position_pitch(a0, profile)
    pitch0 = (float(pitch0) + 180.0) % 360.0 - 180.0  # FK may report the pitch a turn away
    pitch1 = float(target_pitch_deg)
    roll0 = float(a0[4])
    roll1 = roll0 if roll_deg is None else float(roll_deg)
    if not (math.isfinite(pitch1) and math.isfinite(roll1)):
        raise ConfigError("pitch and roll must be finite degrees", key="pitch", value=[pitch1, roll1])

    tau = np.arange(n + 1) / n
    s = min_jerk(tau)
    positions = p0 + s[:, None] * (target - p0)
    positions[-1] = target
    pitches = pitch0 + s * (pitch1 - pitch0)
    pitches[-1] = pitch1
    rolls = roll0 + s * (roll1 - roll0)

    below = np.nonzero(positions[1:, 2] < table_z)[0]
    if below.size:
        k = int(below[0]) + 1
        raise UnreachableError(f"waypoint {k}/{n} at {np.round(positions[k], 4).tolist()} is "
                               f"{REASON_BELOW_TABLE}; the move was refused, nothing was moved")

    exact = np.empty((n + 1, 5))
    exact[0] = start
    if pitch_range is None:
        batch = ik_batch(positions[1:], pitches[1:], rolls[1:], profile=profile)
        consts = arm_constants(profile)
        valid = batch.valid
        missing = np.nonzero(~valid.any(axis=-1))[0]
        if missing.size:
            k = int(missing[0])
            reason = REASON_JOINT_LIMIT if bool(batch.reachable[k]) else REASON_OUT_OF_REACH
            raise UnreachableError(
                f"waypoint {k + 1}/{n} at {np.round(positions[k + 1], 4).tolist()} pitch {pitches[k + 1]:.1f} "
                f"is unreachable ({reason}); the move was refused, nothing was moved")
        cand = consts.pulses(batch.angles_deg)  # (n, 2, 5)
        prev = start
        for k in range(n):
            cost = np.where(valid[k], np.abs(cand[k] - prev).sum(axis=-1), np.inf)
            prev = cand[k, int(np.argmin(cost))]
            exact[k + 1] = prev
    else:
        prev = start
        for k in range(1, n + 1):
            res = set_pose_target(positions[k], float(pitches[k]), pitch_range, resolution, prev,
                                  roll=float(rolls[k]), profile=profile, table_z=table_z)
            if not res.reachable:
                raise UnreachableError(
                    f"waypoint {k}/{n} at {np.round(positions[k], 4).tolist()} is unreachable ({res.reason}); "
                    "the move was refused, nothing was moved")
            prev = np.array(res.pulses_exact)
            exact[k] = prev
            pitches[k] = res.pitch_deg

    times = tau * duration_s
    limit = profile.max_speed_deg_per_s if max_joint_speed_deg_s is None else max_joint_speed_deg_s
    _check_speed(times, exact, limit, profile)
    # integer pulses as the pose-target service sends them: the rounding whose tool point is closest
    ints = np.empty((n + 1, 5), dtype=int)
    ints[0] = np.rint(start).astype(int)
    for k in range(1, n + 1):
        ints[k] = integer_pulses_nearest_fk(exact[k], positions[k], profile)
    return Plan(times_s=times, pulses_exact=exact, pulses=ints, positions=positions, pitches_deg=pitches,
                gripper=gripper)


def bus_moves(segments: Sequence[Segment],
              profile: RobotProfile) -> list[tuple[float, list[tuple[int, int]]]]:
    """The segments as ``(duration_s, [(servo_id, pulse), ...])`` moves, as ``ServoBus.move`` takes them."""
    return [(seg.duration_s, seg.targets(profile)) for seg in segments]


def play(segments: Sequence[Segment], bus: ServoBus, clock, profile: RobotProfile) -> None:
    """Send the segments one after another, waiting each one's duration on the given clock (the graph's or
    the simulator's; never the wall clock of this module)."""
    for seg in segments:
        bus.move(seg.duration_s, seg.targets(profile))
        clock.sleep(seg.duration_s)
