"""How ``topic echo`` prints a message (the command itself is tested live in test_ros2_commands)."""

import numpy as np
import yaml

from armsight.cli.topic_echo import echo_text
from armsight.wire.image import image_from_array
from armsight.wire.msgs.sensor_msgs import JointState


def test_an_image_is_summarised():
    image = image_from_array(np.zeros((480, 640, 3), np.uint8), "bgr8", 2.25, "cam")
    doc = yaml.safe_load(echo_text(image))
    assert list(doc) == ["header", "height", "width", "encoding", "is_bigendian", "step", "data"]
    assert doc["header"] == {"stamp": {"sec": 2, "nanosec": 250_000_000}, "frame_id": "cam"}
    assert doc["data"] == "<921600 bytes>"


def test_short_arrays_print_in_full_and_long_ones_as_ros2_summarises_them():
    short = yaml.safe_load(echo_text(JointState(name=["a", "b"], position=np.array([1.0, 2.0]))))
    assert short["name"] == ["a", "b"] and short["position"] == [1.0, 2.0]
    long = yaml.safe_load(echo_text(JointState(position=np.zeros(200))))
    assert long["position"] == "<sequence type: double, length: 200>"
