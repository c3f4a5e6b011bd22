"""ROS 2 interfaces on the wire: type names, ``.msg``/``.srv`` text, CDR, RIHS01 type hashes.

Every message and service type armsight uses is a dataclass here (``armsight.wire.msgs.<package>``) made from
the definition it ships (``armsight/wire/interfaces``), registered by its ROS 2 name::

    from armsight.wire import deserialize, message_class, serialize, type_hash
    Image = message_class("sensor_msgs/msg/Image")
    payload = serialize(Image(height=480, width=640, encoding="bgr8", step=1920, data=frame))
    image = deserialize(payload, "sensor_msgs/msg/Image")
    type_hash("sensor_msgs/msg/Image")  # "RIHS01_d31d41a9..."

Also: :mod:`armsight.wire.image` (frames to and from Image without a per-pixel loop),
:mod:`armsight.wire.convert` (messages to and from plain data and YAML, as ``ros2 topic echo`` prints them),
:func:`complete_definition` (a type's text with its dependencies, as a bag's MCAP schema holds it),
:func:`dds_type_name` and :func:`type_hash` (rmw_zenoh's key expressions). The graph uses these types; the
transport and the recorder move their payloads.
"""

from armsight.wire.cdr import WireError
from armsight.wire.codec import deserialize, serialize, serialize_into
from armsight.wire.hashing import dds_type_name, ros_type_name, type_description, type_hash
from armsight.wire.registry import (
    Message,
    Service,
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

__all__ = [
    "Message",
    "Service",
    "WireError",
    "complete_definition",
    "dds_type_name",
    "definition_text",
    "deserialize",
    "interface_names",
    "message_class",
    "message_names",
    "message_spec",
    "ros_type_name",
    "serialize",
    "serialize_into",
    "service_class",
    "service_names",
    "service_spec",
    "type_description",
    "type_hash",
]
