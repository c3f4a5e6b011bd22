"""The arm half of every tracking app: two incremental PID loops from a pixel error to servo pulses.

As the course does it: each frame the target's image x error drives the base (servo 1) and the image y
error drives the rest of the arm through inverse kinematics (``set_pose_target``), with a P controller
whose output is *added* to the loop's state (pulses for the base, metres for the arm), so the arm keeps
moving while an error remains and stops where the target is centred.

Which way the y loop moves the arm (``TrackerSettings.y_axis``):

- ``"height"``, the course's own: its tracking camera looks forward at a target held up in front of the
  arm, so the y error moves the tool up and down, the height kept inside 0.23..0.30 m. The face tracker
  works this way (the face stands upright in front of the arm).
- ``"reach"``: from the home pose the wrist camera looks down at the table, where blocks and tags ride;
  a height change there barely moves the target in the image, so the y loop moves the tool's *reach* (its
  horizontal distance from the base axis) at the start pose's tool height instead. A metre of reach moves
  a downward view by about as much as a metre of height moves a forward one, so the course's gains
  (metres per pixel per frame) carry over.

Either way IK (``set_pose_target``, with a pitch search around the start pose's pitch) turns the tool
position into shoulder, elbow and wrist pulses: height and pitch both come from IK.

Pure computation: no clock, no I/O. The caller passes the frame's time; the IK is passed in as a callable.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from armsight.control.pid import (
    PID,
    TAG_TRACKING_GAINS,
    TRACK_BASE_PULSE_RANGE,
    TRACK_HEIGHT_RANGE_M,
    TrackingGains,
)
from armsight.errors import ConfigError
from armsight.robot.kinematics import forward_kinematics_pulses
from armsight.robot.profile import RobotProfile

# (position (x, y, z) m, pitch deg, pitch_range (lo, hi) deg, resolution deg, current pulses 1..5)
#   -> pulses for servos 1..5, or None when unreachable
PoseSolver = Callable[[tuple[float, float, float], float, tuple[float, float], float, Sequence[int]],
                      Sequence[int] | None]

# The reach (tool distance from the base axis, metres) the y loop keeps to: the arm's comfortable span at
# the home pose's height and pitch.
TRACK_REACH_RANGE_M = (0.06, 0.20)
Y_AXES = ("reach", "height")


@dataclass(frozen=True)
class TrackerSettings:
    gains: TrackingGains = TAG_TRACKING_GAINS
    base_pulse_range: tuple[int, int] = TRACK_BASE_PULSE_RANGE
    y_axis: str = "reach"  # what the y loop moves: "reach" (downward camera) or "height" (the course's)
    reach_range_m: tuple[float, float] = TRACK_REACH_RANGE_M
    height_range_m: tuple[float, float] = TRACK_HEIGHT_RANGE_M
    pitch_window_deg: float = 20.0  # IK may tilt the tool this far from the start pitch to find a solution
    resolution_deg: float = 1.0
    deadband_px: float = 0.0  # errors below this count as centred
    move_duration_s: float = 0.02  # each frame's servo move (the vendor's minimum)

    def __post_init__(self) -> None:
        lo, hi = self.base_pulse_range
        if not (0 <= lo < hi <= 1000):
            raise ConfigError("base pulse range must be inside 0..1000", key="base_pulse_range",
                              value=self.base_pulse_range)
        if self.y_axis not in Y_AXES:
            raise ConfigError(f"y_axis must be one of {', '.join(Y_AXES)}", key="y_axis", value=self.y_axis)
        for key in ("reach_range_m", "height_range_m"):
            lo, hi = getattr(self, key)
            if not (0 < lo < hi):
                raise ConfigError("range must be 0 < low < high", key=key, value=(lo, hi))


@dataclass(frozen=True)
class TrackCommand:
    """What one frame asks of the arm: pulses for servos 1..5 and the move's duration."""

    pulses: tuple[int, int, int, int, int]
    duration_s: float
    error_px: tuple[float, float]
    reached: bool  # False: IK found no pose for the new reach, only the base moved

    def servo_targets(self) -> list[tuple[int, int]]:
        return [(i + 1, p) for i, p in enumerate(self.pulses)]


class ArmTracker:
    """Keeps a target at the image centre: ``step(centre_px, size, now)`` once per frame."""

    def __init__(self, start_pulses: Sequence[int], solve: PoseSolver, settings: TrackerSettings | None = None,
                 *, profile: RobotProfile) -> None:
        self.settings = settings or TrackerSettings()
        self.profile = profile
        self.solve = solve
        g = self.settings.gains
        self.base_pid = PID(g.base.P, g.base.I, g.base.D)
        self.y_pid = PID(g.height.P, g.height.I, g.height.D)
        self.reset(start_pulses)

    def reset(self, pulses: Sequence[int]) -> None:
        """Start again from these pulses (servos 1..5): the loops' states and the PIDs' histories."""
        pulses = tuple(int(p) for p in pulses[:5])
        pose = forward_kinematics_pulses(pulses, self.profile)
        self.pulses = pulses
        self.base = float(pulses[0])
        self.reach = float(math.hypot(pose.position[0], pose.position[1]))
        self.height = float(pose.position[2])
        self.pitch = float(pose.pitch_deg)
        self.base_pid.clear()
        self.y_pid.clear()

    def lost(self) -> None:
        """The target is out of sight: hold still and forget the loops' histories (no stale integral)."""
        self.base_pid.clear()
        self.y_pid.clear()

    def step(self, centre_px: tuple[float, float], image_size: tuple[int, int], now: float) -> TrackCommand:
        s = self.settings
        w, h = image_size
        x, y = float(centre_px[0]), float(centre_px[1])
        ex, ey = x - w / 2.0, y - h / 2.0
        if abs(ex) < s.deadband_px:
            x = w / 2.0
        if abs(ey) < s.deadband_px:
            y = h / 2.0
        self.base_pid.SetPoint = w / 2.0
        self.y_pid.SetPoint = h / 2.0
        # Image right is the arm's right (-y): a target right of centre turns the base down in pulses. Image
        # down is toward the base (downward camera) or down (forward camera): a target below centre pulls the
        # reach in, or lowers the tool.
        self.base = min(max(self.base + self.base_pid.update(x, now=now), s.base_pulse_range[0]),
                        s.base_pulse_range[1])
        dy = self.y_pid.update(y, now=now)
        new_reach, new_height = self.reach, self.height
        if s.y_axis == "reach":
            new_reach = min(max(self.reach + dy, s.reach_range_m[0]), s.reach_range_m[1])
        else:
            new_height = min(max(self.height + dy, s.height_range_m[0]), s.height_range_m[1])
        yaw = math.radians(float(self.profile.joint(1).angle_deg(self.base)))
        position = (new_reach * math.cos(yaw), new_reach * math.sin(yaw), new_height)
        pitch_range = (self.pitch - s.pitch_window_deg, self.pitch + s.pitch_window_deg)
        sol = self.solve(position, self.pitch, pitch_range, s.resolution_deg, self.pulses)
        base_pulse = int(round(self.base))
        if sol is None:
            # unreachable: keep the arm where it is, move the base only
            reached = False
            pulses = (base_pulse, *self.pulses[1:5])
        else:
            reached = True
            self.reach, self.height = new_reach, new_height
            pulses = (base_pulse, *(int(p) for p in list(sol)[1:5]))
        self.pulses = pulses  # type: ignore[assignment]
        return TrackCommand(pulses=self.pulses, duration_s=s.move_duration_s, error_px=(ex, ey),
                            reached=reached)
