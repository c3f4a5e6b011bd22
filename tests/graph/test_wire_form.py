"""The graph's messages in their wire form: stamps as builtin_interfaces/Time, the vendor's servo message, the
camera model as K/D/R/P; /rosout carries log records only while someone listens."""

import numpy as np

from armsight.graph import Graph, ManualClock
from armsight.graph import messages as G
from armsight.graph.wire_form import LOG_LEVELS, event_message, time_from_seconds, to_wire
from armsight.wire import deserialize, serialize
from armsight.wire.msgs.rcl_interfaces import Log
from tests.bringup.fake_world import INFO


def _round_trip(msg):
    wire = to_wire(msg)
    return deserialize(serialize(wire), wire.TYPE_NAME)


def test_stamp_becomes_time_to_the_nanosecond():
    t = time_from_seconds(12.3456789012)
    assert (t.sec, t.nanosec) == (12, 345678901)


def test_servos_position_in_the_vendors_units():
    msg = _round_trip(G.ServosPosition(0.5, ((1, 500), (10, 200))))
    assert msg.TYPE_NAME == "servo_controller_msgs/msg/ServosPosition"
    assert msg.position_unit == "pulse" and msg.duration == 0.5
    assert [(p.id, p.position) for p in msg.position] == [(1, 500.0), (10, 200.0)]


def test_camera_info_carries_the_model():
    msg = _round_trip(G.CameraInfo(G.Header(1.5, "cam"), INFO))
    assert (msg.width, msg.height, msg.header.frame_id) == (640, 480, "cam")
    assert np.array_equal(np.asarray(msg.k).reshape(3, 3), INFO.K)
    assert np.array_equal(np.asarray(msg.p).reshape(3, 4)[:, :3], INFO.K)
    assert msg.distortion_model == "plumb_bob"


def test_image_pixels_survive():
    img = np.arange(4 * 5 * 3, dtype=np.uint8).reshape(4, 5, 3)
    msg = _round_trip(G.Image(G.Header(2.0, "cam"), img))
    assert (msg.height, msg.width, msg.step, msg.encoding) == (4, 5, 15, "bgr8")
    assert bytes(msg.data) == img.tobytes()


def test_objects_keep_unlocated_positions_apart():
    obj = G.ObjectInfo("red", "color", (1.0, 2.0), (3.0, 4.0), 5.0, ((0.0, 1.0), (2.0, 3.0)))
    msg = _round_trip(G.ObjectsInfo(G.Header(0.0), (obj,)))
    (o,) = msg.objects
    assert (o.label, o.center_x, o.width, o.position_valid, o.yaw_valid) == ("red", 1.0, 3.0, False, False)
    assert list(o.corners) == [0.0, 1.0, 2.0, 3.0]


def test_event_fields_as_json():
    ev = event_message({"t": 1.25, "app": "color_sorting", "event": "placed", "label": "red", "n": np.int64(2)})
    assert (ev.app, ev.event, ev.stamp.to_seconds()) == ("color_sorting", "placed", 1.25)
    assert ev.fields() == {"label": "red", "n": 2}


def test_rosout_only_while_subscribed():
    g = Graph(ManualClock())
    node = g.create_node("talker")
    got: list[Log] = []
    node.get_logger().warn("nobody listens")
    assert g.transport.subscriber_count("/rosout") == 0
    g.create_node("listener").create_subscription(Log, "/rosout", got.append, 10)
    node.get_logger().error("now someone does")
    assert [(m.name, m.level, m.msg) for m in got] == [("talker", LOG_LEVELS["ERROR"], "now someone does")]
    assert Log.ERROR == LOG_LEVELS["ERROR"] and Log.WARN == LOG_LEVELS["WARN"]
