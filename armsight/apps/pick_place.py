"""The pick and place recipe of the course (jetarm.md), as plans solved up front and task steps.

Pick: approach 1 cm above the block's top, lower by 1 cm + 2 cm, close to 540, lift. Place: approach 3 cm
above the place position with the wrist turned, lower, open, rise 3 cm, gripper back to 200. Every pose of a
plan is solved by ``/kinematics/set_pose_target`` before the arm moves, so an unreachable block or place
position is refused without moving. The plans only sequence the kinematics service's answers: planning is a
task step that awaits them (``plan = yield from manipulator.plan_pick(...)``). The checks after a move
(``holding``, ``reached``) read the servo controller's latest state, which never waits.

Timing: each ramp lasts what its largest joint change needs at a fraction of the servos' top speed (all of it
in free space), the gripper turns on the way (open to its opening while approaching, the rest of the way
while leaving a place), near the blocks the tool moves along vertical lines in short ramps, the carry starts
while the lift is still rising, and the waits after a ramp are what the servos need to settle.
"""

from __future__ import annotations

import math
from collections.abc import Generator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from armsight.apps.base import App
from armsight.apps.interrupted_move import MIN_RAMP_S, servo_seconds
from armsight.config.catalogue import default_catalogue
from armsight.robot.kinematics import forward_kinematics_pulses
from armsight.robot.pose_target import set_pose_target
from armsight.robot.profile import RobotProfile

BLOCK_SIZE = default_catalogue().block_size  # the cubes' edge
APPROACH_ABOVE_TOP = 0.01  # the tool arrives this far above the block's top
GRASP_DEPTH = 0.02  # ... then lowers this far below the top (1 cm + 2 cm in all)
# After the grasp the tool rises straight until the held block's bottom is this far above its neighbours' tops.
CLEAR_ABOVE_TOPS = 0.01
LIFT_HEIGHT = 0.12  # tool height while carrying: even a block held low clears a stack of three
PLACE_ABOVE = 0.03
STRAIGHT_RAMPS = 3  # ramps along each vertical stretch near the blocks (the straight descent and rise)
PLACE_CLEARANCE = 0.003  # the held block's bottom this far above where it will rest, when let go
# Our choice, for a block with close neighbours: about 4, 3.6 and 3.4 cm between the fingers.
NARROW_OPEN_PULSES = (367, 400, 417)
# Letting go of a placed block: the narrowest opening frees it (about 2 mm each side); the gripper opens the
# rest of the way on the move back.
RELEASE_OPEN_PULSE = NARROW_OPEN_PULSES[-1]
# A gripper read back this close to its closed command holds nothing (on a cube the fingers stop at the
# cube's faces, far more open than the command).
EMPTY_MARGIN = 30
# Our choice (the course picks at 80): the tool as near vertical as the arm allows, so that tilted fingers
# never reach over a touching neighbour; the search steps down from 90 where vertical is out of reach.
GRASP_PITCH = 90.0
GRASP_PITCH_RANGE = (45.0, 90.0)
REACH_TOLERANCE = 0.005  # metres between the commanded and the read-back tool point at the grasp

# Speeds, as fractions of the servos' top speed (the profile's max_speed_deg_per_s). Moves through free space
# run at the top speed; near the blocks (the descent, the rise, setting down) and while carrying slower, so
# that a finger meeting something stops short instead of shoving it, and the held block stays put.
FREE_SPEED = 1.0
CARRY_SPEED = 0.6
NEAR_SPEED = 0.35
# Waits after a ramp, each what the next step needs of the servos (they trail their ramp by about 25 ms and
# settle within a tenth of a millimetre some 80 ms after a full-speed ramp ends):
SETTLE_ABOVE_S = 0.06  # above the block, before the straight descent
SETTLE_GRASP_S = 0.03  # at the grasp, before the read-back says whether the fingers got there
GRIP_S = 0.08  # the fingers close on the cube and build their squeeze
SETTLE_RELEASE_S = 0.03  # the held block at rest height before letting go
RELEASE_S = 0.06  # the fingers part from the placed block
# Carrying: the base starts turning toward the place position once the lift has the tool this high and every
# point of the rest of the way stays this high (a held block then clears a stack of three).
CARRY_CLEAR_Z = 0.105
TRAIL_S = 0.03  # how far behind its ramp a servo runs: the blend waits this much longer
# Before a check reads the servos back: this many fresh states (the first may have been read before the wait
# began; over a network the states come at 20 Hz and late), waiting no longer than this.
FRESH_STATES = 2
FRESH_STATE_WAIT_S = 0.25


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
    # Poses on the vertical line through the block: down from above to the grasp (ending at the grasp),
    # and up from the grasp until the held block clears its neighbours. The servos ramp linearly in joint
    # space; one ramp from above to the grasp bows the fingertips about a millimetre outward half way down
    # (enough to clip a neighbour the grasp selection cleared by less), and one ramp from the grasp to
    # carrying height swings the held block 5 to 8 mm outward while still beside its neighbours. Short
    # ramps between points on the line keep the bow to a tenth of a millimetre.
    descent: tuple[Pose, ...] = ()
    rise: tuple[Pose, ...] = ()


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


def _line(z0: float, z1: float, ramps: int) -> list[float]:
    """Heights of the ends of ``ramps`` equal stretches from ``z0`` to ``z1`` (z0 itself left out)."""
    return [z0 + (z1 - z0) * k / ramps for k in range(1, ramps + 1)]


def _tool_z(pulses: np.ndarray, profile: RobotProfile) -> float:
    return float(forward_kinematics_pulses(pulses, profile).position[2])


def blend_fraction(start: Sequence[int], lift: Sequence[int], transit: Sequence[int], profile: RobotProfile,
                   clear_z: float = CARRY_CLEAR_Z, steps: int = 10, samples: int = 12) -> float:
    """How far along the ramp from ``start`` up to ``lift`` (0..1) the move to ``transit`` may begin: the
    first fraction where the tool is at ``clear_z`` or higher and stays so on the straight joint-space ramp
    from there to ``transit`` (1.0: only once the lift is done, as without blending)."""
    a, b, c = (np.asarray(v, dtype=float) for v in (start, lift, transit))
    for k in range(steps):
        f = k / steps
        p = a + f * (b - a)
        if _tool_z(p, profile) < clear_z:
            continue
        if all(_tool_z(p + t * (c - p), profile) >= clear_z for t in np.linspace(0.0, 1.0, samples)):
            return f
    return 1.0


class Manipulator:
    """Plans and runs picks and places for an :class:`App` through its kinematics client and servo topic.

    ``servo_limit_s`` adds up, move by move, the time each would take with every servo at its top speed
    (a lower bound of the time the moves take)."""

    def __init__(self, app: App) -> None:
        self.app = app
        self.profile = app.profile
        self.servo_limit_s = 0.0
        self.last_ramp_s = 0.0  # the duration of the last ramp sent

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
        z_above, z_grasp = top + APPROACH_ABOVE_TOP, top - GRASP_DEPTH
        # Held GRASP_DEPTH below its top, the block's bottom is this far below the tool point.
        z_clear = top + CLEAR_ABOVE_TOPS + (BLOCK_SIZE - GRASP_DEPTH)
        down = _line(z_above, z_grasp, STRAIGHT_RAMPS)
        up = _line(z_grasp, z_clear, STRAIGHT_RAMPS)
        poses = []
        for z in (z_above, max(LIFT_HEIGHT, z_clear), *down, *up):
            poses.append((yield from self._solve((x, y, z), finger_yaw_deg)))
        for p in poses:
            if isinstance(p, str):
                return p
        above, lift, *line = poses
        descent, rise = tuple(line[:len(down)]), tuple(line[len(down):])
        return PickPlan(above, descent[-1], lift, finger_yaw_deg or 0.0, open_pulse,  # type: ignore
                        descent, rise)  # type: ignore[arg-type]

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

    def _send(self, pulses: Sequence[int], speed: float, gripper: int | None = None) -> float:
        """Start a ramp to ``pulses`` at ``speed`` x the servos' top speed (the gripper, if given, at its top
        speed); returns its duration."""
        now = {int(k): float(v) for k, v in self.app.read_pulses().items()}
        arm = list(zip(self.profile.arm_servo_ids, (int(p) for p in pulses), strict=True))
        grip = [] if gripper is None else [(self.profile.gripper.servo_id, int(gripper))]
        if now:
            arm_s, grip_s = servo_seconds(now, arm, self.profile), servo_seconds(now, grip, self.profile)
        else:  # nothing read back yet: a gentle first move
            arm_s, grip_s = speed, 0.0
        self.servo_limit_s += max(arm_s, grip_s)
        duration = max(MIN_RAMP_S, round(max(arm_s / speed, grip_s), 3))
        self.app.move_arm(duration, pulses, gripper)
        self.last_ramp_s = duration
        return duration

    def _move(self, pose: Pose | Sequence[int], speed: float, gripper: int | None = None,
              settle: float = 0.0) -> Generator[float, None, None]:
        pulses = pose.pulses if isinstance(pose, Pose) else tuple(pose)
        yield self._send(pulses, speed, gripper) + settle

    def _through(self, poses: Sequence[Pose], speed: float, settle: float = 0.0,
                 gripper: int | None = None) -> Generator[float, None, None]:
        """Ramp through ``poses`` one after the other, each sent as the previous one ends (no stop between)."""
        for i, pose in enumerate(poses):
            yield from self._move(pose, speed, gripper=gripper, settle=settle if i == len(poses) - 1 else 0.0)

    def gripper(self, pulse: int, duration: float | None = None, settle: float = 0.0
                ) -> Generator[float, None, None]:
        """Turn the gripper to ``pulse`` (at the servo's top speed unless ``duration`` is given)."""
        g = self.profile.gripper
        now = self.app.read_pulses().get(g.servo_id)
        need = abs(pulse - now) * g.deg_per_pulse / self.profile.max_speed_deg_per_s if now is not None else 0.3
        self.servo_limit_s += need
        d = max(MIN_RAMP_S, round(need, 3)) if duration is None else duration
        self.app.move_gripper(d, pulse)
        yield d + settle

    def fresh_state(self, messages: int = FRESH_STATES, sent_to: Pose | None = None, ramp_s: float = 0.0
                    ) -> Generator[Any, None, None]:
        """Wait until ``messages`` new servo states have come in (at most FRESH_STATE_WAIT_S): a check then
        reads the servos as they are, not as they were while still moving.

        With ``sent_to``, the pose of the last ramp (``ramp_s`` long), also until a state says the ramp has
        ended where the servo controller is: it carries that pose as the arm's goals and is stamped ``ramp_s``
        or more after the first state that did. Over a network the command reaches the controller late (and
        this side's clock, /clock as it arrives, runs behind), so the arm may still be on its way when this
        side's wait is over; in one process the controller has the command at once and this holds as soon as
        the states have come."""
        last, count = [self.app.servo_state], [0]
        deadline = self.app.get_clock().now() + FRESH_STATE_WAIT_S
        goals = None if sent_to is None else tuple(int(round(p)) for p in sent_to.pulses)

        def ended() -> bool:
            state, since = self.app.servo_state, self.app.arm_goals_since
            return goals is None or (state is not None and since is not None and self.app.arm_goals == goals
                                     and state.header.stamp_s >= since + ramp_s - 1e-9)

        def ready() -> bool:
            if self.app.servo_state is not last[0]:
                last[0] = self.app.servo_state
                count[0] += 1
            return (count[0] >= messages and ended()) or self.app.get_clock().now() >= deadline

        yield ready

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

    def pick(self, plan: PickPlan, carry_to: Pose | None = None) -> Generator[Any, None, str]:
        """Approach (the gripper opening on the way), lower straight down, close, rise straight until the
        block clears its neighbours, lift. Returns "held" (the gripper reads a cube after the lift),
        "slipped" (it closed on nothing), or "blocked" (a finger came down on something before the grasp
        height: the arm goes back up without closing). With ``carry_to`` (the place's transit pose) the lift
        hands over to the carry as soon as the tool is high enough (:func:`blend_fraction`): ``place``
        turns the base from there."""
        g = self.profile.gripper
        opening = g.open_pulse if plan.open_pulse is None else plan.open_pulse
        yield from self._move(plan.above, FREE_SPEED, gripper=opening, settle=SETTLE_ABOVE_S)
        yield from self._through(plan.descent or (plan.grasp,), NEAR_SPEED, settle=SETTLE_GRASP_S)
        yield from self.fresh_state(sent_to=plan.grasp, ramp_s=self.last_ramp_s)
        if not self.reached(plan.grasp):
            yield from self._through((*reversed(plan.descent[:-1]), plan.above), NEAR_SPEED)
            return "blocked"
        yield from self.gripper(g.cube_closed_pulse, settle=GRIP_S)
        yield from self._through(plan.rise, NEAR_SPEED)
        duration = self._send(plan.lift.pulses, CARRY_SPEED)
        f = 1.0 if carry_to is None else blend_fraction(plan.rise[-1].pulses if plan.rise else plan.grasp.pulses,
                                                         plan.lift.pulses, carry_to.pulses, self.profile)
        yield duration if f >= 1.0 else f * duration + TRAIL_S
        return "held" if self.holding() else "slipped"

    def place(self, plan: PlacePlan) -> Generator[Any, None, bool]:
        """Carry above the place position at carrying height, check the block is still held, lower, let go,
        rise, and back up to carrying height with the gripper opening the rest of the way (the open fingers
        then pass over every placed block). Returns False, without lowering, when the block was lost on the
        way."""
        g = self.profile.gripper
        yield from self._move(plan.transit, CARRY_SPEED)
        if not self.holding():
            yield from self.gripper(g.open_pulse)
            return False
        yield from self._through((plan.above, plan.release), NEAR_SPEED, settle=SETTLE_RELEASE_S)
        yield from self.gripper(RELEASE_OPEN_PULSE, settle=RELEASE_S)
        yield from self._move(plan.above, NEAR_SPEED, gripper=g.open_pulse)
        yield from self._move(plan.transit, FREE_SPEED)
        return True

    def observe(self, settle: float = 0.0) -> Generator[float, None, None]:
        """To the observation pose, gripper open, at top speed. The looking that follows waits for the image
        to hold still (a block stable over several frames), so no settling is needed unless asked."""
        yield from self._move(self.profile.poses.observation, FREE_SPEED, gripper=self.profile.gripper.open_pulse,
                              settle=settle)
