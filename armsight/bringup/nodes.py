"""The nodes bringup starts before any app: the camera, the servo controller and the kinematics service.

They are the only nodes that touch the world (the simulator or the real devices), and only through the
World's interfaces (:mod:`armsight.bringup.world`), so every app runs unchanged on both.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from armsight.bringup.world import World
from armsight.graph import Graph, Node, qos_profile_latched_state, qos_profile_latest_image
from armsight.graph import names as N
from armsight.graph.messages import (
    PULSE_UNIT,
    CameraInfo,
    Header,
    Image,
    JointState,
    ServosPosition,
    ServoState,
    ServoStateList,
    SetPoseTarget,
    Trigger,
    camera_info,
    image_from_array,
)
from armsight.robot.pose_target import SetPoseTargetRequest, handle_set_pose_target

CAMERA_FPS = 30.0
# The servo controller's state rate: under the simulator a read costs microseconds, and a fresher state
# means an app's checks after a move see the arm as it settled; the real bus answers one servo at a time
# over serial, which 20 Hz leaves room for.
SIM_STATE_HZ = 100.0
REAL_STATE_HZ = 20.0
# With apps in other processes (armsight bringup): a move still under way when its commander has said
# nothing for this long is stopped (a trajectory streams a segment every 20 ms).
COMMAND_SILENCE_S = 2.0
GUARD_CHECK_S = 0.05
# A trajectory streams 20 ms segments, so its commander may vanish between two of them: a commander that goes
# less than this after its last segment ended was moving the arm (and the guard stops it; the commander's
# going is seen some time after the process died). An app that finished has stood still for longer
# (color_sorting waits 1.5 s at the observation pose before it is done).
MOVE_GAP_S = 1.0


def init_finish(req: Trigger.Request, resp: Trigger.Response) -> Trigger.Response:
    """``~/init_finish`` (std_srvs/srv/Trigger): the node is up; a remote app waits for this, as the
    course's apps wait for the vendor's nodes."""
    resp.success = True
    resp.message = "ready"
    return resp


class CameraNode(Node):
    """Publishes the world's camera at ``fps`` of the world's clock, while anyone subscribes to the image
    (the course's apps unsubscribe while the arm moves; an unwatched simulated camera costs no rendering).

    When the source ends (the last image of a file or a folder), ``on_end`` is called once. A source that
    returns the same frame object again (a ROS 2 topic with nothing new) publishes nothing that tick.
    """

    def __init__(self, graph: Graph, world: World, fps: float = CAMERA_FPS,
                 on_end: Callable[[], None] | None = None) -> None:
        super().__init__(graph, "depth_cam")
        self.world = world
        self.on_end = on_end
        self.frames = 0
        self.ended = False
        self.last_image: Image | None = None
        self._last_frame: Any = None
        self._image_pub = self.create_publisher(Image, N.IMAGE_RAW, qos_profile_latest_image)
        self._info_pub = self.create_publisher(CameraInfo, N.CAMERA_INFO, qos_profile_latest_image)
        self._frame_listeners: list[Callable[[Image], None]] = []
        self.timer = self.create_timer(1.0 / fps, self._tick)

    def destroy_node(self) -> None:
        super().destroy_node()
        # Let go of the world and of whatever the listeners hold (the run is over).
        self.world = None  # type: ignore[assignment]
        self.on_end = None
        self._frame_listeners.clear()
        self.last_image = None
        self._last_frame = None

    def add_frame_listener(self, fn: Callable[[Image], None]) -> None:
        """Called with every published frame after the subscribers (bringup's recorder)."""
        self._frame_listeners.append(fn)

    def _tick(self) -> None:
        if self.ended or (self._image_pub.get_subscription_count() == 0 and not self._frame_listeners):
            return
        frame = self.world.camera.read()
        if frame is None:
            self.ended = True
            self.timer.cancel()
            if self.on_end is not None:
                self.on_end()
            return
        if frame is self._last_frame:
            return  # a network camera with nothing new since the last tick
        self._last_frame = frame
        self.frames += 1
        header = Header.at(float(frame.stamp), frame.info.frame_id)
        self._info_pub.publish(camera_info(frame.info, header))
        msg = image_from_array(frame.image, "bgr8", header.stamp, header.frame_id)
        self.last_image = msg
        self._image_pub.publish(msg)
        for fn in self._frame_listeners:
            fn(msg)


class ServoControllerNode(Node):
    """``servo_controller`` (ServosPosition) -> the servo bus; the servos read back on
    ``/controller_manager/servo_states`` (ServoStateList) and ``/controller_manager/joint_states``
    (JointState), at ``state_hz`` of the world's clock and once at start. Both are latched (transient
    local): an app created after this node has the arm's state before its first move.

    With ``guard`` (apps in other processes) the arm is stopped where it is when a remote commander's
    ``/servo_controller`` publisher goes away in the middle of a move (its liveliness token: the process died
    or its network dropped), or when a move is still under way and nothing was commanded for
    ``COMMAND_SILENCE_S`` (the network went quiet). A commander that goes while the arm is idle (an app that
    finished) has only left: that is logged, and nothing is stopped."""

    def __init__(self, graph: Graph, world: World, state_hz: float | None = None, guard: bool = False) -> None:
        super().__init__(graph, "controller_manager")
        self.world = world
        self.moves = 0
        self.states = 0
        self.guard_stops: list[str] = []  # why the guard stopped the arm, each time
        self._last_command_at: float | None = None
        self._busy_until: float | None = None  # when the last commanded move ends (world clock)
        profile = world.profile
        self._ids = tuple(profile.all_servo_ids)
        self._joint_names = (*(j.name for j in profile.joints), "gripper")
        # Pulse -> degrees, (scale, centre, offset) per servo: the joints' maps, and the gripper servo's own
        # angle about the middle of its range.
        g = profile.gripper
        self._angle_maps = {j.servo_id: (j.sign * j.deg_per_pulse, j.pulse_centre, j.offset_deg)
                            for j in profile.joints}
        self._angle_maps[g.servo_id] = (g.deg_per_pulse, (g.pulse_min + g.pulse_max) / 2.0, 0.0)
        self._goals: dict[int, int] = {}
        self.create_subscription(ServosPosition, N.SERVO_CONTROLLER, self._on_move)
        self._state_pub = self.create_publisher(ServoStateList, N.SERVO_STATES, qos_profile_latched_state)
        self._joint_pub = self.create_publisher(JointState, N.JOINT_STATES, qos_profile_latched_state)
        hz = state_hz if state_hz is not None else (SIM_STATE_HZ if world.is_sim else REAL_STATE_HZ)
        self.publish_state()
        self.timer = self.create_timer(1.0 / hz, self.publish_state)
        self.create_service(Trigger, N.INIT_FINISH, init_finish)
        if guard:
            graph.transport.watch_remote_publishers(self.resolve(N.SERVO_CONTROLLER), self._on_commander)
            self.create_timer(GUARD_CHECK_S, self._check_silence)

    def destroy_node(self) -> None:
        super().destroy_node()
        self.world = None  # type: ignore[assignment]

    def _on_move(self, msg: ServosPosition) -> None:
        if msg.position_unit not in (PULSE_UNIT, ""):
            self.get_logger().error(f"ignored a move in {msg.position_unit!r}: this controller takes "
                                    f"{PULSE_UNIT!r}")
            return
        pulses = msg.pulses()
        if pulses:
            self.moves += 1
            self.world.bus.move(msg.duration, pulses)
            self._goals.update(pulses)
            now = self.get_clock().now()
            self._last_command_at = now
            self._busy_until = max(self._busy_until or now, now + float(msg.duration))

    def _on_commander(self, who: str, alive: bool) -> None:
        if alive:
            self.get_logger().info(f"a commander appeared: {who}")
        elif self.moving(within=MOVE_GAP_S):
            self.stop_arm(f"the app commanding the arm went away ({who})")
        else:
            # An app that finished (or was killed while the arm stood still) leaves nothing to stop.
            self.get_logger().info(f"the app commanding the arm left ({who}); the arm was idle")

    def moving(self, within: float = 0.0) -> bool:
        """Whether a commanded move is under way (by the world's clock), or ended less than ``within`` ago."""
        return self._busy_until is not None and self.get_clock().now() < self._busy_until + within

    def _check_silence(self) -> None:
        now = self.get_clock().now()
        if self._last_command_at is None or not self.moving():
            return
        if now - self._last_command_at >= COMMAND_SILENCE_S:
            self.stop_arm(f"nothing commanded for {now - self._last_command_at:.1f} s in the middle of a move")

    def stop_arm(self, why: str) -> None:
        """Stop the servos where they are (the move under way is abandoned) and say why."""
        self.world.bus.stop()
        self._busy_until = None
        self._goals.clear()
        self.guard_stops.append(why)
        self.get_logger().warning(f"arm stopped at t={self.get_clock().now():.3f}: {why}")

    def publish_state(self) -> None:
        """Read every servo back and publish both states (the timer's callback; a test may call it to have
        a state from now)."""
        got = self.world.bus.read_positions(list(self._ids))
        header = Header.at(float(self.get_clock().now()))
        states = []
        for sid in self._ids:
            pos = int(got[sid])
            goal = int(self._goals.get(sid, pos))
            states.append(ServoState(id=sid, goal=goal, position=pos, error=goal - pos))
        self._state_pub.publish(ServoStateList(header, states))
        angles = []
        for sid in self._ids:
            scale, centre, offset = self._angle_maps[sid]
            angles.append(math.radians(scale * (int(got[sid]) - centre) + offset))
        self._joint_pub.publish(JointState(header, list(self._joint_names), np.array(angles)))
        self.states += 1


class KinematicsNode(Node):
    """``/kinematics/set_pose_target``: the kinematics service's handler
    (:func:`armsight.robot.pose_target.handle_set_pose_target`) from the servos' read-back pulses. Unlike the
    vendor's service it does not move the arm: the caller sends the pulses it gets."""

    def __init__(self, graph: Graph, world: World) -> None:
        super().__init__(graph, "kinematics")
        self.world = world
        self.create_service(SetPoseTarget, N.SET_POSE_TARGET, self._on_request)
        self.create_service(Trigger, N.INIT_FINISH, init_finish)

    def destroy_node(self) -> None:
        super().destroy_node()
        self.world = None  # type: ignore[assignment]

    def _on_request(self, req: SetPoseTarget.Request, resp: SetPoseTarget.Response) -> Any:
        ids = self.world.profile.arm_servo_ids
        got = self.world.bus.read_positions(list(ids))
        answer = handle_set_pose_target(
            SetPoseTargetRequest(position=list(req.position), pitch=req.pitch, pitch_range=list(req.pitch_range),
                                 resolution=req.resolution, duration=0.0, roll=req.roll),
            [int(got[i]) for i in ids], self.world.profile)
        resp.success = answer.success
        resp.pulse = np.array(answer.pulse, dtype=np.uint16)
        resp.current_pulse = np.array(answer.current_pulse, dtype=np.uint16)
        resp.pitch = float(answer.rpy[1]) if answer.success else 0.0
        resp.message = answer.reason
        return resp


class ClockNode(Node):
    """``/clock`` (rosgraph_msgs/msg/Clock) under the simulator when the graph leaves the process: the
    simulated time after every step, so that a remote app (and ROS 2 nodes with use_sim_time) follow it."""

    def __init__(self, graph: Graph) -> None:
        super().__init__(graph, "simulator")
        from armsight.graph.qos import QoSProfile, ReliabilityPolicy
        from armsight.wire.msgs.rosgraph_msgs import Clock

        self._clock_type = Clock
        # As rclcpp's ClockQoS: best effort, the latest only.
        self._pub = self.create_publisher(Clock, "/clock",
                                          QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
        self.ticks = 0

    def tick(self) -> None:
        from armsight.wire.msgs.builtin_interfaces import Time

        self._pub.publish(self._clock_type(Time.from_seconds(float(self.get_clock().now()))))
        self.ticks += 1

    def advancing(self, advance: Callable[[float], None]) -> Callable[[float], None]:
        """``advance`` (the simulator's step), then ``/clock``."""

        def step(seconds: float) -> None:
            advance(seconds)
            self.tick()

        return step
