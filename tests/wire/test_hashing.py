"""RIHS01 type hashes and DDS names: the vectors of ../shared/ros2-wire.md, and agreement with rosbags."""

from __future__ import annotations

import json

import pytest

from armsight.wire import dds_type_name, message_names, ros_type_name, service_names, type_description, type_hash
from armsight.wire.hashing import HUMBLE_TYPE_HASH, canonical_json, key_type_hash
from tests.wire.reference import typestore

IMAGE_HASH = "RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47"
TRIGGER_HASH = "RIHS01_eeff2cd6fa5ad9d27cdf4dec64818317839b62f212a91e6b5304b634b2062c5f"


def test_the_image_and_trigger_hashes_seen_on_a_live_rmw_zenoh_session() -> None:
    assert type_hash("sensor_msgs/msg/Image") == IMAGE_HASH
    assert type_hash("std_srvs/srv/Trigger") == TRIGGER_HASH


def test_the_key_expressions_of_ros2_wire_md() -> None:
    image = "sensor_msgs/msg/Image"
    trigger = "std_srvs/srv/Trigger"
    assert (f"0/depth_cam/rgb/image_raw/{dds_type_name(image)}/{type_hash(image)}"
            == f"0/depth_cam/rgb/image_raw/sensor_msgs::msg::dds_::Image_/{IMAGE_HASH}")
    assert (f"0/controller_manager/init_finish/{dds_type_name(trigger)}/{type_hash(trigger)}"
            == f"0/controller_manager/init_finish/std_srvs::srv::dds_::Trigger_/{TRIGGER_HASH}")


def test_humble_peers_put_no_hash_in_the_key() -> None:
    assert key_type_hash("sensor_msgs/msg/Image", "humble") == HUMBLE_TYPE_HASH == "TypeHashNotSupported"
    assert key_type_hash("sensor_msgs/msg/Image", "jazzy") == IMAGE_HASH


@pytest.mark.parametrize("name", ["sensor_msgs/msg/Image", "std_srvs/srv/Trigger",
                                  "std_srvs/srv/Trigger_Request", "armsight_msgs/msg/ObjectsInfo"])
def test_dds_names_go_both_ways(name: str) -> None:
    assert ros_type_name(dds_type_name(name)) == name
    with pytest.raises(ValueError):
        ros_type_name("sensor_msgs/msg/Image")


def test_a_service_description_holds_request_response_and_event() -> None:
    d = type_description("std_srvs/srv/Trigger")
    assert [f["name"] for f in d["type_description"]["fields"]] == [
        "request_message", "response_message", "event_message"]
    assert [t["type_name"] for t in d["referenced_type_descriptions"]] == [
        "builtin_interfaces/msg/Time", "service_msgs/msg/ServiceEventInfo", "std_srvs/srv/Trigger_Event",
        "std_srvs/srv/Trigger_Request", "std_srvs/srv/Trigger_Response"]
    event = d["referenced_type_descriptions"][2]["fields"]
    # request and response in the event are sequences of at most one (FIELD_TYPE_NESTED_TYPE_BOUNDED_SEQUENCE)
    assert [(f["name"], f["type"]["type_id"], f["type"]["capacity"]) for f in event] == [
        ("info", 1, 0), ("request", 97, 1), ("response", 97, 1)]
    request = d["referenced_type_descriptions"][3]["fields"]
    assert [f["name"] for f in request] == ["structure_needs_at_least_one_member"]


def test_the_canonical_json_is_rosidls_layout() -> None:
    text = canonical_json("builtin_interfaces/msg/Time")
    assert text == (
        '{"type_description": {"type_name": "builtin_interfaces/msg/Time", "fields": ['
        '{"name": "sec", "type": {"type_id": 6, "capacity": 0, "string_capacity": 0, "nested_type_name": ""}}, '
        '{"name": "nanosec", "type": {"type_id": 7, "capacity": 0, "string_capacity": 0, "nested_type_name": ""}}'
        ']}, "referenced_type_descriptions": []}')
    assert json.loads(canonical_json("sensor_msgs/msg/CameraInfo"))["referenced_type_descriptions"][-1][
        "type_name"] == "std_msgs/msg/Header"


# rosbags reads msg `char` as IDL char (FIELD_TYPE_CHAR); rosidl maps it to uint8, which the Trigger vector
# above (a service hash includes ServiceEventInfo's char[16] client_gid) proves
ROSBAGS_CHAR_QUIRK = {"service_msgs/msg/ServiceEventInfo"}


@pytest.mark.parametrize("name", [n for n in message_names() if n not in ROSBAGS_CHAR_QUIRK])
def test_message_hashes_agree_with_rosbags(name: str) -> None:
    assert type_hash(name) == typestore().hash_rihs01(name)


def test_every_service_has_a_hash_of_its_own() -> None:
    hashes = {type_hash(s) for s in service_names()}
    assert len(hashes) == len(service_names())
    assert all(h.startswith("RIHS01_") and len(h) == 7 + 64 for h in hashes)
