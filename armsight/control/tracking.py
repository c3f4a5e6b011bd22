"""The arm half of every tracking app: from a target's pixel error to servo pulses, once per frame.

Two loops: the target's image x error drives the base (servo 1), its image y error drives the rest of the arm
through inverse kinematics. Two controllers (``TrackerSettings.controller``):

- ``"course"``, the course's own: a P controller per loop whose output (pulses per pixel of x error, metres
  per pixel of y error) is *added* to the loop's state each frame, so the arm keeps moving while an error
  remains and stops where the target is centred. On a moving target it trails behind: the error has to be
  there for the arm to move at all, and each correction is aimed at where the target was a frame and a
  servo response ago.
- ``"predictive"`` (the default): the same two loop states, but each frame the tracker works out where the
  *target* is in them (where the camera was when the frame was taken, from its own commands delayed by the
  pipeline's latency, plus the image error through the image Jacobian), fits the target's recent track
  (position and velocity, a low-order polynomial over a short window), and aims each command at where the
  target will be when the servos have carried it out (the frame's age + ``servo_lag_s`` ahead): the
  velocity is fed forward, and a PID (``feedback``, dimensionless: the fraction of the predicted remaining
  error closed per frame) corrects what the prediction leaves. Commands already sent but not yet seen in
  the image are not sent again (the latency compensation of a Smith predictor).

Which way the y loop moves the arm (``TrackerSettings.y_axis``):

- ``"height"``, the course's own: its tracking camera looks forward at a target held up in front of the
  arm, so the y error moves the tool up and down, the height kept inside 0.23..0.30 m.
- ``"reach"``: from the home pose the wrist camera looks down at the table, where blocks and tags ride;
  a height change there barely moves the target in the image, so the y loop moves the tool's *reach* (its
  horizontal distance from the base axis) at the start pose's tool height instead. A metre of reach moves
  a downward view by about as much as a metre of height moves a forward one, so the course's gains
  (metres per pixel per frame) carry over.
- ``"pitch"``: the tool stays where it is and tilts (degrees of tool pitch, inside ``pitch_window_deg`` of
  the start pitch): a forward camera's view of a target at arm's length moves much further per degree of
  tilt than per centimetre of height, so a face moving by more than the height range can still be centred.

Either way IK (``set_pose_target``, with a pitch search around the start pose's pitch) turns the tool
position into shoulder, elbow and wrist pulses.

Pure computation: no clock, no I/O. The caller passes the frame's time (and the time of the command); the
IK is passed in as a callable.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from armsight.control.pid import (
    PID,
    TAG_TRACKING_GAINS,
    TRACK_BASE_PULSE_RANGE,
    TRACK_HEIGHT_RANGE_M,
    PIDGains,
    TrackingGains,
)
from armsight.errors import ConfigError
from armsight.geometry.camera_model import CameraModel
from armsight.geometry.table_mapping import world_to_pixel
from armsight.robot.ik import solve_ik
from armsight.robot.kinematics import camera_pose, camera_pose_pulses, forward_kinematics_pulses
from armsight.robot.profile import RobotProfile

# (position (x, y, z) m, pitch deg, pitch_range (lo, hi) deg, resolution deg, current pulses 1..5)
#   -> pulses for servos 1..5, or None when unreachable
PoseSolver = Callable[[tuple[float, float, float], float, tuple[float, float], float, Sequence[int]],
                      Sequence[int] | None]

# The reach (tool distance from the base axis, metres) the y loop keeps to: the arm's comfortable span at
# the home pose's height and pitch.
TRACK_REACH_RANGE_M = (0.06, 0.20)
Y_AXES = ("reach", "height", "pitch")
CONTROLLERS = ("predictive", "course")
# How long after a servo command the camera has moved as commanded: the servos' 20 ms ramp and their
# response, for a stream of small moves one frame apart (the camera's pose lags a line through the commands
# by this much). Measured on the simulated arm by ``armsight eval tracking`` (``servo_lag_ms``: 70-80 ms).
SERVO_LAG_S = 0.075
# The predictive controller's default feedback: close this fraction of the predicted remaining error per
# frame (1 would be dead-beat, if the model were exact).
PREDICTIVE_GAINS = TrackingGains(base=PIDGains(0.6), height=PIDGains(0.6))


@dataclass(frozen=True)
class TrackerSettings:
    gains: TrackingGains = TAG_TRACKING_GAINS  # the course controller's (pulses or metres per pixel)
    base_pulse_range: tuple[int, int] = TRACK_BASE_PULSE_RANGE
    y_axis: str = "reach"  # what the y loop moves: "reach" (downward camera), "height" (the course's), "pitch"
    reach_range_m: tuple[float, float] = TRACK_REACH_RANGE_M
    height_range_m: tuple[float, float] = TRACK_HEIGHT_RANGE_M
    pitch_window_deg: float = 20.0  # IK may tilt the tool this far from the start pitch to find a solution
    resolution_deg: float = 1.0
    deadband_px: float = 0.0  # errors below this count as centred
    move_duration_s: float = 0.02  # each frame's servo move (the vendor's minimum)
    controller: str = "predictive"  # or "course"
    course_y_axis: str | None = None  # the y loop under the course controller (None: ``y_axis``)
    feedback: TrackingGains = PREDICTIVE_GAINS  # the predictive controller's PID (dimensionless)
    servo_lag_s: float = SERVO_LAG_S  # see SERVO_LAG_S
    camera_latency_s: float = 0.0  # a frame shows the scene this long before its stamp
    fit_window_s: float = 0.4  # the target's track is fitted over this much of its recent past
    fit_order: int = 2  # 1: constant velocity, 2: constant acceleration (a curve)
    # One frame's command moves the target in the image by at most this much (a target found far off centre
    # is approached over a few frames: a big jump outruns the servo model, and a KCF box slips).
    max_step_px: float = 12.0
    # The model's camera may stray this many read-back steps (whole pulses) from the read-back.
    read_back_tolerance: float = 0.5
    # Where the target is, for the image Jacobian: a table target's surface height (metres) or, when None,
    # its distance along the start pose's optical axis.
    target_height_m: float | None = None
    target_depth_m: float = 0.3

    def __post_init__(self) -> None:
        lo, hi = self.base_pulse_range
        if not (0 <= lo < hi <= 1000):
            raise ConfigError("base pulse range must be inside 0..1000", key="base_pulse_range",
                              value=self.base_pulse_range)
        for key in ("y_axis", "course_y_axis"):
            v = getattr(self, key)
            if (v is not None or key == "y_axis") and v not in Y_AXES:
                raise ConfigError(f"{key} must be one of {', '.join(Y_AXES)}", key=key, value=v)
        if self.controller not in CONTROLLERS:
            raise ConfigError(f"controller must be one of {', '.join(CONTROLLERS)}", key="controller",
                              value=self.controller)
        if self.controller == "course" and self.active_y_axis == "pitch":
            raise ConfigError("the course's y loop moves the reach or the height, not the pitch", key="y_axis",
                              value=self.active_y_axis)
        for key in ("reach_range_m", "height_range_m"):
            lo, hi = getattr(self, key)
            if not (0 < lo < hi):
                raise ConfigError("range must be 0 < low < high", key=key, value=(lo, hi))
        for key in ("servo_lag_s", "camera_latency_s"):
            v = getattr(self, key)
            if not (math.isfinite(v) and 0 <= v <= 1.0):
                raise ConfigError("must be 0..1 s", key=key, value=v)
        if not (self.fit_window_s > 0 and self.fit_order in (0, 1, 2) and self.target_depth_m > 0):
            raise ConfigError("fit window > 0 s, fit order 0..2, depth > 0 m", key="fit_window_s/fit_order",
                              value=(self.fit_window_s, self.fit_order, self.target_depth_m))

    @property
    def active_y_axis(self) -> str:
        """The y loop's axis under the chosen controller."""
        if self.controller == "course" and self.course_y_axis is not None:
            return self.course_y_axis
        return self.y_axis


@dataclass(frozen=True)
class TrackCommand:
    """What one frame asks of the arm: pulses for servos 1..5 and the move's duration."""

    pulses: tuple[int, int, int, int, int]
    duration_s: float
    error_px: tuple[float, float]
    reached: bool  # False: IK found no pose for the new reach, only the base moved

    def servo_targets(self) -> list[tuple[int, int]]:
        return [(i + 1, p) for i, p in enumerate(self.pulses)]


# Commands and sightings remembered (seconds): enough for the servo lag and the fit window.
HISTORY_S = 2.0


class ArmTracker:
    """Keeps a target at the image centre: ``step(centre_px, size, now)`` once per frame.

    The predictive controller needs the camera (``camera``, given here or set before the first step).
    """

    def __init__(self, start_pulses: Sequence[int], solve: PoseSolver, settings: TrackerSettings | None = None,
                 *, profile: RobotProfile, camera: CameraModel | None = None) -> None:
        self.settings = settings or TrackerSettings()
        self.profile = profile
        self.solve = solve
        self.camera = camera
        s = self.settings
        g = s.gains if s.controller == "course" else s.feedback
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
        self.start_pitch = self.pitch
        self.base_pid.clear()
        self.y_pid.clear()
        self._jacobian: np.ndarray | None = None  # pixels per loop unit, at the start pose
        self._jacobian_inv: np.ndarray | None = None
        self._commands: deque[tuple[float, np.ndarray]] = deque()  # (command time, loop state commanded)
        self._track: deque[tuple[float, np.ndarray]] = deque()  # (frame time, the target in loop units)
        self._last_command_time: float | None = None
        self._start = np.array([self.base, self.y_state])
        self._read_resolution: np.ndarray | None = None

    def lost(self) -> None:
        """The target is out of sight: hold still and forget the loops' histories (no stale integral, no
        stale velocity)."""
        self.base_pid.clear()
        self.y_pid.clear()
        self._track.clear()

    # ---------------------------------------------------------------- the loop state

    @property
    def y_state(self) -> float:
        axis = self.settings.active_y_axis
        return self.reach if axis == "reach" else self.height if axis == "height" else self.pitch

    def _y_clamp(self, v: float) -> float:
        s = self.settings
        axis = s.active_y_axis
        lo, hi = (s.reach_range_m if axis == "reach" else s.height_range_m if axis == "height"
                  else (self.start_pitch - s.pitch_window_deg, self.start_pitch + s.pitch_window_deg))
        return min(max(v, lo), hi)

    def _target_of(self, base: float, y: float) -> tuple[tuple[float, float, float], float, tuple[float, float]]:
        """The IK request (position, pitch, pitch range) that puts the loops at (base pulse, y state)."""
        s = self.settings
        axis = s.active_y_axis
        reach, height, pitch = self.reach, self.height, self.pitch
        if axis == "reach":
            reach = y
        elif axis == "height":
            height = y
        else:
            pitch = y
        yaw = math.radians(float(self.profile.joint(1).angle_deg(base)))
        position = (reach * math.cos(yaw), reach * math.sin(yaw), height)
        if axis == "pitch":
            return position, pitch, (pitch, pitch)
        return position, pitch, (pitch - s.pitch_window_deg, pitch + s.pitch_window_deg)

    def _command(self, base: float, y: float) -> tuple[tuple[int, int, int, int, int], bool]:
        """Solve for (base, y), update the loop states to what was commanded; returns (pulses, reached)."""
        s = self.settings
        self.base = min(max(base, s.base_pulse_range[0]), s.base_pulse_range[1])
        y = self._y_clamp(y)
        position, pitch, pitch_range = self._target_of(self.base, y)
        sol = self.solve(position, pitch, pitch_range, s.resolution_deg, self.pulses)
        base_pulse = int(round(self.base))
        if sol is None:
            # unreachable: keep the arm where it is, move the base only
            return (base_pulse, *self.pulses[1:5]), False  # type: ignore[return-value]
        axis = s.active_y_axis
        if axis == "reach":
            self.reach = y
        elif axis == "height":
            self.height = y
        else:
            self.pitch = y
        return (base_pulse, *(int(p) for p in list(sol)[1:5])), True  # type: ignore[return-value]

    # ---------------------------------------------------------------- per frame

    def step(self, centre_px: tuple[float, float], image_size: tuple[int, int], now: float, *,
             command_time: float | None = None, arm_pulses: Sequence[float] | None = None) -> TrackCommand:
        """One frame: the target's centre in an image of ``image_size`` taken at ``now`` (the frame's stamp);
        ``command_time`` is when the command goes out (default: ``now``, the frame handled at once);
        ``arm_pulses`` where servos 1..5 were when the frame was taken, as read back (default: worked out
        from the commands sent, ``servo_lag_s`` late)."""
        stamp = float(now)
        s = self.settings
        w, h = image_size
        x, y = float(centre_px[0]), float(centre_px[1])
        ex, ey = x - w / 2.0, y - h / 2.0
        if abs(ex) < s.deadband_px:
            x = w / 2.0
        if abs(ey) < s.deadband_px:
            y = h / 2.0
        now = stamp if command_time is None else float(command_time)
        if s.controller == "course":
            pulses, reached = self._step_course(x, y, w, h, float(stamp))
        else:
            pulses, reached = self._step_predictive(x - w / 2.0, y - h / 2.0, float(stamp), now, arm_pulses)
        self.pulses = pulses
        return TrackCommand(pulses=self.pulses, duration_s=s.move_duration_s, error_px=(ex, ey),
                            reached=reached)

    def _step_course(self, x: float, y: float, w: int, h: int, stamp: float
                     ) -> tuple[tuple[int, int, int, int, int], bool]:
        self.base_pid.SetPoint = w / 2.0
        self.y_pid.SetPoint = h / 2.0
        # Image right is the arm's right (-y): a target right of centre turns the base down in pulses. Image
        # down is toward the base (downward camera) or down (forward camera): a target below centre pulls the
        # reach in, or lowers the tool.
        base = min(max(self.base + self.base_pid.update(x, now=stamp), self.settings.base_pulse_range[0]),
                   self.settings.base_pulse_range[1])
        return self._command(base, self.y_state + self.y_pid.update(y, now=stamp))

    def _step_predictive(self, ex: float, ey: float, stamp: float, now: float,
                         arm_pulses: Sequence[float] | None) -> tuple[tuple[int, int, int, int, int], bool]:
        s = self.settings
        seen_at = stamp - s.camera_latency_s
        camera = self.camera_state(seen_at)
        if arm_pulses is not None:
            # The read-back says where the arm was to within its resolution (whole pulses): the model's camera
            # is kept inside that, so a lag the model has wrong cannot run away with it, and the model's finer
            # detail is kept where it agrees.
            read = self.state_of(arm_pulses)
            q = self.read_resolution()
            camera = np.clip(camera, read - q, read + q)
        # Where the target was when the frame was taken, in loop units: the state that would have centred it,
        # from the camera's state then and the error (moving the loops by du moves the target by J du).
        target = camera - self.jacobian_inverse() @ np.array([ex, ey])
        self._track.append((seen_at, target))
        while self._track and self._track[0][0] < seen_at - s.fit_window_s - 1e-9:
            self._track.popleft()
        # Aim at where the target will be when this command has been carried out.
        pos, vel = self._fit(now + s.servo_lag_s)
        u_prev = np.array([self.base, self.y_state])
        dt = 0.0 if self._last_command_time is None else max(0.0, now - self._last_command_time)
        feed = u_prev + vel * dt
        self.base_pid.SetPoint, self.y_pid.SetPoint = float(pos[0]), float(pos[1])
        u = feed + np.array([self.base_pid.update(float(feed[0]), now=now),
                             self.y_pid.update(float(feed[1]), now=now)])
        step_px = float(np.linalg.norm(self.image_jacobian_at_start() @ (u - u_prev)))
        if step_px > s.max_step_px:
            u = u_prev + (u - u_prev) * (s.max_step_px / step_px)
        pulses, reached = self._command(float(u[0]), float(u[1]))
        self._last_command_time = now
        self._commands.append((now, np.array([float(pulses[0]), self.y_state])))
        while len(self._commands) > 2 and self._commands[1][0] < now - HISTORY_S:
            self._commands.popleft()
        return pulses, reached

    def state_of(self, pulses: Sequence[float]) -> np.ndarray:
        """The loop state (base pulse, y state) of the arm at ``pulses`` (servos 1..5)."""
        pose = forward_kinematics_pulses(np.asarray(pulses[:5], dtype=float), self.profile)
        axis = self.settings.active_y_axis
        y = (math.hypot(pose.position[0], pose.position[1]) if axis == "reach" else
             float(pose.position[2]) if axis == "height" else float(pose.pitch_deg))
        return np.array([float(pulses[0]), y])

    def read_resolution(self) -> np.ndarray:
        """How far (loop units) the true state may be from one read back: ``read_back_tolerance`` pulses of
        each servo the loop depends on, at the start pose."""
        if self._read_resolution is None:
            p0 = np.asarray(self.pulses, dtype=float)
            s0 = self.state_of(p0)
            dy = 0.0
            for i in range(1, 4):
                p = p0.copy()
                p[i] += 1.0
                dy += abs(float(self.state_of(p)[1] - s0[1]))
            self._read_resolution = self.settings.read_back_tolerance * np.array([1.0, dy])
        return self._read_resolution

    def camera_state(self, t: float) -> np.ndarray:
        """Where the loops were at time ``t`` (base pulse, y state): the commands, as a line through them,
        ``servo_lag_s`` late; the start state before the first."""
        t = t - self.settings.servo_lag_s
        times = [c[0] for c in self._commands]
        k = int(np.searchsorted(times, t, side="right"))
        if k == 0:
            return self._start.copy()
        if k == len(times):
            return self._commands[-1][1].copy()
        (t0, u0), (t1, u1) = self._commands[k - 1], self._commands[k]
        f = (t - t0) / (t1 - t0) if t1 > t0 else 1.0
        return u0 + f * (u1 - u0)

    def _fit(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The target's fitted position and velocity (loop units, per second) at time ``t``."""
        times = np.array([c[0] for c in self._track])
        values = np.array([c[1] for c in self._track])
        t_ref = times[-1]
        # a velocity needs a few sightings, a curvature a few more (two per coefficient fitted)
        order = min(self.settings.fit_order, (len(times) - 1) // 2)
        if order <= 0:
            return values[-1].copy(), np.zeros(2)
        coef = np.polyfit(times - t_ref, values, order)  # (order + 1, 2), highest power first
        dt = t - t_ref
        powers = np.array([dt ** (order - i) for i in range(order + 1)])
        dpowers = np.array([(order - i) * dt ** (order - i - 1) if order - i > 0 else 0.0
                            for i in range(order + 1)])
        return powers @ coef, dpowers @ coef

    # ---------------------------------------------------------------- the image Jacobian

    def image_jacobian_at_start(self) -> np.ndarray:
        """:meth:`image_jacobian` at the start pose, worked out once."""
        if self._jacobian is None:
            self._jacobian = self.image_jacobian()
        return self._jacobian

    def jacobian_inverse(self) -> np.ndarray:
        """Loop units (base pulses, y state) per pixel (x, y) at the start pose."""
        if self._jacobian_inv is None:
            self._jacobian_inv = np.linalg.inv(self.image_jacobian_at_start())
        return self._jacobian_inv

    def image_jacobian(self) -> np.ndarray:
        """Pixels (x, y) per loop unit (base pulse, y state), at the current pose, for a target on the optical
        axis (at ``target_height_m`` or ``target_depth_m``): a 2 x 2 matrix, by central differences."""
        if self.camera is None:
            raise ConfigError("the predictive tracker needs the camera model", key="camera", value=None)
        s = self.settings
        angles0 = np.asarray(self.profile.angles_deg(self.pulses), dtype=float)
        T0 = camera_pose(angles0, self.profile)
        axis = T0[:3, 2]
        depth = s.target_depth_m
        if s.target_height_m is not None and abs(axis[2]) > 1e-6:
            along = (s.target_height_m - T0[2, 3]) / axis[2]
            if along > 0:
                depth = along
        point = T0[:3, 3] + depth * axis

        def pixel(T: np.ndarray) -> np.ndarray:
            return np.asarray(world_to_pixel(point, self.camera, T), dtype=float)

        J = np.zeros((2, 2))
        db = 4.0  # pulses
        lo = list(self.pulses)
        hi = list(self.pulses)
        lo[0] -= db
        hi[0] += db
        J[:, 0] = (pixel(camera_pose_pulses(hi, self.profile)) - pixel(camera_pose_pulses(lo, self.profile))) / (2 * db)
        dy = {"reach": 0.004, "height": 0.004, "pitch": 1.0}[s.active_y_axis]
        ends = []
        for sign in (-1.0, 1.0):
            position, pitch, _ = self._target_of(self.base, self.y_state + sign * dy)
            sols = solve_ik(position, pitch, profile=self.profile)
            if len(sols) == 0:
                raise ConfigError("the start pose cannot move its y loop (no IK solution next to it)",
                                  key="y_axis", value=s.active_y_axis)
            best = sols[int(np.argmin(np.abs(np.asarray(sols) - angles0).sum(axis=1)))]
            ends.append(pixel(camera_pose(best, self.profile)))
        J[:, 1] = (ends[1] - ends[0]) / (2 * dy)
        if abs(np.linalg.det(J)) < 1e-12:
            raise ConfigError("the loops do not move the target in the image", key="image_jacobian", value=J)
        return J
