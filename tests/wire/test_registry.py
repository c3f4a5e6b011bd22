"""The registry: a class for every shipped definition, definitions that say what ROS 2 and the vendor say."""

from __future__ import annotations

from dataclasses import dataclass

import pytest
from rosbags.typesys import get_types_from_msg

from armsight.errors import ConfigError
from armsight.wire import (
    Message,
    complete_definition,
    definition_text,
    interface_names,
    message_class,
    message_names,
    message_spec,
    service_class,
    service_names,
    service_spec,
)
from armsight.wire.msgs.rcl_interfaces import Log
from armsight.wire.msgs.sensor_msgs import Image
from armsight.wire.registry import message
from tests.wire.reference import STORE, typestore

# the ROS 2 packages whose definitions armsight copies (checked against rosbags' copy of Jazzy)
STANDARD = ("builtin_interfaces", "std_msgs", "sensor_msgs", "rcl_interfaces", "rosgraph_msgs", "service_msgs")


def test_every_shipped_definition_has_a_class() -> None:
    shipped = interface_names()
    msgs = [n for n in shipped if "/msg/" in n]
    srvs = [n for n in shipped if "/srv/" in n]
    assert msgs == [n for n in message_names() if "/msg/" in n]
    assert srvs == service_names()
    for name in msgs:
        assert message_class(name).TYPE_NAME == name
    for name in srvs:
        cls = service_class(name)
        assert cls.Request.TYPE_NAME == f"{name}_Request" and cls.Response.TYPE_NAME == f"{name}_Response"


def test_rclpy_like_attributes_and_constants() -> None:
    img = Image()
    img.header.stamp.sec = 5
    assert (img.header.stamp.sec, img.height, img.width, img.encoding, img.is_bigendian, img.step) == (
        5, 0, 0, "", 0, 0)
    assert (Log.DEBUG, Log.INFO, Log.WARN, Log.ERROR, Log.FATAL) == (10, 20, 30, 40, 50)
    assert Image() != img and Image() == Image()


def _rosbags_fields(name: str) -> tuple[list[tuple[str, str]], list[tuple[str, object]]]:
    """(constants, fields as (name, type text)) of rosbags' own definition of ``name``."""
    consts, fields = typestore().fielddefs[name]

    def text(node: object) -> str:
        kind, rest = node  # type: ignore[misc]
        if kind.name == "BASE":
            return rest[0]
        if kind.name == "NAME":
            return rest
        inner, size = rest
        return f"{text(inner)}[{size or ''}]"

    return [(c[0], c[2]) for c in consts], [(f, text(t)) for f, t in fields]


def _ours(name: str) -> tuple[list[tuple[str, object]], list[tuple[str, str]]]:
    spec = message_spec(name)
    out = []
    for f in spec.wire_fields:
        size = "" if f.type.kind == "scalar" else f"[{f.type.size or ''}]"
        out.append((f.name, f.type.base + size))
    return [(c.name, c.value) for c in spec.constants], out


@pytest.mark.parametrize("name", [n for n in message_names() if n.split("/")[0] in STANDARD])
def test_standard_definitions_match_ros2(name: str) -> None:
    assert name in typestore().fielddefs, f"{name} is not in rosbags' {STORE}"
    assert _ours(name) == _rosbags_fields(name)


def test_standard_services_match_ros2() -> None:
    for name, fields in [
        ("std_srvs/srv/Trigger", ([], [("success", "bool"), ("message", "string")])),
        ("std_srvs/srv/SetBool", ([("data", "bool")], [("success", "bool"), ("message", "string")])),
    ]:
        spec = service_spec(name)
        assert [(f.name, f.type.base) for f in spec.request.fields] == fields[0]
        assert [(f.name, f.type.base) for f in spec.response.fields] == fields[1]


# the vendor's definitions as ../shared/jetarm.md gives them (field lines only)
VENDOR = {
    "servo_controller_msgs/msg/ServosPosition": [
        ("duration", "float64"), ("position_unit", "string"),
        ("position", "servo_controller_msgs/msg/ServoPosition[]")],
    "servo_controller_msgs/msg/ServoPosition": [("id", "uint16"), ("position", "float32")],
    "servo_controller_msgs/msg/ServoState": [
        ("id", "int32"), ("goal", "int32"), ("position", "int32"), ("error", "int32"), ("voltage", "int32")],
    "servo_controller_msgs/msg/ServoStateList": [
        ("header", "std_msgs/msg/Header"), ("servo_state", "servo_controller_msgs/msg/ServoState[]")],
    "kinematics_msgs/srv/SetRobotPose_Request": [
        ("position", "float64[]"), ("pitch", "float64"), ("pitch_range", "float64[]"), ("resolution", "float64"),
        ("duration", "float64")],
    "kinematics_msgs/srv/SetRobotPose_Response": [
        ("success", "bool"), ("pulse", "uint16[]"), ("current_pulse", "uint16[]"), ("rpy", "float64[]"),
        ("min_variation", "float64")],
}


@pytest.mark.parametrize("name", sorted(VENDOR))
def test_vendor_definitions_are_the_vendors(name: str) -> None:
    assert _ours(name) == ([], VENDOR[name])


def test_armsight_types_live_in_armsight_msgs_with_their_text() -> None:
    own = [n for n in interface_names() if n.startswith("armsight_msgs/")]
    assert own == ["armsight_msgs/msg/Event", "armsight_msgs/msg/ObjectInfo", "armsight_msgs/msg/ObjectsInfo",
                   "armsight_msgs/srv/SetPoseTarget", "armsight_msgs/srv/SetStringList"]
    assert "float64 roll" in definition_text("armsight_msgs/srv/SetPoseTarget")
    assert "float64[3] position" in definition_text("armsight_msgs/msg/ObjectInfo")


def test_a_class_that_drifts_from_its_definition_is_refused() -> None:
    with pytest.raises(TypeError, match="defines"):
        @message("std_msgs/msg/String")
        @dataclass(eq=False)
        class WrongString(Message):
            text: str = ""
    assert message_class("std_msgs/msg/String").__name__ == "String"


def test_unknown_names_raise_config_error() -> None:
    for look_up in (message_class, service_class, definition_text):
        with pytest.raises(ConfigError):
            look_up("nope_msgs/msg/Nothing")
    with pytest.raises(ConfigError):
        message_spec("std_srvs/srv/Trigger")  # a service, not a message


def test_complete_definitions_are_rosbag2s_ros2msg_form() -> None:
    text = complete_definition("sensor_msgs/msg/CameraInfo")
    assert text.startswith(definition_text("sensor_msgs/msg/CameraInfo"))
    sections = text.split("\n" + "=" * 80 + "\n")
    # dependencies as the lines spell them, sorted per level, depth first, each once
    assert [s.splitlines()[0] for s in sections[1:]] == [
        "MSG: sensor_msgs/RegionOfInterest", "MSG: std_msgs/Header", "MSG: builtin_interfaces/Time"]
    assert sections[3] == "MSG: builtin_interfaces/Time\n" + definition_text("builtin_interfaces/msg/Time")
    assert complete_definition("std_srvs/srv/Trigger") == "=" * 80 + "\nSRV: std_srvs/srv/Trigger\n" + \
        definition_text("std_srvs/srv/Trigger")


@pytest.mark.parametrize("name", [n for n in message_names() if "/msg/" in n])
def test_rosbags_reads_every_complete_definition_back_into_the_same_types(name: str) -> None:
    parsed = get_types_from_msg(complete_definition(name), name)
    assert name in parsed
    store = typestore()
    for type_name, (consts, fields) in parsed.items():
        want_consts, want_fields = store.fielddefs[type_name]
        # rosbags' store holds an empty message with the placeholder field its parser leaves out
        want_fields = [f for f in want_fields if f[0] != "structure_needs_at_least_one_member"]
        assert (consts, fields) == (want_consts, want_fields), type_name
