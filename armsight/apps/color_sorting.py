"""color_sorting: sort colour blocks and tag blocks onto their place positions (the course's sorting program).

Services (``~`` = /color_sorting): ``~/enter`` (go to the observation pose, start looking), ``~/exit``,
``~/enable_sorting`` (SetBool), ``~/set_target`` (SetStringList: the labels to sort), ``~/init_finish``
(Trigger: ready?), ``~/heartbeat`` (SetBool: once a client has sent one, the app exits when they stop for
``--heartbeat-timeout`` seconds). ``armsight run color_sorting`` enters, targets every label and enables
sorting by itself, then ends when nothing is left to sort.

The loop: at the observation pose, detect every colour and tag in the work area in one pass (any
:class:`armsight.vision.table_objects.ObjectDetector` given as ``detector`` instead: another kind of
object needs only another detector), associate
detections across frames, wait until a block has stayed within 5 mm for 10 frames, choose the grasp yaw
that keeps the fingers off its neighbours (:mod:`armsight.robot.grasp`), plan pick and place, pick, check
the gripper, carry, place, return to observe. Unreachable and lost blocks are skipped with the reason;
a block that slipped is picked again.
"""

from __future__ import annotations

import argparse
import math
from collections import deque
from collections.abc import Generator
from dataclasses import dataclass, field, replace
from typing import Any, Self

import cv2
import numpy as np

from armsight.apps import flags
from armsight.apps.base import App, AppContext, AppSpec, Window
from armsight.apps.flags import FlagContext, derived, flag
from armsight.apps.pick_place import (
    BLOCK_SIZE,
    NARROW_OPEN_PULSES,
    Manipulator,
    PickPlan,
    PlacePlan,
    place_tool_heights,
    reachable_from,
)
from armsight.apps.sightings import Sightings
from armsight.apps.table_app import colour_sightings
from armsight.apps.table_view import DetectorFactory, TableFlags, TableView, block_detector, draw_objects, object_info
from armsight.config.catalogue import Catalogue, catalogue_for
from armsight.errors import ConfigError, UnreachableError
from armsight.geometry.work_area import point_in_work_area
from armsight.graph import Graph
from armsight.graph import names as N
from armsight.graph.messages import (
    CameraInfo,
    Image,
    ObjectsInfo,
    SetBool,
    SetStringList,
    Trigger,
    camera_model,
    image_array,
)
from armsight.robot.grasp import Grasp, GraspRules, choose_grasp, footprints
from armsight.robot.profile import RobotProfile
from armsight.vision.association import IndexKeeper

STABLE_FRAMES = 10
STABLE_MM = 5.0
# The grasp rules (armsight.robot.grasp): the vendor's wide-open footprint, then our narrower openings; first
# with room for a calibrated arm's pick error (its 95th percentile on realistic arms is about 2.5 mm).
GRASP_MARGIN_M = 0.002
GRASP_RULES = GraspRules(footprints(NARROW_OPEN_PULSES), BLOCK_SIZE, margin_m=GRASP_MARGIN_M)
HEARTBEAT_TIMEOUT = 5.0
MAX_ATTEMPTS = 3
MAX_STACK = 3  # blocks of one label piled on its place position
RETRY_RADIUS = 0.05  # a block of the same label this near where one slipped is that block
# Blocks to sort lie on the white work area; the detector's region is a box around it, so it can also find what
# stands beside it (a realistic scene's distractors, a block pushed off). A block lying across the area's edge has
# its centre up to half a block outside it: that much is still sorted, anything farther out is ignored.
WORK_AREA_MARGIN_M = BLOCK_SIZE / 2


def split_on_work_area(objects: list[Any], margin: float = WORK_AREA_MARGIN_M) -> tuple[list[Any], list[Any]]:
    """(on, off): the objects whose table position (the block's centre: the detection's p_world, calibration.yaml's
    correction applied) lies on the work area or at most ``margin`` outside it, and the others, each in order."""
    on, off = [], []
    for o in objects:
        (on if point_in_work_area(o.position[0], o.position[1], -margin) else off).append(o)
    return on, off


def parse_targets(text: str | list[str], flag_name: str = "--targets") -> tuple[str, ...]:
    """Comma-separated labels, in order, once each (checked against the catalogue by ``check_labels``)."""
    items = [t.strip() for t in (text.split(",") if isinstance(text, str) else text) if t.strip()]
    return tuple(dict.fromkeys(items))


def check_labels(labels: tuple[str, ...] | list[str], cat: Catalogue, flag_name: str) -> None:
    for t in labels:
        if t not in cat:
            raise ConfigError(f"unknown label; use {', '.join(cat.labels)}", key=flag_name, value=t)


def parse_places(items: list[str]) -> dict[str, tuple[float, float, float]]:
    """``--place LABEL=X,Y,Z`` (repeatable) -> {label: (x, y, z)}."""
    places = {}
    for item in items:
        label, _, xyz = str(item).partition("=")
        places[label] = flags.floats(xyz, 3, "--place")
    return places  # type: ignore[return-value]


def check_places_reachable(places: dict[str, tuple[float, float, float]], labels: tuple[str, ...],
                           profile: RobotProfile, block_size: float) -> None:
    """Every place position, at each height of its stack, must be reachable (checked before anything moves)."""
    observation = profile.poses.observation
    for label in labels:
        x, y, z = places[label]
        for k in range(MAX_STACK):
            for tz in place_tool_heights(z + k * block_size):
                why = reachable_from(observation, (x, y, tz), profile)
                if why is not None:
                    raise UnreachableError(f"place position of {label} {places[label]} is unreachable ({why} "
                                           f"at tool height {tz:.3f}); nothing moved")


@dataclass(frozen=True)
class Settings(TableFlags):
    targets: tuple[str, ...] = flag((), "labels to sort, comma-separated (default: every label of the catalogue)",
                                    parse=parse_targets)
    place: dict[str, tuple[float, float, float]] = flag(
        default_factory=dict, help="override a label's place position (block centre, metres); repeatable",
        metavar="LABEL=X,Y,Z", repeat=True, parse=parse_places)
    stable_frames: int = flag(STABLE_FRAMES, f"frames a block must stay within {STABLE_MM:g} mm before the arm "
                              f"moves (default {STABLE_FRAMES})", check=flags.at_least(1))
    heartbeat_timeout: float = flag(HEARTBEAT_TIMEOUT, "seconds without ~/heartbeat before the app exits, once a "
                                    f"client has sent one (default {HEARTBEAT_TIMEOUT:g})")
    # Every label's place position (block centre): the defaults with the --place overrides.
    places: dict[str, tuple[float, float, float]] = derived(default_factory=dict)
    stable_mm: float = derived(STABLE_MM)
    autostart: bool = derived(True)  # enter, target everything and enable sorting at start (the CLI's run)
    finish_when_done: bool = derived(True)
    idle_timeout: float = derived(1.5)  # seconds at the observation pose with nothing to sort: done
    max_attempts: int = derived(MAX_ATTEMPTS)
    max_blocks: int | None = derived(None)  # stop after this many blocks (positioning_clamp: one)

    def resolve(self, ctx: FlagContext) -> Self:
        s = super().resolve(ctx)
        assert s.table is not None
        cat = s.table.cat  # checked against the lab_config when read: every colour has its range
        targets = s.targets or cat.labels
        check_labels(targets, cat, flags.flag_of(s, "targets"))
        check_labels(list(self.place), cat, "--place")
        places = {**cat.place_positions, **self.place}
        check_places_reachable(places, targets, ctx.profile, cat.block_size)
        return replace(s, targets=targets, places=places)


@dataclass
class Retry:
    """A block to pick again: where it was, its number, the attempts so far, and the grasps that came down on
    something (the next try closes along another axis or opens narrower)."""

    label: str
    xy: tuple[float, float]
    block: int
    attempts: int
    failed_grasps: tuple[Grasp, ...] = ()

    def matches(self, o: Any) -> bool:
        return self.label == o.label and math.dist(self.xy, o.position[:2]) < RETRY_RADIUS


@dataclass
class Track:
    """One block as seen across frames (by the association's index)."""

    index: int
    label: str
    history: deque = field(default_factory=lambda: deque(maxlen=STABLE_FRAMES))
    last: Any = None  # the block's TableObject in the latest frame

    def stable(self, frames: int, mm: float) -> bool:
        if len(self.history) < frames:
            return False
        pts = np.array(list(self.history)[-frames:])
        return bool(np.max(np.linalg.norm(pts[:, :2] - pts[-1, :2], axis=1)) * 1000.0 <= mm)


class ColorSorting(App):
    video_window = "result_image"
    WINDOWS = (Window("BGR"), Window("result_image", "~/image_result"))
    node_name = "color_sorting"

    def __init__(self, graph: Graph, ctx: AppContext, s: Settings, detector: DetectorFactory | None = None
                 ) -> None:
        super().__init__(graph, ctx, self.node_name)
        self.s = s
        # What finds the objects to sort (armsight.vision.table_objects.ObjectDetector, built once the camera
        # is known); the default finds the colour and tag blocks.
        self.detector = detector or block_detector
        self.arm = Manipulator(self)
        self.targets: tuple[str, ...] = s.targets
        self.entered = False
        self.init_done = False
        self.enabled = False
        self.view: TableView | None = None
        self.sightings = Sightings({}, s.unseen_warning)
        self.camera_info: Any = None
        self.keeper = IndexKeeper()
        self.tracks: dict[int, Track] = {}
        self.frames = 0
        self.looking = False
        self.candidate: tuple[Track, Grasp] | None = None  # a stable block and a free grasp: pick it
        self.blocked_labels: list[str] = []
        self.stacks: dict[str, int] = {label: 0 for label in s.places}
        # Blocks that slipped or were blocked: picked again as the same block when one of their label lies near
        # (a dropped block lands close to where it was taken from).
        self.retries: list[Retry] = []
        self.skipped_spots: dict[tuple[str, int, int], str] = {}
        self.results: list[dict[str, Any]] = []
        self.blocks_seen = 0
        self.block_no = 0
        self.told_outside = False  # the first detection outside the work area is logged (debug), not the rest
        self._task = None
        self._heartbeat_timer = None
        self._image_sub = None
        self.create_subscription(CameraInfo, N.CAMERA_INFO, self._on_info)
        self._objects_pub = self.create_publisher(ObjectsInfo, "~/objects")
        self.create_service(Trigger, N.ENTER, self._srv_enter)
        self.create_service(Trigger, N.EXIT, self._srv_exit)
        self.create_service(SetBool, N.ENABLE_SORTING, self._srv_enable)
        self.create_service(SetStringList, N.SET_TARGET, self._srv_set_target)
        self.create_service(Trigger, N.INIT_FINISH, self._srv_init_finish)
        self.create_service(SetBool, N.HEARTBEAT, self._srv_heartbeat)

    # ---- services ------------------------------------------------------------------------------------

    def start(self) -> None:
        if self.s.autostart:
            self._srv_enter(Trigger.Request(), Trigger.Response())
            self._srv_enable(SetBool.Request(True), SetBool.Response())

    def _srv_enter(self, req: Any, resp: Trigger.Response) -> Trigger.Response:
        if not self.entered:
            self.entered = True
            self.get_logger().info("enter")
            self._task = self.create_task(self._main(), "sorting")
        resp.success, resp.message = True, "entered"
        return resp

    def _srv_exit(self, req: Any, resp: Trigger.Response) -> Trigger.Response:
        self.get_logger().info("exit")
        self._exit("exit requested")
        resp.success, resp.message = True, "exited"
        return resp

    def _exit(self, reason: str) -> None:
        self.enabled = False
        self.entered = False
        self._look(False)
        if self._task is not None:
            self._task.cancel()
            self._task = None
        if self._heartbeat_timer is not None:
            self._heartbeat_timer.cancel()
        self.finish(reason)

    def _srv_enable(self, req: SetBool.Request, resp: SetBool.Response) -> SetBool.Response:
        self.enabled = bool(req.data)
        self.get_logger().info(f"enable_sorting {self.enabled}")
        resp.success, resp.message = True, f"sorting {'on' if self.enabled else 'off'}"
        return resp

    def _srv_set_target(self, req: SetStringList.Request, resp: SetStringList.Response) -> SetStringList.Response:
        try:
            targets = parse_targets(list(req.data))
        except ConfigError as exc:
            resp.success, resp.message = False, str(exc)
            return resp
        self.targets = targets
        self.candidate = None
        resp.success, resp.message = True, f"targets {', '.join(targets)}"
        self.report(f"targets {', '.join(targets)}", event="targets", targets=list(targets))
        return resp

    def _srv_init_finish(self, req: Any, resp: Trigger.Response) -> Trigger.Response:
        resp.success = self.init_done
        resp.message = "ready" if self.init_done else "starting"
        return resp

    def _srv_heartbeat(self, req: SetBool.Request, resp: SetBool.Response) -> SetBool.Response:
        if self._heartbeat_timer is not None:
            self._heartbeat_timer.cancel()
        if req.data:
            self._heartbeat_timer = self.create_timer(self.s.heartbeat_timeout, self._heartbeat_lost)
        resp.success = True
        return resp

    def _heartbeat_lost(self) -> None:
        self.get_logger().warning(f"no heartbeat for {self.s.heartbeat_timeout:.1f} s: exiting")
        self._exit("heartbeat lost")

    # ---- seeing --------------------------------------------------------------------------------------

    def _on_info(self, msg: CameraInfo) -> None:
        self.camera_info = camera_model(msg)

    def _look(self, on: bool) -> None:
        self.looking = on
        if on and self._image_sub is None:
            self._image_sub = self.create_subscription(Image, N.IMAGE_RAW, self._on_image)
        elif not on and self._image_sub is not None:
            self.destroy_subscription(self._image_sub)
            self._image_sub = None

    def _reset_tracks(self) -> None:
        self.keeper.reset()
        self.tracks = {}
        self.candidate = None

    def _on_image(self, msg: Image) -> None:
        if self.camera_info is None:
            return
        if self.view is None:
            self.view = TableView(self.s.table, self.camera_info, self.arm_pulses(), self.profile,
                                  detector=self.detector)
            self.sightings = colour_sightings(self.s.table, self.targets, self.s.unseen_warning)
        self.frames += 1
        bgr = image_array(msg)
        detected = self.view.detect(bgr)
        objects, outside = split_on_work_area(detected)
        if outside and not self.told_outside:
            self.told_outside = True
            o = outside[0]
            self.get_logger().debug(f"ignoring what is seen outside the work area, first {o.label} at "
                                    f"({o.position[0]:.3f}, {o.position[1]:.3f}) m")
        self.sightings.note(self.get_clock().now(), [o.label for o in objects], self.get_logger())
        idx = self.keeper.update([o.label for o in objects], [o.center_px for o in objects])
        seen = set()
        for i, o in zip(idx, objects, strict=True):
            tr = self.tracks.get(i)
            if tr is None or tr.label != o.label:
                tr = self.tracks[i] = Track(i, o.label, deque(maxlen=max(self.s.stable_frames, 2)))
            tr.history.append(o.position)
            tr.last = o
            seen.add(i)
        for i in list(self.tracks):
            if i not in seen:
                del self.tracks[i]
        if self.looking and self.candidate is None:
            # Whatever stands outside the area is no block to sort, but a finger must still keep off it.
            self.candidate = self._choose(detected)
        self._draw(msg, bgr, objects)

    def _spot(self, o: Any) -> tuple[str, int, int]:
        """A block's identity between looks: its label and where it lies (to the centimetre)."""
        return o.label, int(round(o.position[0] * 100)), int(round(o.position[1] * 100))

    def _choose(self, objects: list[Any]) -> tuple[Track, Grasp] | None:
        waiting = [t for t in self.tracks.values()
                   if t.label in self.targets and self._spot(t.last) not in self.skipped_spots]
        stable = [t for t in waiting if t.stable(self.s.stable_frames, self.s.stable_mm)]
        assert self.view is not None
        # Rather than stop when every block left is hemmed in, try the grasp that touches its neighbours
        # least. Should a finger come down on one, the arm backs off before closing (and the nudge often
        # frees the way); a block keeps its attempts across tries.
        avoid: dict[int, tuple[Grasp, ...]] = {}
        for t in stable:
            r = next((r for r in self.retries if r.matches(t.last)), None)
            if r is not None and r.failed_grasps:
                avoid[t.index] = r.failed_grasps
        choice = choose_grasp([(t.index, t.last) for t in stable], objects, self.view.mapping, GRASP_RULES,
                              force_when_hemmed=len(stable) == len(waiting), avoid=avoid)
        self.blocked_labels = [self.tracks[k].label for k in choice.blocked]
        if choice.key is None or choice.grasp is None:
            return None
        track = self.tracks[choice.key]
        if choice.forced:
            self.get_logger().info(f"every block is hemmed in; trying {track.label} where it touches least")
        return track, choice.grasp

    def _draw(self, msg: Image, bgr: np.ndarray, objects: list[Any]) -> None:
        stamp, frame_id = msg.header.stamp_s, msg.header.frame_id
        if self._objects_pub.get_subscription_count() > 0:
            self._objects_pub.publish(ObjectsInfo(msg.header, [object_info(o) for o in objects]))
        self.show("BGR", bgr, stamp, frame_id)
        if not self.watched("result_image"):
            return  # nobody looks: nothing to draw
        out = bgr.copy()
        if self.view is not None and self.view.roi is not None:
            x, y, w, h = self.view.roi.box
            cv2.rectangle(out, (x, y), (x + w, y + h), (0, 255, 255), 1)
        chosen = self.candidate[0].last if self.candidate is not None else None
        out = draw_objects(out, objects, bold=chosen, catalogue=self.s.table.cat)
        cv2.putText(out, f"placed {self.placed}  skipped {self.skipped}", (10, 22), cv2.FONT_HERSHEY_SIMPLEX,
                    0.6, (255, 255, 255), 2, cv2.LINE_AA)
        self.show("result_image", out, stamp, frame_id)

    # ---- acting --------------------------------------------------------------------------------------

    @property
    def placed(self) -> int:
        return sum(1 for r in self.results if r["result"] == "placed")

    @property
    def skipped(self) -> int:
        return sum(1 for r in self.results if r["result"] == "skipped")

    def _main(self) -> Generator[Any, None, None]:
        yield from self.arm.observe(settle=0.3)
        self.init_done = True
        while self.entered:
            if not self.enabled:
                yield lambda: self.enabled or not self.entered
                continue
            self._reset_tracks()
            self._look(True)
            deadline, looked_from = self.get_clock().now() + self.s.idle_timeout, self.frames
            yield lambda d=deadline, f=looked_from: (self.candidate is not None or not self.enabled
                                                     or self._looked_long_enough(self.get_clock().now(), d, f))
            if self.candidate is None:
                self._look(False)
                if self.blocked_labels:
                    self.get_logger().info(f"no free grasp for {', '.join(self.blocked_labels)}")
                if self.enabled and self.s.finish_when_done:
                    self._finish_sorting()
                    return
                continue
            self._look(False)
            track, grasp = self.candidate
            self.candidate = None
            yield from self._handle(track.last, grasp)
            self.tracks = {}  # seen before the arm moved: stale
            yield from self.arm.observe()
            if self.s.max_blocks is not None and len(self.results) >= self.s.max_blocks:
                self._finish_sorting()
                return

    def _looked_long_enough(self, now: float, deadline: float, frames_from: int) -> bool:
        """Whether a look that found nothing to pick may end: its idle time is over and it has seen enough
        frames (``stable_frames`` since ``frames_from``) for a block to have become stable. On the wall's clock
        (a real or ROS 2 arm) one slow frame, the detector's one-time set-up on a slow or loaded machine, can
        take the whole idle time; under the simulator the camera's 30 frames a second come long before."""
        return now >= deadline and self.frames - frames_from >= self.s.stable_frames

    def _block_number(self, o: Any) -> tuple[int, int, tuple[Grasp, ...]]:
        """(block number, attempt, the grasps that met something) for a block about to be picked: a retry of
        one that slipped or was blocked nearby, or the next block."""
        for i, r in enumerate(self.retries):
            if r.matches(o):
                del self.retries[i]
                return r.block, r.attempts + 1, r.failed_grasps
        self.block_no += 1
        return self.block_no, 1, ()

    def _handle(self, o: Any, grasp: Grasp) -> Generator[Any, None, None]:
        spot = self._spot(o)
        block, attempt, failed = self._block_number(o)
        total = self._total(block)
        label = o.label
        position = self.s.table.calibration.kinematics.apply(np.asarray(o.position, dtype=float))
        position = position + [grasp.offset[0], grasp.offset[1], 0.0]
        pick = yield from self.arm.plan_pick(position, grasp.finger_yaw, grasp.open_pulse)
        stack = self.stacks[label]
        place_at = np.array(self.s.places[label], dtype=float) + [0.0, 0.0, stack * self.s.table.cat.block_size]
        place = (yield from self.arm.plan_place(place_at, 0.0)) if stack < MAX_STACK else \
            f"the {label} stack is full"
        where = f"({o.position[0]:.3f}, {o.position[1]:.3f})"
        if isinstance(pick, str) or isinstance(place, str):
            why = pick if isinstance(pick, str) else place
            self._skip(spot, block, total, label, where, f"unreachable: {why}")
            return
        assert isinstance(pick, PickPlan) and isinstance(place, PlacePlan)
        self.report(f"block {block} of {total}: {label} at {where}, grasp yaw {grasp.finger_yaw:.0f}"
                    + (f" (attempt {attempt})" if attempt > 1 else ""),
                    event="pick", block=block, of=total, label=label,
                    position=[round(v, 4) for v in o.position], attempt=attempt)
        outcome = yield from self.arm.pick(pick, carry_to=place.transit)
        if outcome == "held":
            placed = yield from self.arm.place(place)
            outcome = "held" if placed else "slipped"
        if outcome != "held":
            yield from self.arm.gripper(self.profile.gripper.open_pulse)
            what = {"slipped": "slipped from the gripper", "blocked": "could not be reached: a finger met "
                    "something on the way down"}[outcome]
            if attempt >= self.s.max_attempts:
                self._skip(spot, block, total, label, where, f"{outcome} {attempt} times")
            else:
                if outcome == "blocked":
                    failed = (*failed, grasp)
                self.retries.append(Retry(label, (o.position[0], o.position[1]), block, attempt, failed))
                self.report(f"block {block}: {label} {what}; trying again", event=outcome, block=block,
                            label=label, attempt=attempt)
            return
        self.stacks[label] += 1
        self.results.append({"block": block, "label": label, "result": "placed",
                             "from": [round(v, 4) for v in o.position],
                             "to": [round(v, 4) for v in place_at.tolist()], "attempts": attempt,
                             "t": round(self.get_clock().now(), 3),
                             "servo_limit_s": round(self.arm.servo_limit_s, 3)})
        self.report(f"block {block} of {total}: {label} placed", event="placed", block=block, of=total,
                    label=label, attempts=attempt)

    def _skip(self, spot: tuple[str, int, int], block: int, total: int, label: str, where: str, why: str) -> None:
        self.skipped_spots[spot] = why
        self.results.append({"block": block, "label": label, "result": "skipped", "reason": why,
                             "t": round(self.get_clock().now(), 3),
                             "servo_limit_s": round(self.arm.servo_limit_s, 3)})
        self.get_logger().warning(f"skipping {label} at {where}: {why}")
        self.report(f"block {block} of {total}: {label} skipped ({why})", event="skipped", block=block,
                    of=total, label=label, reason=why)

    def _total(self, current: int) -> int:
        """Blocks known so far: the ones numbered, plus those in view still to sort (the block being
        picked is in view too)."""
        waiting = sum(1 for t in self.tracks.values()
                      if t.label in self.targets and self._spot(t.last) not in self.skipped_spots)
        self.blocks_seen = max(self.blocks_seen, self.block_no + waiting - 1, current)
        return self.blocks_seen

    def _finish_sorting(self) -> None:
        # A block that slipped and was never seen near there again fell out of the work area: lost.
        for r in self.retries:
            (x, y), label = r.xy, r.label
            self._skip((label, int(round(x * 100)), int(round(y * 100))), r.block, self.blocks_seen, label,
                       f"({x:.3f}, {y:.3f})", "lost: not seen again after it slipped")
        self.retries = []
        left = [t.label for t in self.tracks.values() if t.label in self.targets]
        text = f"done: {self.placed} placed, {self.skipped} skipped"
        if left:
            text += f", left on the table: {', '.join(sorted(left))}"
        self.report(text, event="done", placed=self.placed, skipped=self.skipped, left=sorted(left))
        self.finish("done")

    def use_lab_config(self, lab: Any) -> bool:
        assert self.s.table is not None
        self.s = replace(self.s, table=replace(self.s.table, lab=lab))
        self.view = None  # rebuilt with the new ranges at the next frame
        return True

    def scene_reset(self) -> None:
        """The simulator laid the blocks out anew: the place positions are empty again."""
        self.stacks = {label: 0 for label in self.stacks}
        self.skipped_spots.clear()
        self.retries = []
        self._reset_tracks()

    def summary(self) -> dict[str, Any]:
        return {"app": "color_sorting", "targets": list(self.targets), "placed": self.placed,
                "skipped": self.skipped, "blocks": self.block_no, "frames": self.frames,
                "results": self.results}


def _scenario(args: argparse.Namespace) -> dict[str, Any]:
    """The default sorting scene: each catalogue label as often as its scene_count says (--config-dir's)."""
    cat = catalogue_for(getattr(args, "config_dir", None))
    return {"labels": cat.scene_labels(), "catalogue": cat}


SPEC = AppSpec(name="color_sorting", summary=__doc__.splitlines()[0],
               create=lambda g, ctx, s: ColorSorting(g, ctx, s), settings_type=Settings,
               default_duration=150.0, scenario=_scenario, records_by_default=True)
