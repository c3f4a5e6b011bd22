"""The nodes bringup starts before any app: the camera, the servo controller and the kinematics service.

They are the only nodes that touch the world (the simulator or the real devices), and only through the
World's interfaces (:mod:`armsight.bringup.world`), so every app runs unchanged on both.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from armsight.bringup.world import World
from armsight.graph import Graph, Node
from armsight.graph import names as N
from armsight.graph.messages import (
    CameraInfo,
    GetServoPositions,
    Header,
    Image,
    ServosPosition,
    SetPoseTarget,
)
from armsight.robot.pose_target import SetPoseTargetRequest, handle_set_pose_target

CAMERA_FPS = 30.0


class CameraNode(Node):
    """Publishes the world's camera at ``fps`` of the world's clock, while anyone subscribes to the image
    (the course's apps unsubscribe while the arm moves; an unwatched simulated camera costs no rendering).

    When the source ends (the last image of a file or a folder), ``on_end`` is called once.
    """

    def __init__(self, graph: Graph, world: World, fps: float = CAMERA_FPS,
                 on_end: Callable[[], None] | None = None) -> None:
        super().__init__(graph, "depth_cam")
        self.world = world
        self.on_end = on_end
        self.frames = 0
        self.ended = False
        self.last_image: Image | None = None
        self._image_pub = self.create_publisher(Image, N.IMAGE_RAW)
        self._info_pub = self.create_publisher(CameraInfo, N.CAMERA_INFO)
        self._frame_listeners: list[Callable[[Image], None]] = []
        self.timer = self.create_timer(1.0 / fps, self._tick)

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
        self.frames += 1
        header = Header(stamp=float(frame.stamp), frame_id=frame.info.frame_id)
        self._info_pub.publish(CameraInfo(header, frame.info))
        msg = Image(header, frame.image)
        self.last_image = msg
        self._image_pub.publish(msg)
        for fn in self._frame_listeners:
            fn(msg)


class ServoControllerNode(Node):
    """``servo_controller`` (ServosPosition) -> the servo bus; ``/servo_controller/get_positions`` reads
    the servos back."""

    def __init__(self, graph: Graph, world: World) -> None:
        super().__init__(graph, "servo_controller")
        self.world = world
        self.moves = 0
        self.create_subscription(ServosPosition, N.SERVO_CONTROLLER, self._on_move)
        self.create_service(GetServoPositions, N.GET_SERVO_POSITIONS, self._on_read)

    def _on_move(self, msg: ServosPosition) -> None:
        if msg.positions:
            self.moves += 1
            self.world.bus.move(msg.duration, list(msg.positions))

    def _on_read(self, req: GetServoPositions.Request, resp: GetServoPositions.Response) -> Any:
        ids = list(req.ids) or list(self.world.profile.all_servo_ids)
        resp.positions = {int(k): int(v) for k, v in self.world.bus.read_positions(ids).items()}
        resp.success = True
        return resp


class KinematicsNode(Node):
    """``/kinematics/set_pose_target``: the kinematics service's handler
    (:func:`armsight.robot.pose_target.handle_set_pose_target`) from the servos' read-back pulses. Unlike the
    vendor's service it does not move the arm: the caller sends the pulses it gets."""

    def __init__(self, graph: Graph, world: World) -> None:
        super().__init__(graph, "kinematics")
        self.world = world
        self.create_service(SetPoseTarget, N.SET_POSE_TARGET, self._on_request)

    def _on_request(self, req: SetPoseTarget.Request, resp: SetPoseTarget.Response) -> Any:
        ids = self.world.profile.arm_servo_ids
        got = self.world.bus.read_positions(list(ids))
        answer = handle_set_pose_target(
            SetPoseTargetRequest(position=list(req.position), pitch=req.pitch, pitch_range=list(req.pitch_range),
                                 resolution=req.resolution, duration=0.0, roll=req.roll),
            [int(got[i]) for i in ids], self.world.profile)
        resp.success = answer.success
        resp.pulses = list(answer.pulse)
        resp.current_pulses = list(answer.current_pulse)
        resp.pitch = float(answer.rpy[1]) if answer.success else 0.0
        resp.message = answer.reason
        return resp
