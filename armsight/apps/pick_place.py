"""The pick and place recipe of the course (jetarm.md), as plans solved up front and task steps.

Pick: approach 1 cm above the block's top, lower by 1 cm + 2 cm, close to 540, lift. Place: approach 3 cm
above the place position with the wrist turned, lower, open, rise 3 cm, gripper back to 200. Every pose of a
plan is solved by ``/kinematics/set_pose_target`` before the arm moves, so an unreachable block or place
position is refused without moving. The plans only sequence the kinematics service's answers: planning is a
task step that awaits them (``plan = yield from manipulator.plan_pick(...)``). The checks after a move
(``holding``, ``reached``) read the servo controller's latest state, which never waits.
"""

from __future__ import annotations

import math
from collections.abc import Generator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from armsight.apps.base import App
from armsight.config.catalogue import default_catalogue
from armsight.robot.kinematics import forward_kinematics_pulses
from armsight.robot.pose_target import set_pose_target
from armsight.robot.profile import RobotProfile

BLOCK_SIZE = default_catalogue().block_size  # the cubes' edge
APPROACH_ABOVE_TOP = 0.01  # the tool arrives this far above the block's top
GRASP_DEPTH = 0.02  # ... then lowers this far below the top (1 cm + 2 cm in all)
LIFT_HEIGHT = 0.12  # tool height while carrying: even a block held low clears a stack of three
PLACE_ABOVE = 0.03
PLACE_CLEARANCE = 0.003  # the held block's bottom this far above where it will rest, when let go
# Our choice, for a block with close neighbours: about 4, 3.6 and 3.4 cm between the fingers.
NARROW_OPEN_PULSES = (367, 400, 417)
# A gripper read back this close to its closed command holds nothing (on a cube the fingers stop at the
# cube's faces, far more open than the command).
EMPTY_MARGIN = 30
# Our choice (the course picks at 80): the tool as near vertical as the arm allows, so that tilted fingers
# never reach over a touching neighbour; the search steps down from 90 where vertical is out of reach.
GRASP_PITCH = 90.0
GRASP_PITCH_RANGE = (45.0, 90.0)
REACH_TOLERANCE = 0.005  # metres between the commanded and the read-back tool point at the grasp
FAST_DEG_PER_S = 160.0
SLOW_DEG_PER_S = 90.0


def roll_for_finger_yaw(finger_yaw_deg: float, base_yaw_deg: float, pitch_deg: float) -> float:
    """Wrist roll (degrees) that lays the fingers' closing axis (the tool's y axis) along the world yaw
    ``finger_yaw_deg`` with the tool at ``pitch_deg``; of the two equivalent rolls (the fingers are
    symmetric) the one nearest 0. Not folded by 90 degrees: which of a cube's two axes the fingers close
    along decides whether they touch its neighbours.

    The tool frame is R = Rz(yaw) Ry(pitch) Rx(roll); its y axis projects on the table along
    (sin(pitch) sin(roll), cos(roll)) turned by the base yaw.
    """
    phi = math.radians(finger_yaw_deg - base_yaw_deg)
    sp = math.sin(math.radians(pitch_deg))
    roll = math.degrees(math.atan2(math.cos(phi), sp * math.sin(phi)))
    return (roll + 90.0) % 180.0 - 90.0


@dataclass(frozen=True)
class Pose:
    pulses: tuple[int, ...]
    pitch: float


@dataclass(frozen=True)
class PickPlan:
    above: Pose
    grasp: Pose
    lift: Pose
    finger_yaw: float
    open_pulse: int | None = None  # the gripper's opening on the way down (None: wide open)


@dataclass(frozen=True)
class PlacePlan:
    transit: Pose  # above the place position at carrying height: the held block clears everything
    above: Pose
    release: Pose
    finger_yaw: float


def place_tool_heights(block_centre_z: float) -> tuple[float, float, float]:
    """Tool heights of a place whose block centre ends at ``block_centre_z``: carrying (transit), above the
    spot, and the release."""
    # Held GRASP_DEPTH below its top, the cube's centre is this far above the tool point.
    release = block_centre_z - (GRASP_DEPTH - BLOCK_SIZE / 2) + PLACE_CLEARANCE
    return max(LIFT_HEIGHT, release + PLACE_ABOVE), release + PLACE_ABOVE, release


def reachable_from(pulses: Sequence[int], p: Sequence[float], profile: RobotProfile) -> str | None:
    """None when the tool can reach ``p`` with the grasp pitch search, else the reason (no motion)."""
    res = set_pose_target(list(p), GRASP_PITCH, GRASP_PITCH_RANGE, 1.0, current_pulses=list(pulses),
                          profile=profile)
    return None if res.reachable else res.reason


class Manipulator:
    """Plans and runs picks and places for an :class:`App` through its kinematics client and servo topic."""

    def __init__(self, app: App) -> None:
        self.app = app
        self.profile = app.profile

    # ---- planning (no motion) ----------------------------------------------------------------------

    def _solve(self, p: Sequence[float], finger_yaw_deg: float | None) -> Generator[Any, Any, Pose | str]:
        """The tool at ``p`` as near vertical as the arm allows, the wrist turned so the fingers close along
        ``finger_yaw_deg`` (world); a reason string when unreachable."""
        first = yield self.app.solve_async(p, GRASP_PITCH, pitch_range=GRASP_PITCH_RANGE)
        if not first.success:
            return f"{first.message or 'unreachable'} at {tuple(round(v, 3) for v in p)}"
        if finger_yaw_deg is None:
            return Pose(tuple(first.pulses), first.pitch)
        # The roll that lays the fingers along the yaw depends on the pitch found; the roll does not change
        # where the tool is, so the second answer keeps the first one's pitch.
        roll = roll_for_finger_yaw(finger_yaw_deg, math.degrees(math.atan2(p[1], p[0])), first.pitch)
        resp = yield self.app.solve_async(p, first.pitch, pitch_range=(first.pitch, first.pitch), roll=roll)
        if not resp.success:
            return f"{resp.message or 'unreachable'} at {tuple(round(v, 3) for v in p)} with roll {roll:.0f}"
        return Pose(tuple(resp.pulses), resp.pitch)

    def plan_pick(self, block_centre: Sequence[float], finger_yaw_deg: float | None,
                  open_pulse: int | None = None) -> Generator[Any, Any, PickPlan | str]:
        """Poses to pick a cube whose centre is ``block_centre`` with the fingers closing along
        ``finger_yaw_deg`` (world); a reason string when any pose is unreachable."""
        x, y, zc = (float(v) for v in block_centre)
        top = zc + BLOCK_SIZE / 2
        poses = []
        for z in (top + APPROACH_ABOVE_TOP, top - GRASP_DEPTH, max(LIFT_HEIGHT, top + APPROACH_ABOVE_TOP)):
            poses.append((yield from self._solve((x, y, z), finger_yaw_deg)))
        for p in poses:
            if isinstance(p, str):
                return p
        above, grasp, lift = poses
        return PickPlan(above, grasp, lift, finger_yaw_deg or 0.0, open_pulse)  # type: ignore[arg-type]

    def plan_place(self, place_centre: Sequence[float], finger_yaw_deg: float | None = 0.0
                   ) -> Generator[Any, Any, PlacePlan | str]:
        """Poses to set a held cube down with its centre at ``place_centre``."""
        x, y, zc = (float(v) for v in place_centre)
        poses = []
        for z in place_tool_heights(zc):
            poses.append((yield from self._solve((x, y, z), finger_yaw_deg)))
        for p in poses:
            if isinstance(p, str):
                return p
        return PlacePlan(*poses, finger_yaw_deg or 0.0)  # type: ignore[arg-type]

    # ---- motion (task steps) -----------------------------------------------------------------------

    def _move(self, pose: Pose | Sequence[int], deg_per_s: float, minimum: float,
              gripper: int | None = None, settle: float = 0.05) -> Generator[float, None, None]:
        pulses = pose.pulses if isinstance(pose, Pose) else tuple(pose)
        d = self.app.move_duration(pulses, minimum=minimum, deg_per_s=deg_per_s)
        yield from self.app.go_to(pulses, d, gripper=gripper, settle=settle)

    def gripper(self, pulse: int, duration: float = 0.3, settle: float = 0.1) -> Generator[float, None, None]:
        self.app.move_gripper(duration, pulse)
        yield duration + settle

    def holding(self) -> bool:
        """The gripper reading says a cube is between the fingers: they stopped well short of their closed
        command, and well past open."""
        g = self.app.read_pulses().get(self.profile.gripper.servo_id)
        spec = self.profile.gripper
        return g is not None and spec.open_pulse + EMPTY_MARGIN < g < spec.cube_closed_pulse - EMPTY_MARGIN

    def reached(self, pose: Pose, tolerance: float = REACH_TOLERANCE) -> bool:
        """The arm, read back, put the tool where ``pose`` puts it: nothing stopped it on the way down."""
        now = self.app.arm_pulses()
        if now is None:
            return True
        err = forward_kinematics_pulses(now, self.profile).position - \
            forward_kinematics_pulses(list(pose.pulses), self.profile).position
        return bool(np.linalg.norm(err) <= tolerance)

    def pick(self, plan: PickPlan) -> Generator[float, None, str]:
        """Approach, lower, close, lift. Returns "held" (the gripper reads a cube after the lift), "slipped"
        (it closed on nothing), or "blocked" (a finger came down on something before the grasp height: the
        arm goes back up without closing)."""
        g = self.profile.gripper
        opening = g.open_pulse if plan.open_pulse is None else plan.open_pulse
        yield from self._move(plan.above, FAST_DEG_PER_S, 0.4, gripper=opening, settle=0.1)
        yield from self._move(plan.grasp, SLOW_DEG_PER_S, 0.35, settle=0.05)
        if not self.reached(plan.grasp):
            yield from self._move(plan.above, SLOW_DEG_PER_S, 0.3, settle=0.0)
            return "blocked"
        yield from self.gripper(self.profile.gripper.cube_closed_pulse, 0.3, 0.15)
        yield from self._move(plan.lift, SLOW_DEG_PER_S, 0.35, settle=0.05)
        return "held" if self.holding() else "slipped"

    def place(self, plan: PlacePlan) -> Generator[float, None, bool]:
        """Carry above the place position at carrying height, check the block is still held, lower, open,
        rise, gripper back to open, and back up to carrying height (the open fingers then pass over every
        placed block). Returns False, without lowering, when the block was lost on the way."""
        g = self.profile.gripper
        yield from self._move(plan.transit, FAST_DEG_PER_S, 0.5, settle=0.05)
        if not self.holding():
            yield from self.gripper(g.open_pulse, 0.25, 0.0)
            return False
        yield from self._move(plan.above, SLOW_DEG_PER_S, 0.2, settle=0.05)
        yield from self._move(plan.release, SLOW_DEG_PER_S, 0.3, settle=0.05)
        yield from self.gripper(g.open_pulse, 0.25, 0.1)
        yield from self._move(plan.transit, SLOW_DEG_PER_S, 0.3, settle=0.0)
        return True

    def observe(self, settle: float = 0.25) -> Generator[float, None, None]:
        poses = self.profile.poses
        yield from self._move(poses.observation, FAST_DEG_PER_S, 0.5, gripper=self.profile.gripper.open_pulse,
                              settle=settle)
