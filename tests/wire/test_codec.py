"""The byte facts of ../shared/ros2-wire.md and CDR's layout rules, checked on armsight's payloads."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from armsight.wire import WireError, deserialize, serialize, serialize_into
from armsight.wire.image import image_from_array
from armsight.wire.msgs.builtin_interfaces import Time
from armsight.wire.msgs.kinematics_msgs import SetRobotPose
from armsight.wire.msgs.sensor_msgs import CameraInfo, Image, JointState
from armsight.wire.msgs.std_msgs import Empty, Header, String
from armsight.wire.msgs.std_srvs import SetBool, Trigger
from tests.wire.reference import message_values


def test_a_640x480_bgr8_image_is_921664_bytes_laid_out_as_ros2_does() -> None:
    frame = np.arange(480 * 640 * 3, dtype=np.uint32).astype(np.uint8).reshape(480, 640, 3)
    msg = image_from_array(frame, "bgr8", Time(1_765_700_000, 5), "depth_cam_rgb_frame")
    payload = serialize(msg)
    assert len(payload) == 921_664
    assert payload[:4] == b"\x00\x01\x00\x00"
    assert struct.unpack_from("<iiI", payload, 4) == (1_765_700_000, 5, 20)
    assert payload[16:36] == b"depth_cam_rgb_frame\x00"
    assert struct.unpack_from("<IIIc", payload, 36) == (480, 640, 5, b"b")  # height, width, len("bgr8\0")
    assert payload[48:53] == b"bgr8\x00"
    assert payload[53] == 0  # is_bigendian, then 2 pad bytes to align step
    assert struct.unpack_from("<II", payload, 56) == (1920, 921_600)
    assert payload[64:] == frame.tobytes()


def test_an_empty_trigger_request_is_the_header_and_one_byte() -> None:
    assert serialize(Trigger.Request()) == bytes.fromhex("0001000000")
    assert serialize(Empty()) == bytes.fromhex("0001000000")
    assert deserialize(bytes.fromhex("0001000000"), Trigger.Request) == Trigger.Request()


def test_a_trigger_response_is_bool_three_pad_bytes_length_and_the_string_with_its_nul() -> None:
    payload = serialize(Trigger.Response(True, "ready"))
    assert payload == b"\x00\x01\x00\x00" + b"\x01\x00\x00\x00" + struct.pack("<I", 6) + b"ready\x00"
    assert deserialize(payload, "std_srvs/srv/Trigger_Response") == Trigger.Response(True, "ready")


def test_eight_byte_fields_align_to_eight_from_the_data_not_the_buffer() -> None:
    # bool then float64[]: count at 4 (after 3 pad bytes), the doubles at 8 relative = 12 absolute
    payload = serialize(SetRobotPose.Request(position=[1.0, 2.0, 3.0], pitch=4.0))
    assert struct.unpack_from("<I", payload, 4) == (3,)
    assert struct.unpack_from("<3d", payload, 12) == (1.0, 2.0, 3.0)
    assert struct.unpack_from("<d", payload, 36) == (4.0,)  # pitch right after, already aligned
    # a string of odd length before a float64 sequence: the count aligns to 4, the elements to 8
    msg = JointState(Header(Time(1, 2), "ab"), ["j"], [0.5])
    payload = serialize(msg)
    # stamp 0..8, "ab\0" len at 8, bytes 12..15, pad to 16, name count 16, "j\0" len 20, bytes 24..26,
    # pad to 28: position count at 28, its element at 32 (relative; +4 absolute)
    assert struct.unpack_from("<I", payload, 4 + 28) == (1,)
    assert struct.unpack_from("<d", payload, 4 + 32) == (0.5,)


def test_an_empty_float64_sequence_is_not_padded() -> None:
    # stamp 0..8, "abcd\0" 8..17, name count 20..24, position count 24..28 (its doubles would start at 32),
    # velocity count right at 28 because position has none, effort count at 32
    payload = serialize(JointState(Header(Time(), "abcd"), [], [], [], []))
    assert len(payload) == 4 + 36
    assert struct.unpack_from("<IIII", payload, 4 + 20) == (0, 0, 0, 0)
    with_one = serialize(JointState(Header(Time(), "abcd"), [], [], [2.5], []))
    assert struct.unpack_from("<IId", with_one, 4 + 24) == (0, 1, 2.5)  # velocity's one double, padded to 8


def test_image_data_goes_on_the_wire_from_ndarray_bytes_or_list_alike() -> None:
    frame = np.arange(12, dtype=np.uint8).reshape(2, 2, 3)
    base = dict(header=Header(), height=2, width=2, encoding="rgb8", step=6)
    want = serialize(Image(**base, data=frame))
    assert serialize(Image(**base, data=frame.tobytes())) == want
    assert serialize(Image(**base, data=bytearray(frame.tobytes()))) == want
    assert serialize(Image(**base, data=list(range(12)))) == want
    assert serialize(Image(**base, data=memoryview(frame.tobytes()))) == want
    assert serialize(Image(**base, data=np.asfortranarray(frame))) == want  # the array's values, in row order
    mirrored = frame[:, ::-1]  # a strided view goes on the wire as the pixels it shows
    assert serialize(Image(**base, data=mirrored))[-12:] == mirrored.tobytes()


def test_deserialized_arrays_are_views_of_the_payload() -> None:
    payload = serialize(CameraInfo(k=np.arange(9.0)))
    info = deserialize(payload, CameraInfo)
    assert np.array_equal(info.k, np.arange(9.0))
    assert np.shares_memory(info.k, np.frombuffer(payload, np.uint8))
    frozen = deserialize(bytes(payload), CameraInfo)  # a view of immutable bytes cannot be written
    assert not frozen.k.flags.writeable


def test_serialize_into_reuses_the_callers_buffer() -> None:
    buf = bytearray()
    assert serialize_into(String("a"), buf) is buf
    assert bytes(buf) == serialize(String("a"))
    with pytest.raises(ValueError):
        serialize_into(String("b"), buf)


@pytest.mark.parametrize("payload,what", [
    (b"\x00\x00\x00\x00\x01\x00\x00\x00", "big-endian"),
    (b"\x00\x07\x00\x00", "encapsulation"),
    (b"\x00\x01\x00\x00\x01\x00\x00", "decode"),           # bool, then the string's length cut short
    (b"\x00\x01\x00\x00\x01\x00\x00\x00\x09\x00\x00\x00ok\x00", "string"),  # length beyond the payload
    (b"\x00\x01\x00\x00\x01\x00\x00\x00\x02\x00\x00\x00okx", "string"),  # no NUL where the length says
])
def test_malformed_payloads_raise_wire_error(payload: bytes, what: str) -> None:
    with pytest.raises(WireError, match=what):
        deserialize(payload, SetBool.Response)


def test_a_truncated_array_and_trailing_garbage_raise_wire_error() -> None:
    payload = serialize(JointState(position=np.arange(4.0)))
    with pytest.raises(WireError):
        deserialize(payload[:-8], JointState)
    with pytest.raises(WireError, match="left after"):
        deserialize(payload + b"\x00" * 8, JointState)
    assert deserialize(payload + b"\x00" * 3, JointState) == JointState(position=np.arange(4.0))  # rmw padding


@pytest.mark.parametrize("msg", [
    CameraInfo(k=np.zeros(8)),                # a fixed array of the wrong length
    Trigger.Response(message=5),              # not a string
    SetRobotPose.Response(pulse=[70_000]),    # out of uint16's range
    String(data=None),
])
def test_values_that_cannot_be_encoded_raise_wire_error(msg: object) -> None:
    with pytest.raises(WireError):
        serialize(msg)  # type: ignore[arg-type]


FUZZ_TYPES = ["sensor_msgs/msg/Image", "sensor_msgs/msg/CameraInfo", "sensor_msgs/msg/JointState",
              "servo_controller_msgs/msg/ServoStateList", "armsight_msgs/msg/ObjectsInfo", "rcl_interfaces/msg/Log",
              "std_srvs/srv/Trigger_Response", "kinematics_msgs/srv/SetRobotPose_Response"]


@settings(max_examples=60, suppress_health_check=[HealthCheck.too_slow], deadline=None)
@given(data=st.data())
@pytest.mark.parametrize("name", FUZZ_TYPES)
def test_corrupted_payloads_decode_or_raise_wire_error(name: str, data: st.DataObject) -> None:
    """What arrives from a network: a valid payload with bytes changed, cut short or extended."""
    payload = bytearray(serialize(data.draw(message_values(name))))
    for _ in range(data.draw(st.integers(1, 4))):
        pos = data.draw(st.integers(4, max(4, len(payload) - 1)))
        if pos < len(payload):
            payload[pos] = data.draw(st.sampled_from([0x00, 0xFF, 0x7F, 0x80, data.draw(st.integers(0, 255))]))
    payload = payload[: data.draw(st.integers(0, len(payload) + 8))] + bytes(data.draw(st.integers(0, 8)))
    try:
        deserialize(bytes(payload), name)
    except WireError:
        pass


def test_a_huge_count_fails_at_once() -> None:
    payload = bytearray(serialize(JointState(name=["a"])))
    struct.pack_into("<I", payload, 4 + 16, 0xFFFFFFFF)  # the name count, after stamp and frame_id
    with pytest.raises(WireError, match="count"):
        deserialize(payload, JointState)


def test_only_registered_message_types_go_on_the_wire() -> None:
    with pytest.raises(WireError, match="not a registered message type"):
        serialize(Trigger())  # a service, not one of its messages
    with pytest.raises(WireError, match="not a registered message type"):
        deserialize(serialize(Trigger.Request()), Trigger)  # type: ignore[arg-type]
