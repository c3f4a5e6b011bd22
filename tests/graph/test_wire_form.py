"""What the graph keeps that is not a message, as its message: progress records as Events, log records on
/rosout (only while someone listens)."""

import numpy as np

from armsight.graph import Graph, ManualClock
from armsight.graph.wire_form import LOG_LEVELS, event_message
from armsight.wire.msgs.rcl_interfaces import Log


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
