"""What the wire tests share: a rosbags typestore that knows every armsight type, conversion of armsight's
messages to and from rosbags' objects, hand-made samples of every type and hypothesis strategies driven by the
definitions."""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from hypothesis import strategies as st
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from armsight.wire import message_class, message_names, message_spec
from armsight.wire.cdr import DTYPES
from armsight.wire.idl import EMPTY_MEMBER, SCALAR, FieldType, MessageSpec
from armsight.wire.msgs.armsight_msgs import Event, ObjectInfo, ObjectsInfo, SetPoseTarget, SetStringList
from armsight.wire.msgs.builtin_interfaces import Time
from armsight.wire.msgs.kinematics_msgs import SetRobotPose
from armsight.wire.msgs.rcl_interfaces import Log
from armsight.wire.msgs.ros_robot_controller_msgs import ServoPosition as BoardServoPosition
from armsight.wire.msgs.ros_robot_controller_msgs import ServosPosition as BoardServosPosition
from armsight.wire.msgs.rosgraph_msgs import Clock
from armsight.wire.msgs.sensor_msgs import CameraInfo, Image, JointState, RegionOfInterest
from armsight.wire.msgs.service_msgs import ServiceEventInfo
from armsight.wire.msgs.servo_controller_msgs import ServoPosition, ServosPosition, ServoState, ServoStateList
from armsight.wire.msgs.std_msgs import Bool, Empty, Float64, Header, String, UInt16
from armsight.wire.msgs.std_srvs import SetBool, Trigger

STORE = Stores.ROS2_JAZZY


@functools.cache
def typestore() -> Any:
    """Jazzy's typestore plus every armsight type it lacks, registered from armsight's shipped text (in
    dependency order: a type's nested types first)."""
    store = get_typestore(STORE)
    done: set[str] = set(store.types)

    def add(name: str) -> None:
        if name in done:
            return
        spec = message_spec(name)
        for nested in spec.nested_types():
            add(nested)
        (parsed,) = get_types_from_msg(spec.text, name).values()  # rosbags files srv parts under .../msg/...
        store.register({name: parsed})
        done.add(name)

    for name in message_names():
        add(name)
    return store


def to_rosbags(msg: Any) -> Any:
    """The rosbags object holding the same values as armsight's ``msg``."""
    store = typestore()
    spec: MessageSpec = msg.SPEC
    values: dict[str, Any] = {}
    for f in spec.wire_fields:
        if f.name == EMPTY_MEMBER:
            values[f.name] = 0
            continue
        v = getattr(msg, f.name)
        t = f.type
        if t.is_nested:
            v = to_rosbags(v) if t.kind == SCALAR else [to_rosbags(e) for e in v]
        elif t.is_primitive and t.kind != SCALAR:
            raw = np.frombuffer(v, np.uint8) if isinstance(v, bytes | bytearray) else np.asarray(v)
            v = raw.reshape(-1).astype(DTYPES[t.base].newbyteorder("="), copy=False)
        elif t.kind != SCALAR:
            v = list(v)
        values[f.name] = v
    return store.types[spec.name](**values)


def from_rosbags(obj: Any, name: str) -> Any:
    """armsight's message holding the same values as the rosbags object ``obj`` of type ``name``."""
    cls = message_class(name)
    values: dict[str, Any] = {}
    for f in cls.SPEC.fields:
        v = getattr(obj, f.name)
        t = f.type
        if t.is_nested:
            v = from_rosbags(v, t.base) if t.kind == SCALAR else [from_rosbags(e, t.base) for e in v]
        elif t.kind != SCALAR and not t.is_primitive:
            v = list(v)
        values[f.name] = v
    return cls(**values)


def _stamp(sec: int = 1_765_700_000, nanosec: int = 123_456_789, frame: str = "depth_cam_rgb_frame") -> Header:
    return Header(Time(sec, nanosec), frame)


def samples() -> dict[str, list[Any]]:
    """Hand-made values of every type: defaults, and values that move every field off its default with string
    lengths that leave the next field unaligned."""
    rng = np.random.default_rng(7)
    frame = rng.integers(0, 256, (48, 64, 3), dtype=np.uint8)
    out: dict[str, list[Any]] = {
        "builtin_interfaces/msg/Time": [Time(), Time(-3, 999_999_999), Time(2**31 - 1, 2**32 - 1)],
        "std_msgs/msg/Header": [Header(), _stamp(), _stamp(frame="ü")],
        "std_msgs/msg/String": [String(), String("hello"), String("colour sorting, ünïcödé ✓")],
        "std_msgs/msg/Bool": [Bool(), Bool(True)],
        "std_msgs/msg/Float64": [Float64(), Float64(-1.5e-300), Float64(float("inf"))],
        "std_msgs/msg/UInt16": [UInt16(), UInt16(12_345), UInt16(65_535)],
        "std_msgs/msg/Empty": [Empty()],
        "sensor_msgs/msg/Image": [
            Image(),
            Image(_stamp(), 48, 64, "bgr8", 0, 64 * 3, frame),
            Image(_stamp(frame="cam"), 2, 3, "mono8", 0, 4, bytes(range(8))),
        ],
        "sensor_msgs/msg/RegionOfInterest": [RegionOfInterest(), RegionOfInterest(1, 2, 3, 4, True)],
        "sensor_msgs/msg/CameraInfo": [
            CameraInfo(),
            CameraInfo(_stamp(), 480, 640, "plumb_bob", np.array([0.1, -0.2, 0.001, 0.0, 0.05]),
                       np.array([600.0, 0, 320, 0, 600, 240, 0, 0, 1]), np.eye(3).reshape(-1),
                       np.arange(12, dtype=float), 1, 2, RegionOfInterest(10, 20, 30, 40, True)),
        ],
        "sensor_msgs/msg/JointState": [
            JointState(),
            JointState(_stamp(frame=""), ["joint1", "joint2", "joint3", "joint4", "joint5", "r_joint"],
                       np.linspace(-1, 1, 6), np.zeros(6), np.array([])),
        ],
        "std_srvs/srv/Trigger_Request": [Trigger.Request()],
        "std_srvs/srv/Trigger_Response": [Trigger.Response(), Trigger.Response(True, "ok"),
                                          Trigger.Response(False, "not ready yet")],
        "std_srvs/srv/SetBool_Request": [SetBool.Request(), SetBool.Request(True)],
        "std_srvs/srv/SetBool_Response": [SetBool.Response(True, "sorting enabled")],
        "rcl_interfaces/msg/Log": [
            Log(),
            Log(Time(12, 500), Log.INFO, "color_sorting", "placed red", "apps/color_sorting.py", "_on_placed",
                123),
        ],
        "rosgraph_msgs/msg/Clock": [Clock(), Clock(Time(5, 33_000_000))],
        "service_msgs/msg/ServiceEventInfo": [
            ServiceEventInfo(),
            ServiceEventInfo(ServiceEventInfo.RESPONSE_SENT, Time(1, 2), np.arange(16, dtype=np.uint8), -7),
        ],
        "servo_controller_msgs/msg/ServoPosition": [ServoPosition(), ServoPosition(3, 512.5)],
        "servo_controller_msgs/msg/ServosPosition": [
            ServosPosition(),
            ServosPosition(1.25, "pulse", [ServoPosition(i, 500.0 + i) for i in range(1, 6)] + [ServoPosition(10, 0)]),
        ],
        "servo_controller_msgs/msg/ServoState": [ServoState(), ServoState(1, 500, 498, 2, 7400)],
        "servo_controller_msgs/msg/ServoStateList": [
            ServoStateList(),
            ServoStateList(_stamp(frame="x"), [ServoState(i, 500, 500 - i, i, 7400 - i) for i in range(1, 7)]),
        ],
        "kinematics_msgs/srv/SetRobotPose_Request": [
            SetRobotPose.Request(),
            SetRobotPose.Request(np.array([0.15, 0.0, 0.03]), 80.0, np.array([-90.0, 90.0]), 1.0, 1.5),
        ],
        "kinematics_msgs/srv/SetRobotPose_Response": [
            SetRobotPose.Response(),
            SetRobotPose.Response(True, np.array([500, 400, 300, 200, 100], np.uint16),
                                  np.array([500, 500, 500, 500, 500], np.uint16), np.array([0.0, 1.2, 0.5]), 0.25),
        ],
        "ros_robot_controller_msgs/msg/ServoPosition": [BoardServoPosition(), BoardServoPosition(6, 1000)],
        "ros_robot_controller_msgs/msg/ServosPosition": [
            BoardServosPosition(),
            BoardServosPosition(0.5, [BoardServoPosition(1, 500), BoardServoPosition(10, 200)]),
        ],
        "armsight_msgs/msg/ObjectInfo": [
            ObjectInfo(),
            ObjectInfo("red", "color", 320.5, 240.25, 40.0, 38.0, 12.5, np.arange(8, dtype=float), True,
                       np.array([0.15, -0.02, 0.015]), True, 35.0, 4, 0.9),
            ObjectInfo("tag1", "tag", 1.0, 2.0, 3.0, 4.0),
        ],
        "armsight_msgs/msg/ObjectsInfo": [
            ObjectsInfo(),
            ObjectsInfo(_stamp(), [ObjectInfo("blue", "color", 1.0, 2.0, track_id=1),
                                   ObjectInfo("green", "color", corners=np.ones(8), position_valid=True,
                                              position=np.array([0.1, 0.2, 0.3]))]),
        ],
        "armsight_msgs/msg/Event": [
            Event(),
            Event(Time(3, 4), "color_sorting", "placed", '{"label": "red", "x": 0.15}'),
        ],
        "armsight_msgs/srv/SetPoseTarget_Request": [
            SetPoseTarget.Request(),
            SetPoseTarget.Request(np.array([0.15, 0.0, 0.03]), 80.0, np.array([-90.0, 90.0]), 1.0, -30.0),
        ],
        "armsight_msgs/srv/SetPoseTarget_Response": [
            SetPoseTarget.Response(),
            SetPoseTarget.Response(True, np.array([500, 400, 300, 200, 100], np.uint16),
                                   np.array([500, 500, 500, 500, 500], np.uint16), 75.0, ""),
            SetPoseTarget.Response(False, current_pulse=np.array([500] * 5, np.uint16), message="out of reach"),
        ],
        "armsight_msgs/srv/SetStringList_Request": [SetStringList.Request(), SetStringList.Request(["red", "blue"])],
        "armsight_msgs/srv/SetStringList_Response": [SetStringList.Response(),
                                                     SetStringList.Response(True, "sorting red, blue")],
    }
    return out


# --- hypothesis strategies from the definitions --------------------------------------------------------

_INT_BITS = {"int8": (8, True), "uint8": (8, False), "char": (8, False), "byte": (8, False), "int16": (16, True),
             "uint16": (16, False), "int32": (32, True), "uint32": (32, False), "int64": (64, True),
             "uint64": (64, False)}
_TEXT = st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=12)


def _element(base: str) -> st.SearchStrategy[Any]:
    if base == "bool":
        return st.booleans()
    if base == "string":
        return _TEXT
    if base == "float32":
        return st.floats(width=32, allow_nan=False)
    if base == "float64":
        return st.floats(allow_nan=False)
    if base in _INT_BITS:
        bits, signed = _INT_BITS[base]
        return st.integers(-(2 ** (bits - 1)), 2 ** (bits - 1) - 1) if signed else st.integers(0, 2**bits - 1)
    return st.deferred(lambda: message_values(base))


def field_values(t: FieldType) -> st.SearchStrategy[Any]:
    element = _element(t.base)
    if t.kind == SCALAR:
        return element
    size = {"min_size": t.size, "max_size": t.size} if t.kind == "array" else {"max_size": t.size or 5}
    values = st.lists(element, **size)
    if t.is_primitive:
        return values.map(lambda v: np.array(v, dtype=DTYPES[t.base]))
    return values


def message_values(name: str) -> st.SearchStrategy[Any]:
    cls = message_class(name)
    return st.builds(cls, **{f.name: field_values(f.type) for f in cls.SPEC.fields})
