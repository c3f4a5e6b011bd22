"""The graph's messages in their ROS 2 wire form (:mod:`armsight.wire`), for whatever leaves the process (the
bag recorder).

Until every graph message is an :mod:`armsight.wire` class, this is where the two meet: Header stamps (floats
on the graph's clock) become ``builtin_interfaces/Time``, a ``ServosPosition``'s (id, pulse) pairs become the
vendor's float ``position`` with ``position_unit`` "pulse", a ``CameraInfo``'s camera model becomes K, D, R
and P. A message that already is a wire class passes through.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

import numpy as np

from armsight.graph import messages as G
from armsight.wire import Message
from armsight.wire.image import image_from_array
from armsight.wire.msgs import armsight_msgs as A
from armsight.wire.msgs import rcl_interfaces as RCL
from armsight.wire.msgs import sensor_msgs as S
from armsight.wire.msgs import servo_controller_msgs as SC
from armsight.wire.msgs import std_msgs as STD
from armsight.wire.msgs.builtin_interfaces import Time

PULSE_UNIT = "pulse"


def time_from_seconds(t: float) -> Time:
    """A stamp on the graph's clock (seconds) as ``builtin_interfaces/Time`` (to the nanosecond)."""
    return Time.from_seconds(float(t))


def seconds_from_time(t: Time) -> float:
    return t.to_seconds()


def header(h: G.Header) -> STD.Header:
    return STD.Header(time_from_seconds(h.stamp), h.frame_id)


def distortion_model(d: np.ndarray) -> str:
    """ROS's name for a distortion vector of this length (OpenCV's 8-coefficient model is rational)."""
    return "rational_polynomial" if len(d) == 8 else "plumb_bob"


def camera_info(msg: G.CameraInfo) -> S.CameraInfo:
    k = np.asarray(msg.k, dtype=np.float64)
    p = np.zeros((3, 4))
    p[:, :3] = k
    return S.CameraInfo(header(msg.header), msg.height, msg.width, distortion_model(msg.d),
                        np.asarray(msg.d, dtype=np.float64).copy(), k.reshape(-1).copy(),
                        np.eye(3).reshape(-1), p.reshape(-1))


def image(msg: G.Image) -> S.Image:
    return image_from_array(msg.data, msg.encoding, time_from_seconds(msg.header.stamp), msg.header.frame_id)


def servos_position(msg: G.ServosPosition) -> SC.ServosPosition:
    return SC.ServosPosition(float(msg.duration), PULSE_UNIT,
                             [SC.ServoPosition(int(i), float(p)) for i, p in msg.positions])


def servo_state_list(msg: G.ServoStateList) -> SC.ServoStateList:
    return SC.ServoStateList(header(msg.header), [SC.ServoState(s.id, s.goal, s.position, s.error, s.voltage)
                                                  for s in msg.servo_state])


def joint_state(msg: G.JointState) -> S.JointState:
    return S.JointState(header(msg.header), list(msg.name), np.asarray(msg.position, dtype=np.float64),
                        np.asarray(msg.velocity, dtype=np.float64), np.asarray(msg.effort, dtype=np.float64))


def object_info(o: G.ObjectInfo) -> A.ObjectInfo:
    corners = np.asarray(o.corners_px, dtype=np.float64).reshape(-1)
    position = np.asarray(o.position if o.position is not None else (0.0, 0.0, 0.0), dtype=np.float64)
    return A.ObjectInfo(o.label, o.kind, float(o.center_px[0]), float(o.center_px[1]), float(o.size_px[0]),
                        float(o.size_px[1]), float(o.angle_deg), corners, o.position is not None, position,
                        o.yaw_deg is not None, float(o.yaw_deg or 0.0), int(o.track_id), float(o.score))


def objects_info(msg: G.ObjectsInfo) -> A.ObjectsInfo:
    return A.ObjectsInfo(header(msg.header), [object_info(o) for o in msg.objects])


CONVERTERS: dict[type, Callable[[Any], Message]] = {
    G.Header: header,
    G.String: lambda m: STD.String(m.data),
    G.Bool: lambda m: STD.Bool(m.data),
    G.Float64: lambda m: STD.Float64(m.data),
    G.Image: image,
    G.CameraInfo: camera_info,
    G.ServosPosition: servos_position,
    G.ServoStateList: servo_state_list,
    G.JointState: joint_state,
    G.ObjectInfo: object_info,
    G.ObjectsInfo: objects_info,
}


def has_wire_form(msg_type: type) -> bool:
    return msg_type in CONVERTERS or issubclass(msg_type, Message)


def to_wire(msg: Any) -> Message:
    """``msg`` as its :mod:`armsight.wire` message (the same object when it already is one)."""
    if isinstance(msg, Message):
        return msg
    convert = CONVERTERS.get(type(msg))
    if convert is None:
        raise TypeError(f"{type(msg).__name__} has no wire form")
    return convert(msg)


# The graph's log levels as rcl_interfaces/msg/Log's.
LOG_LEVELS = {"DEBUG": 10, "INFO": 20, "WARN": 30, "WARNING": 30, "ERROR": 40, "FATAL": 50}


def log_message(record: Any) -> RCL.Log:
    """A graph log record (:class:`armsight.graph.node.LogRecord`) as ``/rosout`` carries it."""
    return RCL.Log(time_from_seconds(record.stamp), LOG_LEVELS.get(record.level, 20), record.node,
                   record.message)


def event_message(record: dict[str, Any]) -> A.Event:
    """An app's progress record (``t``, ``app`` and its fields) as ``~/events`` carries it."""
    fields = {k: v for k, v in record.items() if k not in ("t", "app", "event")}
    text = json.dumps(fields, default=lambda v: v.tolist() if hasattr(v, "tolist") else str(v))
    return A.Event(time_from_seconds(float(record.get("t", 0.0))), str(record.get("app", "")),
                   str(record.get("event", record.get("step", ""))), text)
