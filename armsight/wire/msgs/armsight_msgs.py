"""armsight_msgs: armsight's own types (detections, progress events, the sorting target service, the kinematics
service with the wrist's roll)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from armsight.wire.msgs import array, items
from armsight.wire.msgs.builtin_interfaces import Time
from armsight.wire.msgs.std_msgs import Header
from armsight.wire.registry import Message, Service, message, service


@message("armsight_msgs/msg/ObjectInfo")
@dataclass(eq=False)
class ObjectInfo(Message):
    label: str = ""
    kind: str = ""
    center_x: float = 0.0
    center_y: float = 0.0
    width: float = 0.0
    height: float = 0.0
    angle: float = 0.0
    corners: np.ndarray = array("float64")
    position_valid: bool = False
    position: np.ndarray = array("float64", 3)
    yaw_valid: bool = False
    yaw: float = 0.0
    track_id: int = -1
    score: float = 0.0


@message("armsight_msgs/msg/ObjectsInfo")
@dataclass(eq=False)
class ObjectsInfo(Message):
    header: Header = field(default_factory=Header)
    objects: list[ObjectInfo] = items()


@message("armsight_msgs/msg/Event")
@dataclass(eq=False)
class Event(Message):
    stamp: Time = field(default_factory=Time)
    app: str = ""
    event: str = ""
    fields_json: str = ""

    @classmethod
    def of(cls, stamp: Time | float, app: str, event: str, **fields: Any) -> Event:
        """An event with its fields as JSON (numpy scalars and arrays become numbers and lists)."""
        if not isinstance(stamp, Time):
            stamp = Time.from_seconds(stamp)
        return cls(stamp, app, event, json.dumps(fields, default=_plain, allow_nan=False))

    def fields(self) -> dict[str, Any]:
        return json.loads(self.fields_json) if self.fields_json else {}


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray | tuple | set):
        return value.tolist() if isinstance(value, np.ndarray) else list(value)
    raise TypeError(f"{type(value).__name__} is not JSON")


@service("armsight_msgs/srv/SetStringList")
class SetStringList(Service):
    @dataclass(eq=False)
    class Request(Message):
        data: list[str] = items()

    @dataclass(eq=False)
    class Response(Message):
        success: bool = False
        message: str = ""


@service("armsight_msgs/srv/SetPoseTarget")
class SetPoseTarget(Service):
    @dataclass(eq=False)
    class Request(Message):
        position: np.ndarray = array("float64", 3)
        pitch: float = 0.0
        pitch_range: np.ndarray = array("float64", 2)
        resolution: float = 0.0
        roll: float = 0.0

    @dataclass(eq=False)
    class Response(Message):
        success: bool = False
        pulse: np.ndarray = array("uint16")
        current_pulse: np.ndarray = array("uint16")
        pitch: float = 0.0
        message: str = ""

        @property
        def pulses(self) -> list[int]:
            """``pulse`` as Python ints (uint16 arithmetic would wrap below zero)."""
            return [int(p) for p in self.pulse]
