"""The graph's messages and service types: :mod:`armsight.wire`'s classes, by the names the course uses.

Whatever is on a topic is a ROS 2 message as it goes on the wire (its ``TYPE_NAME``, its ``.msg``/``.srv``
text, CDR), so a recorder or a network transport serialises it as it is; in one process nothing is converted
or copied (an Image's ``data`` is the frame itself). Messages are mutable, as rclpy's are: a subscriber does
not change what it gets (the next subscriber sees the same object). Types the course does not ship are
armsight's own (``armsight_msgs``).

The helpers keep app code readable: ``Header.at(seconds, frame_id)`` and ``header.stamp_s`` (stamps are
``builtin_interfaces/Time``), :func:`image_from_array` / :func:`image_array` (frames), :func:`camera_info` /
:func:`camera_model` (the core's camera model), ``ServosPosition.of_pulses`` / ``.pulses()`` (moves in
pulses), ``ServoStateList.positions()``, ``SetPoseTarget.Response.pulses``.
"""

from armsight.wire.camera_info import camera_info, camera_model
from armsight.wire.image import image_array, image_from_array
from armsight.wire.msgs.armsight_msgs import Event, ObjectInfo, ObjectsInfo, SetPoseTarget, SetStringList
from armsight.wire.msgs.builtin_interfaces import Time
from armsight.wire.msgs.rcl_interfaces import Log
from armsight.wire.msgs.sensor_msgs import CameraInfo, Image, JointState, RegionOfInterest
from armsight.wire.msgs.servo_controller_msgs import (
    PULSE_UNIT,
    ServoPosition,
    ServosPosition,
    ServoState,
    ServoStateList,
)
from armsight.wire.msgs.std_msgs import Bool, Empty, Float64, Header, String, UInt16
from armsight.wire.msgs.std_srvs import SetBool, Trigger

__all__ = [
    "PULSE_UNIT", "Bool", "CameraInfo", "Empty", "Event", "Float64", "Header", "Image", "JointState", "Log",
    "ObjectInfo", "ObjectsInfo", "RegionOfInterest", "ServoPosition", "ServoState", "ServoStateList",
    "ServosPosition", "SetBool", "SetPoseTarget", "SetStringList", "String", "Time", "Trigger", "UInt16",
    "camera_info", "camera_model", "image_array", "image_from_array",
]
