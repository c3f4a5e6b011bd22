"""Messages and service types of the graph, named after the ROS 2 interfaces the course uses.

Messages are frozen dataclasses (a subscriber cannot change what the next subscriber sees; images are the
exception, their arrays are shared, never copied per subscriber). A service type is a class with nested
``Request`` and ``Response`` dataclasses, as rclpy's generated types have. Every type carries its ROS 2
name in ``TYPE_NAME`` (as :mod:`armsight.wire`'s classes do): topics and services check types by that name,
so the CDR-capable classes of :mod:`armsight.wire` can travel on the same topics. Types the course does not
ship are named in armsight's own package, ``armsight_msgs``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

# --------------------------------------------------------------------------------------------- std_msgs


@dataclass(frozen=True)
class Header:
    TYPE_NAME: ClassVar[str] = "std_msgs/msg/Header"
    stamp: float = 0.0  # seconds on the graph's clock
    frame_id: str = ""


@dataclass(frozen=True)
class String:
    TYPE_NAME: ClassVar[str] = "std_msgs/msg/String"
    data: str = ""


@dataclass(frozen=True)
class Bool:
    TYPE_NAME: ClassVar[str] = "std_msgs/msg/Bool"
    data: bool = False


@dataclass(frozen=True)
class Float64:
    TYPE_NAME: ClassVar[str] = "std_msgs/msg/Float64"
    data: float = 0.0


# ------------------------------------------------------------------------------------------ sensor_msgs


@dataclass(frozen=True, eq=False)
class Image:
    """sensor_msgs/Image: ``data`` is the HxWx3 uint8 array itself (``bgr8``) or HxW (``mono8``)."""

    TYPE_NAME: ClassVar[str] = "sensor_msgs/msg/Image"

    header: Header
    data: np.ndarray
    encoding: str = "bgr8"

    @property
    def height(self) -> int:
        return int(self.data.shape[0])

    @property
    def width(self) -> int:
        return int(self.data.shape[1])


@dataclass(frozen=True, eq=False)
class CameraInfo:
    """sensor_msgs/CameraInfo. ``info`` is the camera, an :class:`armsight.geometry.camera_model.CameraModel`
    (K, D, size; the graph does not import the core, so it is not typed here)."""

    TYPE_NAME: ClassVar[str] = "sensor_msgs/msg/CameraInfo"

    header: Header
    info: Any

    @property
    def width(self) -> int:
        return int(self.info.width)

    @property
    def height(self) -> int:
        return int(self.info.height)

    @property
    def k(self) -> np.ndarray:
        return self.info.K

    @property
    def d(self) -> np.ndarray:
        return self.info.D


# --------------------------------------------------------------------------- ros_robot_controller_msgs


@dataclass(frozen=True)
class ServosPosition:
    """A bus-servo move: every servo ramps linearly to its pulse over ``duration`` seconds."""

    TYPE_NAME: ClassVar[str] = "servo_controller_msgs/msg/ServosPosition"

    duration: float
    positions: tuple[tuple[int, int], ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "positions", tuple((int(i), int(p)) for i, p in self.positions))


# ------------------------------------------------------------------------- the servo controller's state


@dataclass(frozen=True)
class ServoState:
    """servo_controller_msgs/ServoState: one servo read back (pulses; ``voltage`` in mV, 0 when the bus
    does not read it)."""

    TYPE_NAME: ClassVar[str] = "servo_controller_msgs/msg/ServoState"

    id: int
    goal: int  # the last commanded pulse
    position: int  # read back from the servo
    error: int  # goal - position
    voltage: int = 0


@dataclass(frozen=True)
class ServoStateList:
    """servo_controller_msgs/ServoStateList: ``/controller_manager/servo_states``."""

    TYPE_NAME: ClassVar[str] = "servo_controller_msgs/msg/ServoStateList"

    header: Header
    servo_state: tuple[ServoState, ...] = ()

    def positions(self) -> dict[int, int]:
        """Servo id -> read-back pulse."""
        return {s.id: s.position for s in self.servo_state}


@dataclass(frozen=True)
class JointState:
    """sensor_msgs/JointState: ``/controller_manager/joint_states`` (radians; velocity and effort empty
    when not measured)."""

    TYPE_NAME: ClassVar[str] = "sensor_msgs/msg/JointState"

    header: Header
    name: tuple[str, ...] = ()
    position: tuple[float, ...] = ()
    velocity: tuple[float, ...] = ()
    effort: tuple[float, ...] = ()


# ---------------------------------------------------------------------------------- detections (interfaces)


@dataclass(frozen=True)
class ObjectInfo:
    """One detected object: a colour block or a tag, in pixels and, once located, on the table.

    ``label`` is "red"/"green"/"blue" or "tag1".."tag3" (the sorting app's labels); ``angle_deg`` is the
    image-plane angle of the block's box; ``position`` the block centre in the world frame (metres) when
    known; ``track_id`` the association's id across frames (-1 before association).
    """

    TYPE_NAME: ClassVar[str] = "armsight_msgs/msg/ObjectInfo"

    label: str
    kind: str  # "color" or "tag"
    center_px: tuple[float, float]
    size_px: tuple[float, float] = (0.0, 0.0)
    angle_deg: float = 0.0
    corners_px: tuple[tuple[float, float], ...] = ()
    position: tuple[float, float, float] | None = None
    yaw_deg: float | None = None
    track_id: int = -1
    score: float = 1.0


@dataclass(frozen=True)
class ObjectsInfo:
    TYPE_NAME: ClassVar[str] = "armsight_msgs/msg/ObjectsInfo"

    header: Header
    objects: tuple[ObjectInfo, ...] = ()


# ------------------------------------------------------------------------------------------ service types


class Trigger:
    """std_srvs/Trigger."""

    TYPE_NAME = "std_srvs/srv/Trigger"

    @dataclass
    class Request:
        pass

    @dataclass
    class Response:
        success: bool = False
        message: str = ""


class SetBool:
    """std_srvs/SetBool."""

    TYPE_NAME = "std_srvs/srv/SetBool"

    @dataclass
    class Request:
        data: bool = False

    @dataclass
    class Response:
        success: bool = False
        message: str = ""


class SetStringList:
    """interfaces/SetStringList: the colour sorting app's ``~/set_target`` (labels to sort)."""

    TYPE_NAME = "armsight_msgs/srv/SetStringList"

    @dataclass
    class Request:
        data: list[str] = field(default_factory=list)

    @dataclass
    class Response:
        success: bool = False
        message: str = ""


class SetPoseTarget:
    """kinematics_msgs/SetRobotPose: ``/kinematics/set_pose_target``.

    Request: tool ``position`` (x, y, z, metres), ``pitch`` (degrees, 90 = straight down), ``pitch_range``
    (absolute bounds, degrees), ``resolution`` (degrees per pitch step), ``roll`` (degrees, wrist).
    Response: ``pulses`` for servos 1..5 (empty when unreachable), the ``pitch`` that won, and the pulses
    it started from.
    """

    TYPE_NAME = "kinematics_msgs/srv/SetRobotPose"

    @dataclass
    class Request:
        position: tuple[float, float, float] = (0.0, 0.0, 0.0)
        pitch: float = 80.0
        pitch_range: tuple[float, float] = (-90.0, 90.0)
        resolution: float = 1.0
        roll: float = 0.0

    @dataclass
    class Response:
        success: bool = False
        pulses: list[int] = field(default_factory=list)
        pitch: float = 0.0
        current_pulses: list[int] = field(default_factory=list)
        message: str = ""
