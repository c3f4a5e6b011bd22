"""What the four tracking apps share: go to the tracking start pose, then every frame find the target,
turn its pixel error into a servo move (:class:`armsight.control.tracking.ArmTracker`), and show and
publish the annotated image.

A subclass implements ``find(bgr, stamp) -> Target | None``. The servo move goes out before anything is
drawn, so a frame's latency (its arrival to the servo command it causes) is detection plus IK only.
Frames without a target are counted as lost; the arm then holds still, the loops forget their history,
and the first frame that finds the target again is reported as re-acquired.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, TypeVar

import cv2
import numpy as np

from armsight.apps.base import AppContext, Window
from armsight.apps.flags import flag
from armsight.apps.vision_app import VisionApp
from armsight.config.catalogue import catalogue_for
from armsight.control.pid import PIDGains, TrackingGains
from armsight.control.tracking import CONTROLLERS, SERVO_LAG_S, ArmTracker, TrackerSettings
from armsight.graph import Graph
from armsight.robot.pose_target import set_pose_target

T = TypeVar("T")


# The predictive tracker's feedback for the table trackers, tuned on eval tracking (circle, 5 cm/s): 0.8 of
# the predicted remaining error per frame (0.6 and 1.0 differ by a tenth of a pixel there; the fit window,
# set per app, matters more).
TUNED_GAINS = TrackingGains(base=PIDGains(0.8), height=PIDGains(0.8))


def _seconds(value: Any) -> str | None:
    return None if value is None or (math.isfinite(value) and 0 <= value <= 1.0) else "must be 0..1 s"


@dataclass(frozen=True)
class TrackingFlags:
    """The flags every tracking app shares: which controller, and the pipeline's delays it compensates."""

    controller: str = flag("predictive", "predictive: the target's velocity fed forward, the pipeline's delay "
                           "compensated, gains tuned per app (default); course: the course's P loops and gains",
                           choices=CONTROLLERS)
    servo_lag: float | None = flag(None, "seconds from a servo command to the camera having moved as told "
                                   f"(default {SERVO_LAG_S:g}, the simulated arm's; eval tracking measures it)",
                                   check=_seconds)
    camera_latency: float = flag(0.0, "seconds a frame is old when it arrives (0 under the simulator; a real "
                                 "camera's exposure and transfer)", check=_seconds)

    def tracker_settings(self, tuned: TrackerSettings) -> TrackerSettings:
        """``tuned`` (the app's settings for both controllers) with these flags applied."""
        lag = tuned.servo_lag_s if self.servo_lag is None else float(self.servo_lag)
        return replace(tuned, controller=self.controller, servo_lag_s=lag,
                       camera_latency_s=float(self.camera_latency))


@dataclass(frozen=True)
class Target:
    """One frame's find: the point to centre (px) and what to draw."""

    center: tuple[float, float]
    box: tuple[float, float, float, float] | None = None  # x, y, w, h px
    corners: np.ndarray | None = None  # (N, 2) px: a blob's rectangle or a tag's quad
    label: str = ""


@dataclass
class TrackRecord:
    stamp: float
    center: tuple[float, float] | None  # None: lost on this frame


# A read-back is carried on to a frame's time by at most this much (the real bus reads at 20 Hz).
MAX_EXTRAPOLATION_S = 0.1

# Per-frame records kept (the last 30 s at 30 frames per second); the totals below count every frame.
RECORDS_KEEP = 900


@dataclass
class TrackingState:
    """Counts and error sums over every frame of the run (exact, kept as they come), the last
    ``RECORDS_KEEP`` frames' records, and ``listeners`` called with each record (an evaluation scoring
    every frame)."""

    frames: int = 0
    lost_frames: int = 0
    losses: int = 0  # times the target was lost after having been seen
    acquisitions: int = 0  # times it was found (the first time and after each loss)
    records: deque[TrackRecord] = field(default_factory=lambda: deque(maxlen=RECORDS_KEEP))
    seen_frames: int = 0  # frames with the target found: the error sums' count
    err_sum_px: float = 0.0  # the target's distance from the image centre, summed over those frames
    err_sq_sum_px: float = 0.0
    err_max_px: float = 0.0
    listeners: list[Callable[[TrackRecord], None]] = field(default_factory=list)

    def add(self, record: TrackRecord, image_size: tuple[int, int]) -> None:
        self.records.append(record)
        if record.center is not None:
            w, h = image_size
            err = math.hypot(record.center[0] - w / 2.0, record.center[1] - h / 2.0)
            self.seen_frames += 1
            self.err_sum_px += err
            self.err_sq_sum_px += err * err
            self.err_max_px = max(self.err_max_px, err)
        for fn in self.listeners:
            fn(record)

    @property
    def err_rms_px(self) -> float | None:
        return math.sqrt(self.err_sq_sum_px / self.seen_frames) if self.seen_frames else None


def search_window(points: np.ndarray, shape: tuple[int, ...], margin: float = 3.0, pad: int = 8,
                  min_side: int = 16) -> tuple[int, int, int, int] | None:
    """A window (x, y, w, h) ``margin`` times the size of ``points`` (N, 2 px) around their centre, clipped
    to an image of ``shape``: where to look first for a target last seen there. None when it is too small."""
    h, w = shape[:2]
    lo, hi = points.min(axis=0), points.max(axis=0)
    c, half = (lo + hi) / 2, float((hi - lo).max()) * margin / 2 + pad
    x0, y0 = int(max(0, c[0] - half)), int(max(0, c[1] - half))
    x1, y1 = int(min(w, c[0] + half)), int(min(h, c[1] + half))
    return (x0, y0, x1 - x0, y1 - y0) if x1 - x0 >= min_side and y1 - y0 >= min_side else None


class LastSighting:
    """Where the target was last seen (``points``, N x 2 px): ``search`` looks in a window ``margin`` times
    its size around there first and in the whole image only when that finds nothing, the same answer for a
    lone target at a fraction of the cost. ``detect(window)`` gets the window (x, y, w, h), or None for the
    whole image, and returns the find or None; the caller sets ``points`` from what it keeps."""

    def __init__(self, margin: float) -> None:
        self.margin = margin
        self.points: np.ndarray | None = None

    def search(self, shape: tuple[int, ...], detect: Callable[[tuple[int, int, int, int] | None], T | None]
               ) -> T | None:
        if self.points is not None:
            window = search_window(self.points, shape, self.margin)
            if window is not None:
                found = detect(window)
                if found is not None:
                    return found
        found = detect(None)
        if found is None:
            self.points = None
        return found


class TrackingApp(VisionApp):
    """Subclasses set ``tracker_settings`` and implement ``find``."""

    WINDOWS = (Window("result_image"),)
    move_time = 1.0
    settle_time = 0.3
    start_pulses: tuple[int, ...] | None = None  # the tracking start pose; None: the home pose
    on_table = True  # the target rides on the table (its top face at a block's height), or stands upright

    def __init__(self, graph: Graph, ctx: AppContext, name: str, tracker_settings: TrackerSettings) -> None:
        super().__init__(graph, ctx, name)
        self.tracker_settings = tracker_settings
        self.tracker: ArmTracker | None = None
        self.tracking = False  # the arm is at the start pose and follows the target
        self.seen = False  # the target is in view (as of the last frame)
        self.state = TrackingState()
        # The arm's read-backs (time received, pulses 1..5), the last two: where it was when a frame was taken.
        self._arm_reads: deque[tuple[float, list[int]]] = deque(maxlen=2)

    # ---------------------------------------------------------------- start-up

    def _solve(self, position: Sequence[float], pitch: float, pitch_range: tuple[float, float],
               resolution: float, current: Sequence[int]) -> Sequence[int] | None:
        # The IK of the per-frame loop runs here, in the app's own computation, not through the kinematics
        # service: a control loop at camera rate should not wait for a round trip per frame (over a network
        # that is a frame's latency added to every command, and an answer arriving a frame late acts on a
        # stale error). It is the same search the service runs (robot.pose_target), from the tracker's own
        # last command, the pose the arm is ramping to, rather than from a read-back of where it is now.
        res = set_pose_target(list(position), pitch, pitch_range, resolution, current_pulses=list(current),
                              profile=self.profile)
        return list(res.pulses) if res.reachable and res.pulses is not None else None

    def _enter(self) -> Generator[float, None, None]:
        home = self.start_pulses or self.profile.poses.home
        if self.has_arm():
            yield from self.go_to(home, self.move_duration(home, minimum=self.move_time),
                                  gripper=self.profile.gripper.open_pulse, settle=self.settle_time)
        settings = self.tracker_settings
        if self.on_table and settings.target_height_m is None:
            # the tracked face is a block's top (the image Jacobian is worked out for a point there)
            settings = replace(settings, target_height_m=catalogue_for(self.ctx.config_dir).block_size)
        self.tracker = ArmTracker(home, self._solve, settings, profile=self.profile, camera=self.camera_info)
        self.tracking = self.has_arm()
        self.report(f"{self.get_name()}: tracking from {list(home)}", event="start")
        self.watch(True)

    # ---------------------------------------------------------------- per frame

    def _on_servo_state(self, msg: Any) -> None:
        super()._on_servo_state(msg)
        pulses = self.arm_pulses()
        if pulses is not None:
            self._arm_reads.append((float(self.get_clock().now()), pulses))

    def arm_pulses_at(self, t: float) -> list[float] | None:
        """Where servos 1..5 were at time ``t``: the last read-back, carried on to ``t`` at the pace of the
        last two (a read up to a state period old would put a moving camera behind itself)."""
        if not self._arm_reads:
            return None
        t1, p1 = self._arm_reads[-1]
        if len(self._arm_reads) < 2:
            return [float(v) for v in p1]
        t0, p0 = self._arm_reads[0]
        ahead = min(max(t - t1, 0.0), MAX_EXTRAPOLATION_S)
        if t1 <= t0 or ahead == 0.0:
            return [float(v) for v in p1]
        return [b + (b - a) * ahead / (t1 - t0) for a, b in zip(p0, p1, strict=True)]

    def find(self, bgr: np.ndarray, stamp: float) -> Target | None:
        raise NotImplementedError

    def on_image(self, bgr: np.ndarray, info: Any, stamp: float) -> None:
        target = self.find(bgr, stamp)
        st = self.state
        st.frames += 1
        h, w = bgr.shape[:2]
        if target is None:
            st.lost_frames += 1
            if self.seen:
                st.losses += 1
                self.report(f"{self.get_name()}: target lost at t={stamp:.2f}s", event="lost")
            self.seen = False
            if self.tracker is not None:
                self.tracker.lost()
        else:
            if not self.seen:
                st.acquisitions += 1
                cx, cy = target.center
                self.report(f"{self.get_name()}: target {'found' if st.acquisitions == 1 else 're-acquired'} "
                            f"at ({cx:.0f}, {cy:.0f}) t={stamp:.2f}s", event="acquired", center=[cx, cy])
            self.seen = True
            if self.tracking and self.tracker is not None:
                if self.tracker.camera is None:
                    self.tracker.camera = info
                cmd = self.tracker.step(target.center, (w, h), stamp, command_time=self.get_clock().now(),
                                        arm_pulses=self.arm_pulses_at(stamp - self.tracker.settings.camera_latency_s))
                self.move_servos(cmd.duration_s, cmd.servo_targets())
        st.add(TrackRecord(stamp, None if target is None else target.center), (w, h))
        if self.watched("result_image"):
            self.show("result_image", self.annotate(bgr, target), stamp)

    def annotate(self, bgr: np.ndarray, target: Target | None) -> np.ndarray:
        out = bgr.copy()
        h, w = out.shape[:2]
        cv2.drawMarker(out, (w // 2, h // 2), (255, 255, 255), cv2.MARKER_CROSS, 20, 1)
        if target is None:
            cv2.putText(out, "lost", (10, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (0, 0, 255), 2)
            return out
        colour = (0, 255, 255)
        if target.corners is not None:
            cv2.polylines(out, [np.round(target.corners).astype(np.int32).reshape(-1, 1, 2)], True, colour, 2)
        elif target.box is not None:
            x, y, bw, bh = (int(round(v)) for v in target.box)
            cv2.rectangle(out, (x, y), (x + bw, y + bh), colour, 2)
        c = (int(round(target.center[0])), int(round(target.center[1])))
        cv2.circle(out, c, 4, (0, 0, 255), -1)
        cv2.line(out, (w // 2, h // 2), c, (0, 0, 255), 1)
        if target.label:
            cv2.putText(out, target.label, (c[0] + 8, c[1] - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.6, colour, 2)
        return out

    def summary(self) -> dict[str, Any]:
        st = self.state
        rms = st.err_rms_px
        return {"app": self.get_name(), "frames": st.frames, "lost_frames": st.lost_frames,
                "acquisitions": st.acquisitions, "losses": st.losses,
                "err_rms_px": None if rms is None else round(rms, 2),
                "err_max_px": round(st.err_max_px, 2)}
