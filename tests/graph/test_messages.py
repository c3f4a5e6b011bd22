"""The graph's messages are armsight.wire's classes: what an app publishes serialises as it is, and the helpers
(seconds, frames, camera models, pulses) give back what went in."""

import numpy as np

from armsight.graph import messages as G
from armsight.wire import Message, deserialize, serialize, service_class
from armsight.wire.msgs.sensor_msgs import Image as WireImage
from tests.bringup.fake_world import INFO


def _round_trip(msg):
    return deserialize(serialize(msg), msg.TYPE_NAME)


def test_every_message_and_service_is_a_wire_class():
    for name in G.__all__:
        obj = getattr(G, name)
        if isinstance(obj, type) and hasattr(obj, "TYPE_NAME") and "/srv/" in obj.TYPE_NAME:
            assert service_class(obj.TYPE_NAME) is obj, name
        elif isinstance(obj, type):
            assert issubclass(obj, Message), name
    assert G.Image is WireImage


def test_header_stamps_are_time_to_the_nanosecond():
    h = G.Header.at(12.3456789012, "cam")
    assert (h.stamp.sec, h.stamp.nanosec, h.frame_id) == (12, 345678901, "cam")
    assert _round_trip(h).stamp_s == h.stamp_s == 12.345678901


def test_servos_position_in_the_vendors_units():
    msg = _round_trip(G.ServosPosition.of_pulses(0.5, [(1, 500), (10, 200)]))
    assert msg.TYPE_NAME == "servo_controller_msgs/msg/ServosPosition"
    assert msg.position_unit == G.PULSE_UNIT == "pulse" and msg.duration == 0.5
    assert msg.pulses() == [(1, 500), (10, 200)]


def test_camera_info_carries_the_model_both_ways():
    msg = _round_trip(G.camera_info(INFO, G.Header.at(1.5, INFO.frame_id)))
    assert (msg.width, msg.height) == (640, 480)
    assert np.array_equal(np.asarray(msg.p).reshape(3, 4)[:, :3], INFO.K)
    assert msg.distortion_model == "plumb_bob"
    model = G.camera_model(msg)
    assert np.array_equal(model.K, INFO.K) and np.array_equal(model.D, INFO.D)
    assert (model.width, model.height, model.frame_id) == (INFO.width, INFO.height, INFO.frame_id)
    assert G.camera_model(_round_trip(msg)) is model  # the same values: the same model, not a new one a frame


def test_camera_info_of_one_model_shares_read_only_arrays():
    a, b = (G.camera_info(INFO, G.Header.at(t)) for t in (0.0, 1.0))
    assert a.k is b.k and not a.k.flags.writeable


def test_an_image_in_one_process_is_the_frame_itself():
    img = np.arange(4 * 5 * 3, dtype=np.uint8).reshape(4, 5, 3)
    msg = G.image_from_array(img, "bgr8", 2.0, "cam")
    assert G.image_array(msg) is img
    back = _round_trip(msg)
    assert (back.height, back.width, back.step, back.encoding) == (4, 5, 15, "bgr8")
    assert np.array_equal(G.image_array(back), img)


def test_a_strided_frame_is_not_copied_until_it_is_serialised():
    img = np.arange(6 * 8 * 3, dtype=np.uint8).reshape(6, 8, 3)[:, 2:6]
    msg = G.image_from_array(img, "bgr8")
    assert G.image_array(msg) is img
    assert np.array_equal(G.image_array(_round_trip(msg)), img)


def test_servo_states_read_back_as_pulses():
    msg = G.ServoStateList(G.Header.at(0.1), [G.ServoState(1, 500, 498, 2), G.ServoState(10, 300, 300, 0)])
    assert _round_trip(msg).positions() == {1: 498, 10: 300}


def test_pose_target_roll_and_pitch_travel():
    req = G.SetPoseTarget.Request(np.array([0.15, 0.0, 0.03]), 80.0, np.array([-90.0, 90.0]), 1.0, 30.0)
    back = _round_trip(req)
    assert (back.pitch, back.roll) == (80.0, 30.0) and list(back.pitch_range) == [-90.0, 90.0]
    resp = _round_trip(G.SetPoseTarget.Response(True, np.array([500, 400, 300, 200, 100], np.uint16),
                                                np.array([500] * 5, np.uint16), 75.0, ""))
    assert resp.pulses == [500, 400, 300, 200, 100] and type(resp.pulses[0]) is int and resp.pitch == 75.0
    assert G.SetPoseTarget.TYPE_NAME == "armsight_msgs/srv/SetPoseTarget"
