"""What every app is built on: :class:`AppSpec` (how the CLI and bringup find and configure an app),
:class:`AppContext` (what bringup hands it) and :class:`App` (a graph node with the course's windows,
progress lines and a summary, plus helpers to move the arm through the graph).

An app never touches a device: it moves the arm by publishing :class:`ServosPosition` on
``servo_controller``, knows where the servos are from the latest ``/controller_manager/servo_states`` (kept
by a subscription, so reading it never waits), asks ``/kinematics/set_pose_target`` for IK with a call
whose answer a task awaits (``resp = yield self.solve_async(...)``), and sees through
``/depth_cam/rgb/image_raw``.
"""

from __future__ import annotations

import argparse
import json
from collections import Counter, deque
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from armsight.apps.interrupted_move import (
    AT_GOAL_PULSES,
    RESEND_END_WAIT_S,
    STATE_AFTER_RETURN_WAIT_S,
    SentMove,
    resend_duration,
)
from armsight.config.yaml_io import to_plain
from armsight.graph import Future, Graph, Node, qos_profile_latched_state, qos_profile_latest_image
from armsight.graph import names as N
from armsight.graph.executor import Task, TaskStep
from armsight.graph.futures import GraphError
from armsight.graph.messages import Event, Image, ServosPosition, ServoStateList, SetPoseTarget, image_from_array
from armsight.graph.wire_form import event_message
from armsight.robot.profile import RobotProfile

# Progress events an app keeps (the latest); counts of every one ever reported stay exact.
EVENTS_KEEP = 1000


@dataclass(frozen=True)
class Window:
    """One window the course shows (``cv2.imshow``), published as a ``sensor_msgs/msg/Image`` on ``topic``
    (``~/<name>`` unless the course names it, e.g. ``/color_detection/result_image``)."""

    name: str
    topic: str | None = None

    @property
    def topic_name(self) -> str:
        return self.topic or f"~/{self.name}"


@dataclass(frozen=True)
class MovingTarget:
    """A tracking app's target, as bringup moves it in the simulator (the app itself never sees the
    simulator): ``plane`` is ``table`` (a block or tag block riding a table-parallel path at the block-top
    height) or ``upright`` (the face billboard); ``start_pulses`` the pose the app tracks from (None: the
    profile's home pose); ``roi_flag`` the settings field that takes the target's box in the first frame
    ("X,Y,W,H"), filled in under the simulator when not given."""

    plane: str
    start_pulses: tuple[int, ...] | None = None
    roi_flag: str | None = None


@dataclass(frozen=True)
class AppSpec:
    """One runnable app. ``settings_type`` is the app's settings dataclass: its fields are the app's flags
    (:mod:`armsight.apps.flags`), validated into an instance that ``create`` gets (bad input raises
    :class:`armsight.errors.ConfigError` before anything is built or moved); None: the app has no flags."""

    name: str
    summary: str
    create: Callable[[Graph, AppContext, Any], App]
    settings_type: type | None = None
    needs_arm: bool = True  # False: runs on a camera alone (``--camera file:...`` with no robot)
    default_duration: float = 5.0  # simulated seconds when ``--duration`` is not given
    # ScenarioConfig fields (armsight.sim.scenario) of the app's default simulated scene.
    scenario: Callable[[argparse.Namespace], dict[str, Any]] | None = None
    # Without --out/--video, still leave runs/<UTC time>/summary.json and a video (the README's main job).
    records_by_default: bool = False
    # A tracking app: what its target is (bringup's run and eval tracking move it along --path).
    moving_target: MovingTarget | None = None


@dataclass
class AppContext:
    """What bringup gives an app besides the graph."""

    profile: RobotProfile
    is_sim: bool = True
    emit: Callable[[str, dict[str, Any]], None] | None = None  # progress line sink (text, fields)
    config_dir: Path | None = None  # where transform.yaml / lab_config.yaml / calibration.yaml live
    options: dict[str, Any] = field(default_factory=dict)
    # --robot remote: the world's reach over the network (armsight.bringup.world_link.WorldLink: ``drops``, how
    # many times it was lost, and ``out_of_reach``); None in one process, where no move is ever cut off.
    link: Any = None


class App(Node):
    """A graph node that is also an app of the course.

    ``WINDOWS`` lists the windows the course shows (``"BGR"``, ``"result_image"``, ``"lab_image"`` ...), each
    an Image topic that ``show`` publishes on while anyone subscribes (nothing is built for nobody): bringup's
    ``--out`` subscribes and writes them as ``<name>.png``, ``--video`` puts ``video_window`` beside the
    overview camera, a recorder records them. ``report`` prints a line as the course does (or a JSON line with
    ``--json``); ``summary()`` is what the run returns and writes.

    With ``--robot remote`` (``ctx.link``) every task the app creates goes on after a network drop only once
    the move the drop cut short has been sent again and has ended (:mod:`armsight.apps.interrupted_move`).
    """

    video_window: str | None = "result_image"
    WINDOWS: ClassVar[tuple[Window, ...]] = ()

    def __init__(self, graph: Graph, ctx: AppContext, name: str) -> None:
        super().__init__(graph, name)
        self.ctx = ctx
        self.profile = ctx.profile
        self._window_pubs = {w.name: self.create_publisher(Image, w.topic_name, qos_profile_latest_image)
                             for w in type(self).WINDOWS}
        self.events: deque[dict[str, Any]] = deque(maxlen=EVENTS_KEEP)
        self.events_total = 0
        self.event_counts: Counter[str] = Counter()  # by the record's ``event`` field ("" when it has none)
        self.servo_state: ServoStateList | None = None  # the latest read-back of every servo
        # The arm servos' goals (what the servo controller was last told; every state carries them) and the stamp
        # of the first state that carried them: when, by the controller's clock, the last move reached it.
        self.arm_goals: tuple[int, ...] | None = None
        self.arm_goals_since: float | None = None
        self._servo_pub = self.create_publisher(ServosPosition, N.SERVO_CONTROLLER)
        self.create_subscription(ServoStateList, N.SERVO_STATES, self._on_servo_state, qos_profile_latched_state)
        self._ik = self.create_client(SetPoseTarget, N.SET_POSE_TARGET)
        self._events_pub = self.create_publisher(Event, N.EVENTS, 100)
        # --robot remote: the last command and every servo's last goal, for finishing a move a drop cut short
        self._link = ctx.link
        self._last_move: SentMove | None = None
        self._commanded: dict[int, int] = {}
        self._drops_handled = 0 if ctx.link is None else ctx.link.drops
        self._finishing_move = False

    # ---------------------------------------------------------------- lifecycle

    def window_topics(self) -> dict[str, str]:
        """Window name -> its topic (resolved)."""
        return {name: pub.topic_name for name, pub in self._window_pubs.items()}

    def watched(self, window: str) -> bool:
        """Someone subscribes to the window: worth drawing it."""
        pub = self._window_pubs.get(window)
        return pub is not None and pub.get_subscription_count() > 0

    def show(self, window: str, image: np.ndarray, stamp: float | None = None, frame_id: str = "") -> None:
        """cv2.imshow's part: publish a course window (mono8 for one channel, else bgr8) to whoever watches."""
        pub = self._window_pubs.get(window)
        if pub is None:
            raise GraphError(f"{self.get_name()} shows a window it does not declare in WINDOWS: {window!r}")
        if pub.get_subscription_count() == 0:
            return
        t = self.get_clock().now() if stamp is None else float(stamp)
        pub.publish(image_from_array(image, "mono8" if image.ndim == 2 else "bgr8", t, frame_id))

    def start(self) -> None:
        """Called once every node of the run exists (bringup's launch)."""

    def summary(self) -> dict[str, Any]:
        return {"app": self.get_name(), "events": self.events_total}

    def use_lab_config(self, lab: Any) -> bool:
        """Go on with these LAB thresholds (a LabConfig: the dashboard's tuner saved them); False when the app
        reads none. Called in the executor's thread, between frames."""
        return False

    def finish(self, reason: str = "done") -> None:
        """End the run (the app has done its job, or was told to exit)."""
        self.graph.shutdown(reason)

    def report(self, text: str, **fields: Any) -> None:
        record = {"t": round(self.get_clock().now(), 3), "app": self.get_name(), **fields}
        self.events.append(record)
        self.events_total += 1
        self.event_counts[str(fields.get("event", ""))] += 1
        if self.ctx.emit is not None:
            self.ctx.emit(text, record)
        if self._events_pub.get_subscription_count() > 0:
            self._events_pub.publish(event_message(record))

    # ---------------------------------------------------------------- the arm, through the graph

    def move_servos(self, duration: float, positions: Sequence[tuple[int, int]]) -> None:
        # whole pulses, as the bus takes them (truncated, as the course's int() does)
        targets = [(int(i), int(p)) for i, p in positions]
        if self._link is not None and targets:
            now = self.read_pulses()
            self._last_move = SentMove(tuple(targets), float(duration),
                                       {sid: now[sid] for sid, _ in targets if sid in now})
            self._commanded.update(targets)
        self._servo_pub.publish(ServosPosition.of_pulses(duration, targets))

    def move_arm(self, duration: float, pulses5: Sequence[int], gripper: int | None = None) -> None:
        ids = self.profile.arm_servo_ids
        pos = [(i, int(round(p))) for i, p in zip(ids, pulses5, strict=True)]
        if gripper is not None:
            pos.append((self.profile.gripper.servo_id, int(gripper)))
        self.move_servos(duration, pos)

    def move_gripper(self, duration: float, pulse: int) -> None:
        self.move_servos(duration, [(self.profile.gripper.servo_id, int(pulse))])

    def _on_servo_state(self, msg: ServoStateList) -> None:
        goals = {s.id: s.goal for s in msg.servo_state}
        arm = tuple(goals.get(i, -1) for i in self.profile.arm_servo_ids)
        if arm != self.arm_goals:
            self.arm_goals, self.arm_goals_since = arm, msg.header.stamp_s
        self.servo_state = msg
        if self._last_move is not None:
            self._last_move.on_state(msg.header.stamp_s, goals)

    def has_arm(self) -> bool:
        """A servo controller is on the graph (not with ``--robot none``)."""
        return self.count_publishers(N.SERVO_STATES) > 0

    def read_pulses(self) -> dict[int, int]:
        """Pulses of every servo (arm 1..5 and the gripper) as last read back; empty before the first state."""
        return self.servo_state.positions() if self.servo_state is not None else {}

    def arm_pulses(self) -> list[int] | None:
        p = self.read_pulses()
        ids = self.profile.arm_servo_ids
        return [p[i] for i in ids] if all(i in p for i in ids) else None

    def solve_async(self, position: Sequence[float], pitch: float | None = None,
                    pitch_range: tuple[float, float] | None = None, resolution: float = 1.0,
                    roll: float = 0.0) -> Future:
        """Ask the kinematics service for pulses; the future's response says whether it is reachable
        (``success``). In a task: ``resp = yield self.solve_async(...)``."""
        poses = self.profile.poses
        req = SetPoseTarget.Request(
            position=np.array(position, dtype=float),
            pitch=float(poses.pick_pitch_deg if pitch is None else pitch),
            pitch_range=np.array(pitch_range or poses.pitch_range_deg, dtype=float),
            resolution=float(resolution), roll=float(roll))
        return self._ik.call_async(req)

    def go_to(self, pulses5: Sequence[int], duration: float, gripper: int | None = None,
              settle: float = 0.0) -> Generator[float, None, None]:
        """A task step: move the arm and wait for the ramp (and ``settle`` more) to finish."""
        self.move_arm(duration, pulses5, gripper)
        yield duration + settle

    def move_duration(self, pulses5: Sequence[int], minimum: float = 0.3, deg_per_s: float = 120.0) -> float:
        """How long a smooth move to ``pulses5`` should take: the largest joint change at ``deg_per_s``."""
        current = self.arm_pulses()
        if current is None:
            return max(minimum, 1.0)
        change = max(abs(a - b) for a, b in zip(pulses5, current, strict=True)) * 0.24
        return max(minimum, round(change / deg_per_s, 3))

    # ---------------------------------------------------------------- a network drop (--robot remote)

    def create_task(self, gen: Generator[TaskStep, Any, Any], name: str = "task") -> Task:
        if self._link is not None:
            gen = self._past_drops(gen)
        return super().create_task(gen, name)

    def _past_drops(self, gen: Generator[TaskStep, Any, Any]) -> Generator[TaskStep, Any, Any]:
        """``gen``'s steps as they are, but after a wait during which the world was lost: first the move the
        drop cut short is finished (:meth:`_finish_interrupted_move`), then ``gen`` goes on."""
        sent: Any = None
        raised: BaseException | None = None
        while True:
            try:
                step = gen.send(sent) if raised is None else gen.throw(raised)
            except StopIteration as stop:
                return stop.value
            sent, raised = None, None
            try:
                sent = yield step
            except GeneratorExit:
                gen.close()
                raise
            except Exception as exc:  # noqa: BLE001 - what the step's future raised, handed on to gen
                raised = exc
            if self._finishing_move or self._link.drops != self._drops_handled:
                yield from self._finish_interrupted_move()

    def _finish_interrupted_move(self) -> Generator[TaskStep, Any, None]:
        """Once the world is back after a drop: when the world's servo controller no longer holds the last
        move's goals (it stopped the arm) and the arm, read back, is not at them, send the same goals again over
        the rest of its ramp (:func:`resend_duration`; every other servo whose last goal the stop dropped, the
        gripper's squeeze on a held block, with it) and wait until the servo states say its ramp has ended and
        the arm is at its goals (or, should something hold it back, RESEND_END_WAIT_S after the ramp). A drop
        while the arm was idle sends nothing. One task does it; the app's other tasks wait for it."""
        link = self._link
        if self._finishing_move:
            yield lambda: not self._finishing_move
            return
        self._finishing_move = True
        try:
            while self._drops_handled != link.drops:
                self._drops_handled = link.drops
                yield lambda: not link.out_of_reach
                # where the arm is now and what the controller holds: a state from after the world's return
                back = self.get_clock().now()
                yield lambda back=back: ((self.servo_state is not None and self.servo_state.header.stamp_s >= back)
                                         or self.get_clock().now() >= back + STATE_AFTER_RETURN_WAIT_S)
                move, state = self._last_move, self.servo_state
                if move is None or state is None:
                    continue
                goals = {s.id: s.goal for s in state.servo_state}
                positions = state.positions()
                # Not whether its ramp had ended by the states: the servos trail their ramp, and a stop just
                # after its end leaves the arm short of the goals all the same.
                if move.held_by(goals) or not move.left_to_go(positions):
                    continue
                mine = dict(move.targets)
                also = tuple((sid, goal) for sid, goal in self._commanded.items()
                             if sid not in mine and goals.get(sid) != goal and sid in positions
                             and abs(positions[sid] - goal) > AT_GOAL_PULSES)
                duration = resend_duration(move, positions, self.profile, also)
                self.get_logger().warning(
                    f"the world is back after a network drop: the move it cut short is sent again, goals "
                    f"{mine} from {dict((sid, positions.get(sid)) for sid in mine)}"
                    + (f" (with {dict(also)}, which the stop let go)" if also else "")
                    + f" over {duration:g} s (it was {move.duration:g} s); the sequence goes on once it has ended")
                self.move_servos(duration, [*move.targets, *also])
                resent, until = self._last_move, self.get_clock().now() + duration + RESEND_END_WAIT_S
                yield duration
                # (the arm's servos: fingers closing on a block stop at its faces, short of their goal)
                yield lambda resent=resent, until=until: (
                    (resent.ended and not resent.left_to_go(self.read_pulses(), among=self.profile.arm_servo_ids))
                    or link.drops != self._drops_handled or self.get_clock().now() >= until)
        finally:
            self._finishing_move = False


def json_line(record: dict[str, Any]) -> str:
    return json.dumps(to_plain(record), default=str)
